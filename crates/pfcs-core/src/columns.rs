//! Per-column folds of row-major data, with the width a constant where it is small.
//!
//! Why: the warp's inputs are a few channels side by side (a position and a gripper: 4
//! columns), and a loop over the columns of each row costs more than the arithmetic it
//! does. With the width a compile-time constant the accumulators stay in registers and the
//! row loop is straight code. Each column is still folded in row order, so the results are
//! those of the plain loop, bit for bit.

/// `acc[c] = f(c, acc[c], v)` for every value `v` of column `c` of the row-major `xs`
/// (`acc.len()` columns; a trailing partial row is ignored), in row order.
#[inline(always)]
pub(crate) fn fold_columns(xs: &[f64], acc: &mut [f64], f: impl Fn(usize, f64, f64) -> f64 + Copy) {
    match acc.len() {
        0 => {}
        1 => fold_fixed::<1>(xs, acc, f),
        2 => fold_fixed::<2>(xs, acc, f),
        3 => fold_fixed::<3>(xs, acc, f),
        4 => fold_fixed::<4>(xs, acc, f),
        5 => fold_fixed::<5>(xs, acc, f),
        6 => fold_fixed::<6>(xs, acc, f),
        7 => fold_fixed::<7>(xs, acc, f),
        8 => fold_fixed::<8>(xs, acc, f),
        d => {
            for r in xs.chunks_exact(d) {
                for (c, (a, &v)) in acc.iter_mut().zip(r).enumerate() {
                    *a = f(c, *a, v);
                }
            }
        }
    }
}

#[inline(always)]
fn fold_fixed<const D: usize>(xs: &[f64], acc: &mut [f64], f: impl Fn(usize, f64, f64) -> f64) {
    let mut a: [f64; D] = acc.try_into().expect("D accumulators");
    for r in xs.chunks_exact(D) {
        for c in 0..D {
            a[c] = f(c, a[c], r[c]);
        }
    }
    acc.copy_from_slice(&a);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_width_folds_each_column_in_row_order() {
        // a fold that is not associative (each step depends on the order), so a wrong
        // order, a wrong column or a skipped row changes the result
        let step = |c: usize, a: f64, v: f64| a * 1.5 + v * (c + 1) as f64 - 0.25;
        for d in 1..=11 {
            for rows in [0, 1, 2, 7] {
                let xs: Vec<f64> = (0..rows * d + d / 2)
                    .map(|i| (i as f64 * 0.37).sin())
                    .collect();
                let mut fast = vec![0.5; d];
                fold_columns(&xs, &mut fast, step);
                let mut plain = vec![0.5; d];
                for r in 0..rows {
                    for c in 0..d {
                        plain[c] = step(c, plain[c], xs[r * d + c]);
                    }
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&plain), "d = {d}, rows = {rows}");
            }
        }
    }
}
