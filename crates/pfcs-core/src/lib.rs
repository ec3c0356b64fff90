//! # pfcs-core
//!
//! Parameter-free segmentation of a long demonstration into sub-tasks by similarity
//! correlation (Carvalho, Elkoudi, Hertel, Azadeh: "Parameter-Free Segmentation of Robot
//! Movements with Cross-Correlation Using Different Similarity Metrics").
//!
//! Each sub-task demonstration `Y_i` (`t_i x d`) slides over the demonstration `X`
//! (`T x d`); every offset gets a similarity ([`Metric`]: CCS, SSE or COS), each sample keeps
//! per sub-task the best window covering it (the score matrix `Q`, [`score_matrix`]), and
//! samples are labelled by argmax ([`Mode::Fill`]) or greedy placement with gaps
//! ([`Mode::Gaps`]).
//!
//! Curves are computed by the definition or by an exact FFT overlap-save method
//! ([`Method`]); both agree to rounding, and results do not depend on the number of rayon
//! threads. Bad input is an [`Error`], never a panic.
//!
//! ```
//! use ndarray::array;
//! use pfcs_core::{Metric, Mode, Segmenter};
//!
//! let demo = array![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0]];
//! let right = array![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
//! let up = array![[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]];
//! let seg = Segmenter { metric: Metric::Cos, mode: Mode::Gaps, ..Default::default() }
//!     .segment(demo.view(), &[right.view(), up.view()])?;
//! assert_eq!(seg.labels.to_vec(), vec![0, 0, 0, 1, 1]);
//! # Ok::<(), pfcs_core::Error>(())
//! ```
//!
//! pfcs's own method, [`WarpSegmenter`] (the default of the Python package): the
//! demonstration as a chain of whole, time-warped sub-task demonstrations, each at most
//! once, compared by what does not depend on where they were recorded ([`invariant`]).
//!
//! ```
//! use ndarray::{concatenate, Array2, Axis};
//! use pfcs_core::WarpSegmenter;
//!
//! // n samples from `at`, each `step` further
//! let ramp = |n: usize, step: [f64; 2], at: [f64; 2]| {
//!     Array2::from_shape_fn((n, 2), |(i, c)| at[c] + step[c] * i as f64)
//! };
//! let demo = concatenate![Axis(0), ramp(30, [0.1, 0.0], [0.0, 0.0]), ramp(20, [0.0, 0.1], [2.9, 0.0])];
//! let right = ramp(20, [0.15, 0.0], [50.0, 50.0]); // recorded elsewhere, and faster
//! let up = ramp(20, [0.0, 0.1], [-7.0, 3.0]);
//! let circle = ramp(20, [-0.1, -0.1], [0.0, 0.0]); // in the library, not in the task
//! let segs = WarpSegmenter::default().segment(
//!     demo.view(),
//!     &[right.view(), up.view(), circle.view()],
//!     &[0, 1, 2],
//! )?;
//! let found: Vec<_> = segs.iter().map(|s| (s.class, s.start, s.stop)).collect();
//! assert_eq!(found, vec![(0, 0, 30), (1, 30, 50)]);
//! # Ok::<(), pfcs_core::Error>(())
//! ```

#![warn(missing_docs)]

mod assign;
mod buffer;
mod cancel;
mod check;
mod columns;
mod correlate;
mod error;
mod features;
mod metric;
mod pace;
mod pool;
mod rfft;
mod scale;
mod score;
mod segment;
mod side_by_side;
mod stream;
#[cfg(test)]
mod test_data;
mod warp;
mod warp_segmenter;
mod warp_stream;

pub use assign::{fill, fill_curves, gaps, gaps_curves, Mode, UNLABELLED};
pub use cancel::Cancel;
pub use correlate::{plan, Method, Plan};
pub use error::{Error, Input, Result};
pub use features::{changes, invariant, kind, Features, Kind, SAME_STATE};
pub use metric::Metric;
pub use pace::{moving_advances, MOVING};
pub use score::{score_matrix, score_rows};
pub use segment::{result_bytes, segments, similarity, validate, Segment, Segmentation, Segmenter};
pub use side_by_side::side_by_side;
pub use stream::{Detection, StreamSegmenter};
pub use warp::{
    auto_stride, block_mean, Occurrence, WarpSegment, Warper, AUTO_ADVANCE, DEFAULT_MAX_ADVANCE,
    FRAMES_PER_TEMPLATE, MAX_ONCE_CLASSES,
};
pub use warp_segmenter::WarpSegmenter;
pub use warp_stream::WarpStream;
