//! Properties of the public API: FFT equals the definition, results do not depend on the
//! thread count, ties follow SPEC.md, bad input is an `Err`.

use ndarray::{s, Array2, ArrayView2};
use pfcs_core::{similarity, Error, Method, Metric, Mode, Segmenter};
use proptest::prelude::*;

/// `Σ |SIM term|` per offset and the size of the expanded SSE terms: the scale FFT rounding
/// is measured against.
fn scales(metric: Metric, x: ArrayView2<f64>, y: ArrayView2<f64>) -> Vec<f64> {
    let (t, ty) = (x.nrows(), y.nrows());
    let c: Vec<f64> = (0..x.ncols())
        .map(|j| x.column(j).mean().unwrap())
        .collect();
    (0..=t - ty)
        .map(|n| {
            let mut total = 0.0;
            for m in 0..ty {
                let (a, b) = (y.row(m), x.row(m + n));
                total += match metric {
                    Metric::Ccs => a.iter().zip(b).map(|(p, q)| (p * q).abs()).sum::<f64>(),
                    Metric::Sse => a
                        .iter()
                        .zip(b)
                        .zip(&c)
                        .map(|((p, q), c)| (p - c).powi(2) + (q - c).powi(2))
                        .sum(),
                    Metric::Cos => 1.0,
                };
            }
            total
        })
        .collect()
}

fn matrix(rows: usize, cols: usize, values: &[f64]) -> Array2<f64> {
    Array2::from_shape_fn((rows, cols), |(r, c)| values[(r * cols + c) % values.len()])
}

fn assert_fft_matches(metric: Metric, x: &Array2<f64>, y: &Array2<f64>) {
    let direct = similarity(x.view(), y.view(), metric, Method::Direct).unwrap();
    let fft = similarity(x.view(), y.view(), metric, Method::Fft).unwrap();
    let scale = scales(metric, x.view(), y.view());
    for (n, ((a, b), s)) in direct.iter().zip(&fft).zip(&scale).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * s + 1e-300,
            "{metric} offset {n}: direct {a} fft {b} scale {s}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn fft_equals_direct(
        t in 2usize..300, d in 1usize..5, frac in 0.0f64..1.0, offset in prop::sample::select(vec![0.0, 1e3, -5e2]),
        motion in prop::sample::select(vec![1.0, 1e-3]), values in prop::collection::vec(-1.0f64..1.0, 64..256),
    ) {
        let x = matrix(t, d, &values).mapv(|v| offset + motion * v);
        let ty = 2 + ((t - 2) as f64 * frac) as usize;
        let y = x.slice(s![t - ty.., ..]).mapv(|v| v + motion * 0.01);
        for metric in Metric::ALL {
            assert_fft_matches(metric, &x, &y);
        }
    }
}

#[test]
fn fft_equals_direct_on_long_blocks_and_constant_stretches() {
    let t = 40_000;
    let mut x = Array2::from_shape_fn((t, 3), |(r, c)| {
        1e3 + 1e-3 * ((r * (c + 3)) as f64 * 0.001).sin()
    });
    x.slice_mut(s![5000..9000, ..]).fill(1e3); // zero tangents
    let y = x.slice(s![4000..6000, ..]).to_owned();
    for metric in Metric::ALL {
        assert_fft_matches(metric, &x, &y);
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    // Many blocks, and one block (on one thread its sub-task spectra are made inline).
    for (t, apart, len, blocks) in [(300_000, 50_000, 1500, 20..1000), (3000, 400, 1000, 1..2)] {
        thread_count_invariance(t, apart, len, blocks);
    }
}

fn thread_count_invariance(t: usize, apart: usize, len: usize, blocks: std::ops::Range<usize>) {
    let x = Array2::from_shape_fn((t, 3), |(r, c)| {
        ((r as f64) * 0.0007 * (c + 1) as f64).sin() + 1e-3 * ((r * 7919 + c) % 101) as f64
    });
    let ys: Vec<Array2<f64>> = (0..4)
        .map(|i| {
            x.slice(s![i * apart..i * apart + len + len / 5 * i, ..])
                .to_owned()
        })
        .collect();
    let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
    let lens: Vec<usize> = ys.iter().map(|y| y.nrows()).collect();
    for metric in Metric::ALL {
        let plan = pfcs_core::plan(metric, t, &lens, 3, Method::Fft).unwrap();
        assert!(blocks.contains(&plan.blocks), "{metric}: {plan:?}");
        for mode in [Mode::Fill, Mode::Gaps] {
            let run = |threads| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    Segmenter {
                        metric,
                        mode,
                        method: Method::Fft,
                        ..Default::default()
                    }
                    .segment(x.view(), &views)
                    .unwrap()
                })
            };
            let (a, b, c) = (run(1), run(2), run(3));
            assert_eq!(a.labels, b.labels);
            assert_eq!(a.labels, c.labels);
            let bits = |s: &pfcs_core::Segmentation| {
                s.scores()
                    .unwrap()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&a), bits(&b), "{metric} {mode}");
            assert_eq!(bits(&a), bits(&c), "{metric} {mode}");
        }
    }
}

#[test]
fn identical_sub_tasks_tie_to_the_lowest_index() {
    let x = Array2::from_shape_fn((200, 2), |(r, c)| ((r * (c + 1)) as f64 * 0.05).cos());
    let y = x.slice(s![50..90, ..]).to_owned();
    for metric in Metric::ALL {
        for method in [Method::Direct, Method::Fft] {
            let fill = Segmenter {
                metric,
                mode: Mode::Fill,
                method,
                ..Default::default()
            }
            .segment(x.view(), &[y.view(), y.view()])
            .unwrap();
            assert!(fill.labels.iter().all(|&l| l == 0), "{metric} {method}");
            let gaps = Segmenter {
                metric,
                mode: Mode::Gaps,
                method,
                ..Default::default()
            }
            .segment(x.view(), &[y.view(), y.view()])
            .unwrap();
            // The first copy takes its best window; the second copy goes next to it.
            assert_eq!(
                gaps.labels.iter().filter(|&&l| l == 0).count(),
                40,
                "{metric} {method}"
            );
            assert!(gaps.labels.iter().any(|&l| l == 1), "{metric} {method}");
        }
    }
}

#[test]
fn each_metric_finds_an_exact_copy() {
    let x = Array2::from_shape_fn((500, 3), |(r, c)| {
        ((r * (c + 2)) as f64 * 0.013).sin() * (1.0 + c as f64)
    });
    let y = x.slice(s![210..290, ..]).to_owned();
    for metric in [Metric::Sse, Metric::Cos] {
        for method in [Method::Direct, Method::Fft] {
            let s = similarity(x.view(), y.view(), metric, method).unwrap();
            let best =
                s.iter().enumerate().fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, &v)| if v > b.1 { (i, v) } else { b },
                );
            assert_eq!(best.0, 210, "{metric} {method}");
        }
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let x = Array2::<f64>::zeros((10, 2));
    let y = Array2::<f64>::zeros((3, 2));
    let seg = |metric, x: ArrayView2<f64>, ys: &[ArrayView2<f64>]| {
        Segmenter {
            metric,
            ..Default::default()
        }
        .segment(x, ys)
        .map(|_| ())
    };
    assert_eq!(
        seg(Metric::Cos, Array2::zeros((0, 2)).view(), &[y.view()]),
        Err(Error::EmptyDemo)
    );
    assert_eq!(
        seg(
            Metric::Cos,
            Array2::zeros((5, 0)).view(),
            &[Array2::zeros((2, 0)).view()]
        ),
        Err(Error::NoDimensions)
    );
    assert_eq!(seg(Metric::Cos, x.view(), &[]), Err(Error::NoSubtasks));
    assert!(matches!(
        seg(Metric::Cos, x.view(), &[Array2::zeros((3, 3)).view()]),
        Err(Error::DimensionMismatch {
            subtask: 0,
            expected: 2,
            found: 3
        })
    ));
    assert!(matches!(
        seg(
            Metric::Cos,
            x.view(),
            &[y.view(), Array2::zeros((1, 2)).view()]
        ),
        Err(Error::SubtaskTooShort { subtask: 1, .. })
    ));
    assert!(seg(Metric::Ccs, x.view(), &[Array2::zeros((1, 2)).view()]).is_ok());
    assert!(matches!(
        seg(Metric::Sse, x.view(), &[Array2::zeros((0, 2)).view()]),
        Err(Error::SubtaskTooShort { .. })
    ));
    assert!(matches!(
        seg(Metric::Sse, x.view(), &[Array2::zeros((11, 2)).view()]),
        Err(Error::SubtaskTooLong {
            subtask: 0,
            len: 11,
            demo_len: 10
        })
    ));
    let mut bad = x.clone();
    bad[[4, 1]] = f64::NAN;
    let e = seg(Metric::Sse, bad.view(), &[y.view()]).unwrap_err();
    assert!(matches!(e, Error::NonFinite { row: 4, col: 1, .. }));
    assert!(e.to_string().contains("row 4, column 1"), "{e}");
    let huge = Array2::from_elem((10, 2), 1e200);
    for metric in [Metric::Ccs, Metric::Sse] {
        let mut h = huge.clone();
        h[[3, 0]] = -1e200;
        assert!(
            matches!(
                seg(metric, h.view(), &[huge.slice(s![..3, ..])]),
                Err(Error::Overflow { subtask: 0 })
            ),
            "{metric}"
        );
    }
    let e = "cross".parse::<Metric>().unwrap_err().to_string();
    assert!(e.contains("ccs, sse, cos"), "{e}");
}

#[test]
fn huge_values_give_finite_curves_or_an_overflow_error() {
    // Scales from well inside to well beyond the bound that lets finite curves go
    // unchecked (about 1e150 here): every result is finite curves or Error::Overflow.
    let x = Array2::from_shape_fn((400, 3), |(r, c)| ((r * 7 + c * 3) % 11) as f64 - 5.0);
    let y = x.slice(s![100..160, ..]).mapv(|v| v * 0.5);
    let mut errors = 0;
    for k in (440..=540).step_by(4) {
        let g = 2f64.powi(k);
        let (xs, ys) = (x.mapv(|v| v * g), y.mapv(|v| v * g));
        for metric in [Metric::Ccs, Metric::Sse] {
            for method in [Method::Direct, Method::Fft] {
                let seg = Segmenter {
                    metric,
                    method,
                    ..Default::default()
                };
                match seg.segment(xs.view(), &[ys.view()]) {
                    Ok(s) => assert!(
                        s.curves[0].iter().all(|v| v.is_finite()),
                        "{metric} {method} 2^{k}"
                    ),
                    Err(Error::Overflow { subtask: 0 }) => errors += 1,
                    Err(e) => panic!("{metric} {method} 2^{k}: {e}"),
                }
                match seg.labels(xs.view(), &[ys.view()]) {
                    Ok(_) | Err(Error::Overflow { subtask: 0 }) => {}
                    Err(e) => panic!("labels {metric} {method} 2^{k}: {e}"),
                }
            }
        }
    }
    assert!(errors > 0, "the sweep reaches scales that overflow");
}

#[test]
fn cos_with_zero_tangents_is_zero_not_nan() {
    let x = Array2::<f64>::ones((30, 2));
    let y = Array2::<f64>::ones((5, 2));
    for method in [Method::Direct, Method::Fft] {
        let s = similarity(x.view(), y.view(), Metric::Cos, method).unwrap();
        assert!(s.iter().all(|&v| v == 0.0), "{method}: {s:?}");
    }
}

#[test]
fn strided_and_fortran_views_give_the_same_curves() {
    // Every width the row-major paths are specialised for (1..=8), and one beyond.
    for d in 1..=9 {
        let x = Array2::from_shape_fn((400, d), |(r, c)| ((r + 5 * c) as f64 * 0.031).sin() + 3.0);
        let y = x.slice(s![100..160, ..]).to_owned();
        let xf = x.t().as_standard_layout().t().to_owned(); // Fortran order
        let xr = x.slice(s![..;-1, ..]).to_owned();
        let xr = xr.slice(s![..;-1, ..]); // negative strides, same values as x
        for metric in Metric::ALL {
            for method in [Method::Direct, Method::Fft] {
                let a = similarity(x.view(), y.view(), metric, method).unwrap();
                assert_eq!(
                    a,
                    similarity(xf.view(), y.view(), metric, method).unwrap(),
                    "d {d}"
                );
                assert_eq!(
                    a,
                    similarity(xr, y.t().t(), metric, method).unwrap(),
                    "d {d}"
                );
            }
        }
    }
}

#[test]
fn labels_only_equals_the_full_segmentation() {
    // Long enough for several pieces of the labels-only path, with sub-tasks of mixed length.
    for (t, lens) in [
        (700_000usize, vec![3000usize, 1700, 40]),
        (600_000, vec![3, 5]),
        (5_000, vec![4_999, 2]),
        (30, vec![30, 7]),
    ] {
        let x = Array2::from_shape_fn((t, 3), |(r, c)| {
            ((r as f64) * 0.0011 * (c + 1) as f64).sin() + 1e-3 * ((r * 31 + c) % 97) as f64
        });
        let ys: Vec<Array2<f64>> = lens
            .iter()
            .enumerate()
            .map(|(i, &l)| {
                x.slice(s![(i * 977) % (t - l + 1)..(i * 977) % (t - l + 1) + l, ..])
                    .to_owned()
            })
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        for metric in Metric::ALL {
            if metric == Metric::Cos && lens.iter().any(|&l| l < 2) {
                continue;
            }
            for method in [Method::Auto, Method::Direct, Method::Fft] {
                if method == Method::Direct && t * lens.iter().max().unwrap() > 10_000_000 {
                    continue; // the definition at this size is slow
                }
                let seg = Segmenter {
                    metric,
                    mode: Mode::Fill,
                    method,
                    ..Default::default()
                };
                let full = seg.segment(x.view(), &views).unwrap().labels;
                assert_eq!(
                    seg.labels(x.view(), &views).unwrap(),
                    full,
                    "{metric} {method} T={t}"
                );
            }
        }
    }
}
