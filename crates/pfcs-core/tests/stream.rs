//! The online segmenter: scores equal the offline curves, detections of sub-tasks placed at
//! known positions are exact, memory is bounded, bad input is an `Err`.

use ndarray::{concatenate, s, Array2, Axis};
use pfcs_core::{similarity, Detection, Error, Input, Method, Metric, StreamSegmenter};

/// A deterministic pseudo-random walk, `t x d`.
fn walk(t: usize, d: usize, seed: u64) -> Array2<f64> {
    let mut s = seed;
    let mut x = Array2::zeros((t, d));
    for r in 0..t {
        for c in 0..d {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let step = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            x[[r, c]] = if r == 0 {
                0.3 * c as f64
            } else {
                x[[r - 1, c]] + 0.01 * step
            };
        }
    }
    x
}

/// Pushes every row, returning the detections with the index of the sample whose push
/// returned them (`usize::MAX` for `finish`).
fn run(stream: &mut StreamSegmenter, x: &Array2<f64>) -> Vec<(Detection, usize)> {
    let mut out = Vec::new();
    for (k, row) in x.rows().into_iter().enumerate() {
        out.extend(
            stream
                .push(&row.to_vec())
                .unwrap()
                .into_iter()
                .map(|d| (d, k)),
        );
    }
    out.extend(stream.finish().into_iter().map(|d| (d, usize::MAX)));
    out
}

/// `Σ |SIM term|` of a window: the scale rounding is measured against (as in engine.rs).
fn scale(metric: Metric, x: &Array2<f64>, y: &Array2<f64>, n: usize) -> f64 {
    let c: Vec<f64> = (0..x.ncols())
        .map(|j| x.column(j).mean().unwrap())
        .collect();
    (0..y.nrows())
        .map(|m| {
            let (a, b) = (y.row(m), x.row(m + n));
            match metric {
                Metric::Ccs => a.iter().zip(b).map(|(p, q)| (p * q).abs()).sum::<f64>(),
                Metric::Sse => a
                    .iter()
                    .zip(b)
                    .zip(&c)
                    .map(|((p, q), c)| (p - c).powi(2) + (q - c).powi(2))
                    .sum(),
                Metric::Cos => 1.0,
            }
        })
        .sum()
}

#[test]
fn window_scores_equal_the_offline_curves() {
    for (trial, d) in [(0u64, 1usize), (1, 2), (2, 3), (3, 7), (4, 9)] {
        let x = walk(400, d, 17 + trial).mapv(|v| v + 5.0 * trial as f64);
        let mut x = x;
        x.slice_mut(s![100..130, ..]).fill(1.0); // constant stretch: zero tangents
        let ys: Vec<Array2<f64>> = [2usize, 3, 9, 16, 41, 64]
            .iter()
            .enumerate()
            .map(|(i, &len)| {
                x.slice(s![30 * i..30 * i + len, ..])
                    .mapv(|v| v + 0.001 * (i as f64))
            })
            .collect();
        for metric in Metric::ALL {
            let direct: Vec<_> = ys
                .iter()
                .map(|y| similarity(x.view(), y.view(), metric, Method::Direct).unwrap())
                .collect();
            let fft: Vec<_> = ys
                .iter()
                .map(|y| similarity(x.view(), y.view(), metric, Method::Fft).unwrap())
                .collect();
            let mut stream = StreamSegmenter::new(ys.clone(), metric).unwrap();
            let mut checked = 0;
            for (k, row) in x.rows().into_iter().enumerate() {
                stream.push(&row.to_vec()).unwrap();
                for (i, got) in stream.latest_scores().into_iter().enumerate() {
                    let t = ys[i].nrows();
                    if k + 1 < t {
                        assert_eq!(got, None);
                        continue;
                    }
                    let (n, got) = (k + 1 - t, got.unwrap());
                    // The same sum in the same order as the direct method: bit for bit.
                    assert_eq!(
                        got.to_bits(),
                        direct[i][n].to_bits(),
                        "{metric} d={d} sub-task {i} offset {n}"
                    );
                    let tol = 1e-9 * scale(metric, &x, &ys[i], n).max(got.abs()) + 1e-300;
                    assert!(
                        (got - fft[i][n]).abs() <= tol,
                        "{metric} d={d} sub-task {i} offset {n}: {got} vs fft {}",
                        fft[i][n]
                    );
                    checked += 1;
                }
            }
            assert_eq!(
                checked,
                ys.iter().map(|y| 400 - y.nrows() + 1).sum::<usize>()
            );
        }
    }
}

/// Three distinct motions of different lengths, each a sequence of steps in its own
/// direction pattern.
fn motions(d: usize) -> Vec<Array2<f64>> {
    let shape = |len: usize, f: &dyn Fn(usize, usize) -> f64| {
        Array2::from_shape_fn((len, d), |(r, c)| f(r, c))
    };
    vec![
        shape(40, &|r, c| if c == 0 { r as f64 * 0.1 } else { 0.0 }),
        shape(55, &|r, c| ((r as f64) * 0.15 + c as f64).sin()),
        shape(47, &|r, c| {
            if c == 1 {
                -(r as f64) * 0.05
            } else {
                (r as f64 * 0.3).cos() * 0.2
            }
        }),
    ]
}

/// Concatenates pieces, shifting each to start where the previous one ended.
fn chain(pieces: &[Array2<f64>]) -> Array2<f64> {
    let mut out: Vec<Array2<f64>> = Vec::new();
    let mut end = vec![0.0; pieces[0].ncols()];
    for p in pieces {
        let mut q = p.clone();
        for (c, e) in end.iter().enumerate() {
            let first = p[[0, c]];
            q.column_mut(c).mapv_inplace(|v| v - first + e);
        }
        end = q.row(q.nrows() - 1).to_vec();
        out.push(q);
    }
    let views: Vec<_> = out.iter().map(|a| a.view()).collect();
    concatenate(Axis(0), &views).unwrap()
}

#[test]
fn sub_tasks_placed_at_known_positions_are_found_exactly() {
    let d = 3;
    let ys = motions(d);
    // Filler far away from every sub-task (SSE) and with its own direction pattern (COS).
    let filler = |len: usize, seed: u64| walk(len, d, seed).mapv(|v| v * 50.0);
    let order = [2usize, 0, 1, 0];
    let mut pieces = vec![filler(23, 1)];
    let mut expect = Vec::new();
    let mut at = 23;
    for (p, &i) in order.iter().enumerate() {
        pieces.push(ys[i].clone());
        expect.push((i, at, at + ys[i].nrows()));
        at += ys[i].nrows();
        let gap = 17 + 7 * p; // shorter than every sub-task: no room for a detection in between
        pieces.push(filler(gap, 10 + p as u64));
        at += gap;
    }
    let x = chain(&pieces);
    // SSE needs the copies at their original positions; COS only their shape.
    let mut x_sse = x.clone();
    for &(i, start, stop) in &expect {
        x_sse.slice_mut(s![start..stop, ..]).assign(&ys[i]);
    }
    for (metric, x) in [(Metric::Sse, &x_sse), (Metric::Cos, &x)] {
        let mut stream = StreamSegmenter::new(ys.clone(), metric).unwrap();
        let found = run(&mut stream, x);
        let got: Vec<_> = found
            .iter()
            .map(|(det, _)| (det.subtask, det.start, det.stop))
            .collect();
        assert_eq!(got, expect, "{metric}");
        for (det, reported) in &found {
            let t = ys[det.subtask].nrows();
            // The score is the exact copy's: 0 for SSE, t - 1 tangents for COS.
            let best = if metric == Metric::Sse {
                0.0
            } else {
                (t - 1) as f64
            };
            assert!((det.score - best).abs() < 1e-9, "{metric} {det:?}");
            // Reported no later than T_max - 1 samples after the window's last sample.
            if *reported != usize::MAX {
                assert!(
                    *reported <= det.stop - 1 + stream.latency(),
                    "{metric} {det:?} at {reported}"
                );
                assert!(*reported >= det.stop - 1, "{metric} {det:?} at {reported}");
            }
        }
    }
}

#[test]
fn detections_never_overlap_include_the_best_window_and_restart_after_finish() {
    let x = walk(3000, 2, 99);
    let ys: Vec<Array2<f64>> = vec![
        x.slice(s![100..180, ..]).to_owned(),
        x.slice(s![900..1010, ..]).mapv(|v| v + 0.002),
        walk(60, 2, 5),
    ];
    for metric in Metric::ALL {
        let mut stream = StreamSegmenter::new(ys.clone(), metric).unwrap();
        let first: Vec<Detection> = run(&mut stream, &x).into_iter().map(|(d, _)| d).collect();
        assert!(!first.is_empty());
        for w in first.windows(2) {
            assert!(w[0].stop <= w[1].start, "{metric} {w:?}");
        }
        for det in &first {
            assert_eq!(det.stop - det.start, ys[det.subtask].nrows());
            let curve =
                similarity(x.view(), ys[det.subtask].view(), metric, Method::Direct).unwrap();
            assert_eq!(det.score, curve[det.start]);
        }
        // The globally best window is detected.
        let (mut bi, mut bn, mut bv) = (0, 0, f64::NEG_INFINITY);
        for (i, y) in ys.iter().enumerate() {
            let curve = similarity(x.view(), y.view(), metric, Method::Direct).unwrap();
            for (n, &v) in curve.iter().enumerate() {
                if v > bv {
                    (bi, bn, bv) = (i, n, v);
                }
            }
        }
        assert!(
            first.iter().any(|d| d.subtask == bi && d.start == bn),
            "{metric}: best ({bi}, {bn}) not in {first:?}"
        );
        // finish resets: the same recording again gives the same detections.
        let again: Vec<Detection> = run(&mut stream, &x).into_iter().map(|(d, _)| d).collect();
        assert_eq!(first, again, "{metric}");
        assert_eq!(stream.samples_seen(), 0);
    }
}

#[test]
fn memory_stays_bounded_over_a_million_samples() {
    let d = 3;
    let ys = motions(d);
    // A recording that repeats the sub-tasks (so detections keep coming) between filler.
    let period = chain(&[
        ys[0].clone(),
        walk(20, d, 3),
        ys[1].clone(),
        walk(25, d, 4),
        ys[2].clone(),
        walk(30, d, 5),
    ]);
    let p = period.nrows();
    let m = ys.len();
    let t_max = ys.iter().map(|y| y.nrows()).max().unwrap();
    let sum_t: usize = ys.iter().map(|y| y.nrows()).sum();
    let mut stream = StreamSegmenter::new(ys, Metric::Cos).unwrap();
    let mut detections = 0usize;
    let mut baseline = 0;
    let mut sample = vec![0.0; d];
    let total = 1_000_000;
    for k in 0..total {
        // Continue the pattern from where the previous period ended (positions drift; COS
        // only sees directions).
        let r = k % p;
        for c in 0..d {
            sample[c] = period[[r, c]] + (k / p) as f64 * (period[[p - 1, c]] - period[[0, c]]);
        }
        detections += stream.push(&sample).unwrap().len();
        if k == 10_000 {
            baseline = stream.buffered();
        }
        if k > 10_000 && k % 100_000 == 0 {
            assert_eq!(stream.buffered(), baseline, "grew by sample {k}");
        }
    }
    detections += stream.finish().len();
    assert_eq!(stream.buffered(), baseline);
    // O(Σ t_i d + M T_max): far below the recording's size.
    let bound = sum_t * d + 2 * (t_max + 1) * d + 2 * m * t_max + 3 * d + m + 64;
    assert!(baseline <= bound, "{baseline} > {bound}");
    assert!(baseline < total / 100);
    // Each period holds every sub-task once.
    assert!(
        detections >= total / p,
        "{detections} detections in {} periods",
        total / p
    );
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let y = walk(10, 2, 1);
    // Construction.
    assert_eq!(
        StreamSegmenter::new(vec![], Metric::Cos).unwrap_err(),
        Error::NoSubtasks
    );
    assert_eq!(
        StreamSegmenter::new(vec![Array2::zeros((3, 0))], Metric::Cos).unwrap_err(),
        Error::NoDimensions
    );
    assert!(matches!(
        StreamSegmenter::new(vec![y.clone(), Array2::zeros((4, 3))], Metric::Sse).unwrap_err(),
        Error::DimensionMismatch {
            subtask: 1,
            expected: 2,
            found: 3
        }
    ));
    assert!(matches!(
        StreamSegmenter::new(vec![y.clone(), Array2::zeros((1, 2))], Metric::Cos).unwrap_err(),
        Error::SubtaskTooShort {
            subtask: 1,
            len: 1,
            min: 2,
            ..
        }
    ));
    assert!(StreamSegmenter::new(vec![Array2::zeros((1, 2))], Metric::Ccs).is_ok());
    assert!(matches!(
        StreamSegmenter::new(vec![Array2::zeros((0, 2))], Metric::Ccs).unwrap_err(),
        Error::SubtaskTooShort { .. }
    ));
    let mut bad = y.clone();
    bad[[3, 1]] = f64::INFINITY;
    assert!(matches!(
        StreamSegmenter::new(vec![y.clone(), bad], Metric::Cos).unwrap_err(),
        Error::NonFinite {
            input: Input::Subtask(1),
            row: 3,
            col: 1,
            ..
        }
    ));

    // Samples: rejected ones leave the stream as it was.
    let x = walk(200, 2, 8);
    for metric in Metric::ALL {
        let mut clean = StreamSegmenter::new(vec![y.clone()], metric).unwrap();
        let expect = run(&mut clean, &x);
        let mut stream = StreamSegmenter::new(vec![y.clone()], metric).unwrap();
        let mut got = Vec::new();
        for (k, row) in x.rows().into_iter().enumerate() {
            if k == 50 {
                assert!(matches!(stream.push(&[1.0]), Err(Error::ShapeMismatch(_))));
                assert!(matches!(
                    stream.push(&[1.0, 2.0, 3.0]),
                    Err(Error::ShapeMismatch(_))
                ));
                assert!(matches!(stream.push(&[]), Err(Error::ShapeMismatch(_))));
                let e = stream.push(&[0.5, f64::NAN]).unwrap_err();
                assert!(
                    matches!(
                        e,
                        Error::NonFinite {
                            input: Input::Demo,
                            row: 50,
                            col: 1,
                            ..
                        }
                    ),
                    "{e:?}"
                );
                assert!(e.to_string().contains("row 50, column 1"), "{e}");
                assert!(stream.push(&[f64::NEG_INFINITY, 0.0]).is_err());
            }
            got.extend(
                stream
                    .push(&row.to_vec())
                    .unwrap()
                    .into_iter()
                    .map(|d| (d, k)),
            );
        }
        got.extend(stream.finish().into_iter().map(|d| (d, usize::MAX)));
        assert_eq!(got, expect, "{metric}");
    }

    // Overflow of the similarity itself.
    let huge = Array2::from_elem((3, 2), 1e200);
    for metric in [Metric::Sse, Metric::Ccs] {
        let mut stream = StreamSegmenter::new(vec![huge.clone()], metric).unwrap();
        stream.push(&[-1e200, -1e200]).unwrap();
        stream.push(&[-1e200, -1e200]).unwrap();
        assert_eq!(
            stream.push(&[-1e200, -1e200]).unwrap_err(),
            Error::Overflow { subtask: 0 }
        );
        assert_eq!(stream.samples_seen(), 2);
        assert!(stream.finish().is_empty());
    }
    // A stream shorter than every sub-task detects nothing.
    let mut short = StreamSegmenter::new(vec![y.clone()], Metric::Cos).unwrap();
    short.push(&[0.0, 0.0]).unwrap();
    assert!(short.finish().is_empty());
    assert!(short.finish().is_empty());
}
