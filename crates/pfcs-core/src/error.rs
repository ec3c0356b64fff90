//! Every way an input can be rejected, with a message that says how to fix it.

use std::fmt;

/// Which input array an error refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// The full-task demonstration `X`.
    Demo,
    /// Sub-task demonstration number `i` (0-based, in the order given).
    Subtask(usize),
}

/// Why a computation was refused. Nothing in this crate panics on bad input; it returns one
/// of these instead.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The demonstration has no samples.
    EmptyDemo,
    /// A stream was finished with nothing pushed since it began or since its last finish.
    NothingPushed,
    /// The arrays have zero columns.
    NoDimensions,
    /// The list of sub-tasks is empty.
    NoSubtasks,
    /// A sub-task has a different number of dimensions (columns) than the demonstration.
    DimensionMismatch {
        /// The sub-task's index.
        subtask: usize,
        /// The demonstration's number of dimensions.
        expected: usize,
        /// The sub-task's number of dimensions.
        found: usize,
    },
    /// A sub-task has fewer samples than the metric needs (COS needs two for one tangent).
    SubtaskTooShort {
        /// The sub-task's index.
        subtask: usize,
        /// Its number of samples.
        len: usize,
        /// The fewest samples the metric needs.
        min: usize,
        /// The metric's name.
        metric: &'static str,
    },
    /// A sub-task is longer than the demonstration, so it fits at no offset.
    SubtaskTooLong {
        /// The sub-task's index.
        subtask: usize,
        /// Its number of samples.
        len: usize,
        /// The demonstration's number of samples.
        demo_len: usize,
    },
    /// An input holds NaN or an infinity.
    NonFinite {
        /// The array holding it.
        input: Input,
        /// The first such sample's row.
        row: usize,
        /// Its column.
        col: usize,
        /// The value found (NaN or ±inf).
        value: f64,
    },
    /// The similarity overflowed (values so large that their squares or products are not
    /// representable in `f64`). The labels do not depend on the scale:
    /// [`crate::Segmenter::labels`] computes them.
    Overflow {
        /// The sub-task whose curve overflowed.
        subtask: usize,
    },
    /// The similarity underflowed: values so small that their squares or products fall
    /// below `f64`'s normal range (`2.2e-308`), where they would lose precision or become
    /// 0. The labels do not depend on the scale: [`crate::Segmenter::labels`] computes them.
    Underflow {
        /// The sub-task whose curve underflowed.
        subtask: usize,
    },
    /// A warping cost (a sum of squared distances at the input's scale) is not
    /// representable in `f64`. The chain does not depend on the scale:
    /// [`crate::Warper::segment_unscaled`] returns it with the costs as computed.
    WarpCostRange {
        /// Above `f64::MAX` (else below the normal range).
        too_large: bool,
        /// Its binary exponent, about `log2` of the cost.
        exponent: i32,
    },
    /// A metric, mode or method name that does not exist.
    UnknownName {
        /// "metric", "mode" or "method".
        kind: &'static str,
        /// The name that was given.
        given: String,
        /// The names that exist.
        valid: &'static [&'static str],
    },
    /// The result (`T x M` scores plus the curves) would exceed the memory limit.
    TooLarge {
        /// The bytes the score matrix and curves would need.
        bytes: u128,
        /// The limit: [`crate::Segmenter::memory_limit`], or the address space.
        limit: u128,
    },
    /// The labels alone ([`crate::Segmenter::labels`], fill: one `i64` per sample and a
    /// piece of every curve) would exceed the memory limit.
    LabelsTooLarge {
        /// The bytes they would need.
        bytes: u128,
        /// The limit: [`crate::Segmenter::memory_limit`], or the address space.
        limit: u128,
    },
    /// The warp's working arrays (block means, chain costs and their rows, the features)
    /// would exceed the memory limit.
    WarpTooLarge {
        /// The bytes they would need.
        bytes: u128,
        /// The limit: [`crate::Warper::memory_limit`], or the address space.
        limit: u128,
    },
    /// The exact `2^C` programme's working arrays would exceed the memory limit, and the
    /// relaxation, whose arrays fit, did not certify its chain as the programme's optimum
    /// (an uncertified chain is never returned in its place: the answer does not depend on
    /// the machine's memory).
    WarpUncertified {
        /// The bytes the programme would need.
        bytes: u128,
        /// The limit: [`crate::Warper::memory_limit`], or the address space.
        limit: u128,
    },
    /// Arrays handed to a lower-level function (score matrix, assignment) disagree in size.
    ShapeMismatch(String),
    /// The computation was stopped by its [`crate::Cancel`] token.
    Interrupted,
}

/// The result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Renders the message with sub-tasks named by `name` (the Python binding passes the
    /// user's names; `Display` uses "sub-task 2").
    pub fn render(&self, name: &dyn Fn(usize) -> String) -> String {
        let input = |i: &Input| match i {
            Input::Demo => "the demonstration".to_string(),
            Input::Subtask(s) => name(*s),
        };
        match self {
            Error::EmptyDemo => {
                "the demonstration is empty (0 samples); pass an array of shape (T, d) with T >= 1"
                    .into()
            }
            Error::NothingPushed => "nothing was pushed since the stream began or since the last \
                                     finish(): push the recording's samples before finishing it"
                .into(),
            Error::NoDimensions => {
                "the arrays have 0 dimensions (columns); pass shape (T, d) with d >= 1".into()
            }
            Error::NoSubtasks => "no sub-tasks were given; pass at least one sub-task demonstration".into(),
            Error::DimensionMismatch { subtask, expected, found } => format!(
                "{} has {found} dimensions (columns) but the demonstration has {expected}; \
                 record both with the same channels in the same order",
                name(*subtask)
            ),
            Error::SubtaskTooShort { subtask, len, min, metric } => format!(
                "{} has {len} sample(s) but metric '{metric}' needs at least {min}; \
                 pass a longer sub-task or another metric",
                name(*subtask)
            ),
            Error::SubtaskTooLong { subtask, len, demo_len } => format!(
                "{} has {len} samples but the demonstration only {demo_len}; a sub-task must not \
                 be longer than the demonstration it is searched in",
                name(*subtask)
            ),
            Error::NonFinite { input: which, row, col, value } => format!(
                "{} contains {value} at row {row}, column {col}; remove or interpolate \
                 non-finite samples first",
                input(which)
            ),
            Error::Overflow { subtask } => format!(
                "the similarity with {} overflowed f64 (values too large to square or multiply); \
                 rescale the data, e.g. to metres, or ask for the labels alone (pfcs.labels), \
                 which do not depend on the scale",
                name(*subtask)
            ),
            Error::Underflow { subtask } => format!(
                "the similarity with {} underflowed f64 (values so small that their squares or \
                 products fall below 2.2e-308 and lose precision); rescale the data, e.g. to \
                 millimetres, or ask for the labels alone (pfcs.labels), which do not depend on \
                 the scale",
                name(*subtask)
            ),
            Error::WarpCostRange { too_large, exponent } => format!(
                "a warping cost (a sum of squared distances, about 2^{exponent}) {} f64 at the \
                 input's scale; the segments do not depend on the scale: rescale the data, or \
                 ask for the labels alone (pfcs.labels)",
                if *too_large { "overflows" } else { "underflows" }
            ),
            Error::UnknownName { kind, given, valid } => format!(
                "unknown {kind} '{given}'; valid values are: {}",
                valid.join(", ")
            ),
            Error::TooLarge { bytes, limit } => format!(
                "the result needs {bytes} bytes ({:.1} GiB: scores T x M plus the curves, float64), \
                 more than the limit of {limit} bytes ({:.1} GiB); split the demonstration into \
                 pieces or segment fewer sub-tasks at once",
                *bytes as f64 / 2f64.powi(30),
                *limit as f64 / 2f64.powi(30)
            ),
            Error::LabelsTooLarge { bytes, limit } => format!(
                "the labels need {bytes} bytes ({:.1} GiB: one int64 per sample plus a piece of \
                 every curve), more than the limit of {limit} bytes ({:.1} GiB); split the \
                 demonstration into pieces and label each",
                *bytes as f64 / 2f64.powi(30),
                *limit as f64 / 2f64.powi(30)
            ),
            Error::WarpTooLarge { bytes, limit } => format!(
                "warping needs {bytes} bytes ({:.1} GiB: block means, chain costs and features, \
                 float64), more than the limit of {limit} bytes ({:.1} GiB); pass a larger stride, \
                 fewer sub-tasks (with 'once' or 'subset' and no order the chain has 2^C states) \
                 or split the demonstration into pieces",
                *bytes as f64 / 2f64.powi(30),
                *limit as f64 / 2f64.powi(30)
            ),
            Error::WarpUncertified { bytes, limit } => format!(
                "the exact chain over these sub-tasks needs {bytes} bytes ({:.1} GiB: the \
                 dynamic programme over every subset of the sub-tasks, 2^C states), more than \
                 the limit of {limit} bytes ({:.1} GiB), and the relaxation that fits in less \
                 could not certify its chain as optimal; give the order (order=[...]), pass a \
                 larger stride, fewer sub-tasks or split the demonstration into pieces",
                *bytes as f64 / 2f64.powi(30),
                *limit as f64 / 2f64.powi(30)
            ),
            Error::ShapeMismatch(msg) => msg.clone(),
            Error::Interrupted => "the computation was interrupted (cancelled)".into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&|i| format!("sub-task {i}")))
    }
}

impl std::error::Error for Error {}

/// The most bytes a call may allocate: `given`, or (`None`) what can be addressed, and
/// never more than that.
pub(crate) fn memory_limit(given: Option<u128>) -> u128 {
    given.unwrap_or(isize::MAX as u128).min(isize::MAX as u128)
}
