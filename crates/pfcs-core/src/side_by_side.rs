//! The channels of one recording (a position, a gripper) as one matrix, their columns side
//! by side: the input every method reads, with [`crate::WarpSegmenter::channels`] saying
//! which columns form a channel.
//!
//! Why here and not in NumPy: `np.concatenate` along the columns copies each row of every
//! channel as its own small strided block, about 100 us for a 7,338-sample recording of a
//! 3-column position and a 1-column gripper, a fiftieth of the default segmentation; one
//! pass over the rows copying each channel's row as a slice takes a fraction of that.

use std::ops::Range;

use ndarray::{Array2, ArrayView2};

use crate::buffer::unwritten;
use crate::error::{Error, Result};

/// `parts` (each `T x d_i`, the same `T`) as one `T x Σd_i` matrix, part after part in
/// every row, and the columns each part took.
pub fn side_by_side(parts: &[ArrayView2<f64>]) -> Result<(Array2<f64>, Vec<Range<usize>>)> {
    let Some(first) = parts.first() else {
        return Err(Error::ShapeMismatch(
            "no channels to lay side by side: give at least one (T, d) array".into(),
        ));
    };
    let t = first.nrows();
    if let Some((i, p)) = parts.iter().enumerate().find(|(_, p)| p.nrows() != t) {
        return Err(Error::ShapeMismatch(format!(
            "channel {i} has {} samples but channel 0 has {t}; channels laid side by side \
             must be on one clock (the same number of rows)",
            p.nrows()
        )));
    }
    let mut columns = Vec::with_capacity(parts.len());
    let mut d = 0;
    for p in parts {
        columns.push(d..d + p.ncols());
        d += p.ncols();
    }
    let mut out = unwritten(t * d);
    for (p, cols) in parts.iter().zip(&columns) {
        let p = p.as_standard_layout();
        let values = p.as_slice().expect("standard layout");
        // the usual widths as constants: each row's copy is a few moves, not a memcpy call
        match cols.len() {
            0 => {}
            1 => place::<1>(values, cols.start, d, &mut out),
            2 => place::<2>(values, cols.start, d, &mut out),
            3 => place::<3>(values, cols.start, d, &mut out),
            4 => place::<4>(values, cols.start, d, &mut out),
            w => {
                for (o, r) in out.chunks_exact_mut(d).zip(values.chunks_exact(w)) {
                    o[cols.start..cols.end].copy_from_slice(r);
                }
            }
        }
    }
    let matrix = Array2::from_shape_vec((t, d), out).expect("T x Σd values");
    Ok((matrix, columns))
}

/// The rows of `values` (`W` columns) into columns `at..at + W` of the rows of `out` (`d`).
fn place<const W: usize>(values: &[f64], at: usize, d: usize, out: &mut [f64]) {
    for (o, r) in out.chunks_exact_mut(d).zip(values.chunks_exact(W)) {
        o[at..at + W].copy_from_slice(r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{concatenate, s, Axis};

    #[test]
    fn the_columns_of_every_part_in_order() {
        let a = Array2::from_shape_fn((5, 1), |(i, _)| i as f64);
        let b = Array2::from_shape_fn((5, 3), |(i, c)| 10.0 * i as f64 + c as f64);
        let wide = Array2::from_shape_fn((5, 16), |(i, c)| -(i as f64) - 0.1 * c as f64);
        let strided = wide.slice(s![.., ..;3]); // not contiguous: 6 columns, every third
        let empty = Array2::<f64>::zeros((5, 0));
        let two = Array2::from_shape_fn((5, 2), |(i, c)| 0.5 * i as f64 - c as f64);
        let four = Array2::from_shape_fn((5, 4), |(i, c)| 3.0 * i as f64 + c as f64);
        let parts = [
            a.view(),
            b.view(),
            empty.view(),
            strided,
            two.view(),
            four.view(),
        ];
        let (m, cols) = side_by_side(&parts).unwrap();
        assert_eq!(m, concatenate(Axis(1), &parts).unwrap());
        assert_eq!(cols, vec![0..1, 1..4, 4..4, 4..10, 10..12, 12..16]);
        assert!(m.is_standard_layout());
        let (one, c1) = side_by_side(&[b.t()]).unwrap();
        assert_eq!(one, b.t().to_owned());
        assert_eq!((c1.len(), c1[0].clone()), (1, 0..5));
    }

    #[test]
    fn no_parts_or_other_lengths_are_errors() {
        assert!(matches!(side_by_side(&[]), Err(Error::ShapeMismatch(_))));
        let (a, b) = (Array2::<f64>::zeros((4, 2)), Array2::<f64>::zeros((3, 2)));
        let e = side_by_side(&[a.view(), b.view()]).unwrap_err();
        assert!(e.to_string().contains("channel 1 has 3 samples"), "{e}");
        let (m, _) = side_by_side(&[Array2::<f64>::zeros((0, 2)).view()]).unwrap();
        assert_eq!(m.dim(), (0, 2));
    }
}
