//! Deterministic pseudo-random data for the unit tests.

/// `len` values in `[-0.5, 0.5)` from a 64-bit LCG seeded with `seed`.
pub(crate) fn lcg(seed: u64, len: usize) -> Vec<f64> {
    let mut s = seed;
    (0..len)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}
