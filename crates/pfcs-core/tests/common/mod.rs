//! Helpers shared by the integration tests.

use ndarray::Array2;

/// A reproducible random walk of `n` samples in `d` columns from row 0 at the origin, steps
/// uniform in `[-0.5, 0.5)` (a 64-bit LCG seeded by `seed`).
pub fn walk(seed: u64, n: usize, d: usize) -> Array2<f64> {
    let mut state = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
    let mut out = Array2::zeros((n, d));
    for k in 1..n {
        for c in 0..d {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            out[[k, c]] = out[[k - 1, c]] + ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
    }
    out
}
