//! Fuzzing the public entry points of pfcs-core (issue 5): arbitrary shapes (0 rows or
//! columns, sub-tasks longer than the demonstration, mismatched dimensions), arbitrary `f64`
//! (NaN, ±inf, huge, subnormal, -0.0) and arbitrary layouts. Every call must return (`Ok` or
//! `Err`, never a panic) and every `Ok` must be well-formed.
//!
//! The case count is proptest's: `PROPTEST_CASES=20000 cargo test -p pfcs-core --release --test fuzz`.

use ndarray::{s, Array2, ArrayView1, ArrayView2, ShapeBuilder};
use pfcs_core::{
    fill, gaps, score_matrix, segments, similarity, validate, Method, Metric, Mode, Occurrence,
    Segmenter, Warper, UNLABELLED,
};
use proptest::prelude::*;

const SPECIAL: [f64; 14] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    1e200,
    -1e200,
    1e154,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    1e-310,
    -0.0,
    0.0,
];

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0f64..10.0,
        2 => (-3i32..3).prop_map(f64::from), // exact ties
        1 => prop::sample::select(SPECIAL.to_vec()),
        1 => any::<f64>(),
    ]
}

/// Mostly finite values, sometimes anything: `Ok` results stay frequent.
fn values(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        3 => prop::collection::vec(prop_oneof![-10.0f64..10.0, (-3i32..3).prop_map(f64::from)], n),
        1 => prop::collection::vec(value(), n),
    ]
}

#[derive(Clone, Copy, Debug)]
enum Layout {
    Standard,
    Fortran,
    Reversed,
    EveryOther,
}

/// An owned buffer and how to view it as `rows x cols`.
#[derive(Clone, Debug)]
struct Matrix {
    data: Array2<f64>,
    layout: Layout,
}

impl Matrix {
    fn view(&self) -> ArrayView2<'_, f64> {
        match self.layout {
            Layout::Standard | Layout::Fortran => self.data.view(),
            Layout::Reversed => self.data.slice(s![..;-1, ..;-1]),
            Layout::EveryOther => self.data.slice(s![..;2, ..]),
        }
    }
}

fn matrix(max_rows: usize, cols: impl Strategy<Value = usize>) -> impl Strategy<Value = Matrix> {
    (
        0..=max_rows,
        cols,
        prop::sample::select(vec![
            Layout::Standard,
            Layout::Standard,
            Layout::Fortran,
            Layout::Reversed,
            Layout::EveryOther,
        ]),
    )
        .prop_flat_map(|(r, c, layout)| {
            let stored = if matches!(layout, Layout::EveryOther) {
                2 * r
            } else {
                r
            };
            values(stored * c).prop_map(move |v| {
                let data = if matches!(layout, Layout::Fortran) {
                    Array2::from_shape_vec((stored, c).f(), v).unwrap()
                } else {
                    Array2::from_shape_vec((stored, c), v).unwrap()
                };
                Matrix { data, layout }
            })
        })
}

/// A demonstration and 0..5 sub-tasks: usually pieces of the demonstration or arrays of its
/// width, sometimes anything (0 rows, longer, another width).
fn problem() -> impl Strategy<Value = (Matrix, Vec<Matrix>)> {
    (0usize..4).prop_flat_map(|d| {
        let d_any = prop_oneof![8 => Just(d), 1 => 0usize..5];
        (
            matrix(24, Just(d)),
            prop::collection::vec(matrix(26, d_any), 0..5),
        )
    })
}

fn check_ok(
    seg: &pfcs_core::Segmentation,
    mode: Mode,
    t: usize,
    lens: &[usize],
) -> Result<(), TestCaseError> {
    let m = lens.len();
    prop_assert_eq!(seg.labels.len(), t);
    prop_assert!(
        seg.labels.iter().all(|&l| l >= UNLABELLED && l < m as i64),
        "labels {:?}",
        seg.labels
    );
    let scores = seg.scores().unwrap();
    prop_assert_eq!(scores.dim(), (t, m));
    prop_assert!(
        scores.iter().all(|v| v.is_finite()),
        "Q not finite: {:?}",
        scores
    );
    prop_assert_eq!(seg.curves.len(), m);
    for (c, &len) in seg.curves.iter().zip(lens) {
        prop_assert_eq!(c.len(), t - len + 1);
        prop_assert!(c.iter().all(|v| v.is_finite()));
    }
    match mode {
        Mode::Fill => {
            prop_assert!(seg.labels.iter().all(|&l| l >= 0));
            prop_assert_eq!(&seg.labels, &fill(scores.view()));
        }
        Mode::Gaps => prop_assert_eq!(&seg.labels, &gaps(scores.view(), lens).unwrap()),
    }
    // The runs of the result are scored from the curves; they equal the runs scored from Q.
    let from_q = segments(seg.labels.view(), scores.view()).unwrap();
    prop_assert_eq!(
        seg.segments()
            .iter()
            .map(|r| (r.label, r.start, r.stop))
            .collect::<Vec<_>>(),
        from_q
            .iter()
            .map(|r| (r.label, r.start, r.stop))
            .collect::<Vec<_>>()
    );
    for (a, b) in seg.segments().iter().zip(&from_q) {
        prop_assert!(
            a.score == b.score || (a.score.is_nan() && b.score.is_nan()),
            "{} vs {}",
            a.score,
            b.score
        );
    }
    check_runs(seg.labels.view(), scores.view(), true)
}

/// Runs tile `0..labels.len()` and carry the labels; labels out of range or of the wrong
/// length are an `Err`.
fn check_runs(
    labels: ArrayView1<i64>,
    scores: ArrayView2<f64>,
    exact: bool,
) -> Result<(), TestCaseError> {
    let runs = match segments(labels, scores) {
        Ok(runs) => runs,
        Err(_) => {
            prop_assert!(!exact || labels.len() != scores.nrows());
            return Ok(());
        }
    };
    prop_assert!(exact && labels.len() == scores.nrows());
    let mut pos = 0;
    for r in &runs {
        prop_assert_eq!(r.start, pos);
        prop_assert!(r.stop > r.start);
        prop_assert!(labels
            .slice(s![r.start..r.stop])
            .iter()
            .all(|&l| l == labels[r.start]));
        if let Some(l) = r.label {
            prop_assert!(l < scores.ncols());
            prop_assert!(l as i64 == labels[r.start]);
        } else {
            prop_assert!(r.score.is_nan());
        }
        pos = r.stop;
    }
    prop_assert_eq!(pos, labels.len());
    if exact {
        for w in runs.windows(2) {
            prop_assert!(w[0].label != w[1].label);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { max_shrink_iters: 2000, ..ProptestConfig::default() })]

    #[test]
    fn segmenter_never_panics_and_ok_is_well_formed((demo, subs) in problem()) {
        let x = demo.view();
        let ys: Vec<ArrayView2<f64>> = subs.iter().map(Matrix::view).collect();
        let lens: Vec<usize> = ys.iter().map(|y| y.nrows()).collect();
        for metric in Metric::ALL {
            let valid = validate(metric, x, &ys);
            for mode in [Mode::Fill, Mode::Gaps] {
                for method in [Method::Auto, Method::Direct, Method::Fft] {
                    let out = Segmenter { metric, mode, method, ..Default::default() }.segment(x, &ys);
                    match (&valid, &out) {
                        (Err(v), Err(e)) => prop_assert_eq!(v.to_string(), e.to_string()), // NaN != NaN in PartialEq
                        (Err(v), Ok(_)) => prop_assert!(false, "validate refused ({v}) but segment succeeded"),
                        (Ok(()), Err(e)) => prop_assert!(matches!(e, pfcs_core::Error::Overflow { .. }), "{e}"),
                        (Ok(()), Ok(seg)) => check_ok(seg, mode, x.nrows(), &lens)?,
                    }
                    if let Err(e) = &out {
                        prop_assert!(!e.to_string().is_empty());
                    }
                }
            }
            for (y, &len) in ys.iter().zip(&lens) {
                for method in [Method::Direct, Method::Fft] {
                    if let Ok(c) = similarity(x, *y, metric, method) {
                        prop_assert_eq!(c.len(), x.nrows() - len + 1);
                        prop_assert!(c.iter().all(|v| v.is_finite()));
                    }
                }
            }
        }
    }

    #[test]
    fn warper_never_panics_and_ok_tiles_the_demonstration(
        (demo, subs) in problem(),
        classes in prop::collection::vec(0usize..3, 0..6),
        stride in 0usize..4,
    ) {
        let x = demo.view();
        let ys: Vec<ArrayView2<f64>> = subs.iter().map(Matrix::view).collect();
        // Every occurrence, each without an order and with the classes backwards (an Err
        // with "repeat", and with "once" where a class is missing from the order).
        let runs = [Occurrence::Once, Occurrence::Repeat, Occurrence::Subset]
            .into_iter()
            .flat_map(|o| [(o, false), (o, true)]);
        for (occurrence, ordered) in runs {
            // One class per template (sometimes with a gap in the numbering: an Err).
            let cls: Vec<usize> = (0..ys.len()).map(|i| classes.get(i).copied().unwrap_or(i % 3)).collect();
            let order = ordered.then(|| {
                let mut o = cls.clone();
                o.sort_unstable();
                o.dedup();
                o.reverse();
                o
            });
            let w = Warper { occurrence, stride, order, ..Default::default() };
            match w.segment(x, &ys, &cls) {
                Err(e) => prop_assert!(!e.to_string().is_empty()),
                Ok(segs) => {
                    prop_assert_eq!(segs[0].start, 0);
                    prop_assert_eq!(segs.last().unwrap().stop, x.nrows());
                    for (a, b) in segs.iter().zip(&segs[1..]) {
                        prop_assert_eq!(a.stop, b.start);
                    }
                    for seg in &segs {
                        prop_assert!(seg.stop > seg.start && seg.cost.is_finite() && seg.cost >= 0.0);
                        prop_assert!((0.0..=1.0).contains(&seg.confidence()));
                    }
                }
            }
        }
    }

    #[test]
    fn score_matrix_never_panics(
        demo_len in 0usize..20,
        curves in prop::collection::vec(prop::collection::vec(value(), 0..22), 0..5),
    ) {
        let views: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
        match score_matrix(&views, demo_len) {
            Err(_) => prop_assert!(curves.iter().any(|c| c.is_empty() || c.len() > demo_len)),
            Ok(q) => {
                prop_assert_eq!(q.dim(), (demo_len, curves.len()));
                for (i, c) in curves.iter().enumerate() {
                    let width = demo_len - c.len() + 1;
                    for k in 0..demo_len {
                        let covering: Vec<f64> = (k.saturating_sub(width - 1)..=k.min(c.len() - 1)).map(|n| c[n]).collect();
                        if covering.iter().all(|v| !v.is_nan()) {
                            let want = covering.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                            prop_assert_eq!(q[[k, i]], want, "k={} i={}", k, i);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn fill_and_gaps_never_panic(
        (t, m) in (0usize..14, 0usize..6),
        vals in prop::collection::vec(value(), 14 * 6),
        lengths in prop::collection::vec(prop_oneof![0usize..16, Just(usize::MAX)], 0..7),
        transposed in any::<bool>(),
    ) {
        let q = if transposed {
            Array2::from_shape_vec((m, t), vals[..t * m].to_vec()).unwrap().reversed_axes()
        } else {
            Array2::from_shape_vec((t, m), vals[..t * m].to_vec()).unwrap()
        };
        let f = fill(q.view());
        prop_assert_eq!(f.len(), t);
        let ok = |l: i64| if m == 0 { l == UNLABELLED } else { l >= 0 && l < m as i64 };
        prop_assert!(f.iter().all(|&l| ok(l)), "fill labels {:?}", f);
        match gaps(q.view(), &lengths) {
            Err(_) => prop_assert_ne!(lengths.len(), m),
            Ok(z) => {
                prop_assert_eq!(lengths.len(), m);
                prop_assert_eq!(z.len(), t);
                prop_assert!(z.iter().all(|&l| l >= UNLABELLED && l < m as i64));
                // each sub-task at most once, in one run of at most its length
                let runs = segments(z.view(), q.view()).unwrap();
                for (i, &len) in lengths.iter().enumerate() {
                    let mine: Vec<_> = runs.iter().filter(|r| r.label == Some(i)).collect();
                    prop_assert!(mine.len() <= 1);
                    prop_assert!(mine.iter().all(|r| r.stop - r.start <= len));
                }
                check_runs(z.view(), q.view(), true)?;
            }
        }
    }

    #[test]
    fn segments_never_panic(
        labels in prop::collection::vec(-3i64..9, 0..20),
        (rows, cols) in (0usize..22, 0usize..5),
        vals in prop::collection::vec(value(), 22 * 5),
    ) {
        let q = Array2::from_shape_vec((rows, cols), vals[..rows * cols].to_vec()).unwrap();
        let in_range = |l: i64| l == UNLABELLED || (0..cols as i64).contains(&l);
        let exact = labels.iter().all(|&l| in_range(l));
        check_runs(ArrayView1::from(&labels), q.view(), exact)?;
    }
}

/// Labels outside `-1..M` are an `Err`, not a panic or a silently unlabelled run.
#[test]
fn segments_with_out_of_range_labels_are_an_err() {
    let q = Array2::<f64>::zeros((3, 2));
    let e = segments(ndarray::arr1(&[0, 5, -2]).view(), q.view()).unwrap_err();
    assert!(e.to_string().contains("label 5"), "{e}");
}

/// A demonstration length whose `T x M` matrix cannot exist is an `Err`.
#[test]
fn score_matrix_with_an_impossible_size_is_an_err() {
    let curve = [1.0];
    assert!(score_matrix(&[&curve[..], &curve[..]], usize::MAX).is_err());
}

/// A demonstration of 2^62 samples (a zero-stride view of one value: no memory) is refused
/// as too large before anything is scanned or allocated.
#[test]
fn a_result_that_cannot_be_addressed_is_refused_up_front() {
    let one = [0.0f64];
    let huge = ArrayView2::from_shape((1usize << 62, 1).strides((0, 1)), &one[..]).unwrap();
    let sub = ArrayView2::from_shape((3, 1).strides((0, 1)), &one[..]).unwrap();
    for metric in Metric::ALL {
        let e = Segmenter {
            metric,
            ..Default::default()
        }
        .segment(huge, &[sub, sub])
        .unwrap_err();
        assert!(matches!(e, pfcs_core::Error::TooLarge { .. }), "{e}");
        assert!(e.to_string().contains("bytes"), "{e}");
    }
}
