//! The online warp equals the offline one: everything a `WarpStream` emits, concatenated,
//! is `Warper { runner_up: false, .. }.segment(..)` on the whole recording, on random cases
//! for every occurrence, known orders, strides 1 to 4 and random chunk sizes; memory stays
//! bounded on a long stream and segments come out before the end.

use ndarray::{s, Array2, ArrayView2};
use pfcs_core::{
    Error, Features, Kind, Occurrence, WarpSegment, WarpSegmenter, WarpStream, Warper,
};

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi - lo + 1)
    }
    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
}

fn walk(rng: &mut Rng, n: usize, d: usize) -> Array2<f64> {
    let mut out = Array2::zeros((n, d));
    for k in 0..n {
        for c in 0..d {
            out[[k, c]] = if k == 0 { 0.0 } else { out[[k - 1, c]] } + rng.unit() - 0.5;
        }
    }
    out
}

/// `y` played at a random speed, plus noise.
fn warped(rng: &mut Rng, y: &Array2<f64>, noise: f64) -> Array2<f64> {
    let speed = 0.6 + 1.2 * rng.unit();
    let n = ((y.nrows() as f64 / speed).round() as usize).max(1);
    let mut out = Array2::zeros((n, y.ncols()));
    for i in 0..n {
        let src = (i * y.nrows() / n).min(y.nrows() - 1);
        for c in 0..y.ncols() {
            out[[i, c]] = y[[src, c]] + noise * (rng.unit() - 0.5);
        }
    }
    out
}

/// What a stream emitted, with the samples seen when it did, and its finish's result.
type Streamed = (Vec<(WarpSegment, usize)>, Result<Vec<WarpSegment>, Error>);

/// A warper, templates, their classes and a demonstration.
type LagCase = (Warper, Vec<Array2<f64>>, Vec<usize>, Array2<f64>);

/// Pushes `demo` in random chunks (single samples or `push_many`), returning everything
/// emitted with the samples seen when it was, and the finish's result.
fn stream_all(rng: &mut Rng, stream: &mut WarpStream, demo: &Array2<f64>) -> Streamed {
    let mut got = Vec::new();
    let mut k = 0;
    while k < demo.nrows() {
        let n = rng.range(1, 9).min(demo.nrows() - k);
        let segs = if n == 1 {
            stream.push(demo.row(k).as_slice().unwrap()).unwrap()
        } else {
            stream.push_many(demo.slice(s![k..k + n, ..])).unwrap()
        };
        k += n;
        got.extend(segs.into_iter().map(|s| (s, k)));
    }
    let tail = stream.finish();
    (got, tail)
}

fn same(offline: &[WarpSegment], online: &[WarpSegment]) -> Result<(), String> {
    let key = |v: &[WarpSegment]| -> Vec<(usize, usize, usize, usize)> {
        v.iter()
            .map(|s| (s.class, s.template, s.start, s.stop))
            .collect()
    };
    if key(offline) != key(online) {
        return Err(format!("{:?}\n vs {:?}", key(offline), key(online)));
    }
    for (a, b) in offline.iter().zip(online) {
        if (a.cost - b.cost).abs() > 1e-9 * a.cost.abs().max(b.cost.abs()).max(1e-300) {
            return Err(format!("cost {} vs {}", a.cost, b.cost));
        }
    }
    Ok(())
}

/// Whether two chains cost the same (to a relative `1e-9`): of chains that tie, the
/// relaxation that certifies the exact programme's optimum ([`Warper::certify`]) may give
/// another than the programme and the stream.
fn equal_cost(a: &[WarpSegment], b: &[WarpSegment]) -> Result<(), String> {
    let (ca, cb) = (
        a.iter().map(|s| s.cost).sum::<f64>(),
        b.iter().map(|s| s.cost).sum::<f64>(),
    );
    if (ca - cb).abs() > 1e-9 * ca.abs().max(cb.abs()).max(1e-300) {
        return Err(format!("chains of cost {ca} vs {cb}"));
    }
    Ok(())
}

/// `demo` streamed through `warper` (random chunks) against the offline warp: `Ok(None)`
/// where both refuse it, else the stream's segments and how many were final before the end.
fn versus_offline(
    rng: &mut Rng,
    warper: &Warper,
    views: &[ArrayView2<f64>],
    classes: &[usize],
    demo: &Array2<f64>,
) -> Result<Option<(Vec<WarpSegment>, usize)>, String> {
    // the exact programme alone (the stream's); certified below
    let programme = Warper {
        certify: false,
        ..warper.clone()
    };
    let offline = programme.segment(demo.view(), views, classes);
    let mut stream = WarpStream::new(warper, views, classes).unwrap();
    let (got, tail) = stream_all(rng, &mut stream, demo);
    let Ok(offline) = offline else {
        return match tail {
            Err(_) => Ok(None),
            Ok(_) => Err("offline fails, the stream not".into()),
        };
    };
    let early = got.len();
    let mut online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
    online.extend(tail.map_err(|e| format!("the stream fails: {e}"))?);
    same(&offline, &online)?;
    let certified = warper.segment(demo.view(), views, classes);
    equal_cost(&certified.map_err(|e| e.to_string())?, &online)?;
    Ok(Some((online, early)))
}

/// A random case: templates, classes, a demonstration made of warped templates with noise,
/// and the sequence of classes it was made of.
fn case(
    rng: &mut Rng,
    occurrence: Occurrence,
) -> (Vec<Array2<f64>>, Vec<usize>, Array2<f64>, Vec<usize>) {
    let d = rng.range(1, 3);
    let n_classes = rng.range(2, 4);
    let mut classes: Vec<usize> = (0..n_classes).collect();
    for _ in 0..rng.below(3) {
        classes.push(rng.below(n_classes));
    }
    // a quarter of the cases on a coarse grid without noise: exact ties everywhere
    let grid = rng.below(4) == 0;
    let templates: Vec<Array2<f64>> = classes
        .iter()
        .map(|_| {
            let n = rng.range(5, 24);
            let y = walk(rng, n, d);
            if grid {
                y.mapv(|v| (2.0 * v).round())
            } else {
                y
            }
        })
        .collect();
    let mut seq: Vec<usize> = match occurrence {
        Occurrence::Repeat => (0..rng.range(1, 6)).map(|_| rng.below(n_classes)).collect(),
        Occurrence::Once => (0..n_classes).collect(),
        Occurrence::Subset => (0..n_classes).filter(|_| rng.unit() < 0.7).collect(),
    };
    if seq.is_empty() {
        seq.push(rng.below(n_classes));
    }
    if occurrence != Occurrence::Repeat {
        rng.shuffle(&mut seq);
    }
    let noise = if grid {
        0.0
    } else {
        [0.0, 0.05, 0.5, 2.0][rng.below(4)]
    };
    let parts: Vec<Array2<f64>> = seq
        .iter()
        .map(|&c| {
            let options: Vec<usize> = (0..classes.len()).filter(|&j| classes[j] == c).collect();
            let j = options[rng.below(options.len())];
            warped(rng, &templates[j], noise)
        })
        .collect();
    let views: Vec<_> = parts.iter().map(|p| p.view()).collect();
    let demo = ndarray::concatenate(ndarray::Axis(0), &views).unwrap();
    (templates, classes, demo, seq)
}

#[test]
fn the_stream_equals_the_offline_warp_on_random_cases() {
    let mut rng = Rng(20261217);
    let mut compared = 0;
    let mut early = 0;
    for case_no in 0..400 {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let (templates, classes, demo, seq) = case(&mut rng, occurrence);
        let n_classes = classes.iter().max().unwrap() + 1;
        // with the order unknown; and known (the true one, or for subset a longer list)
        let mut orders = vec![None];
        if occurrence == Occurrence::Once {
            orders.push(Some(seq.clone()));
        }
        if occurrence == Occurrence::Subset {
            let mut all: Vec<usize> = (0..n_classes).collect();
            rng.shuffle(&mut all);
            orders.push(Some(all));
        }
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        for order in orders {
            for stride in 1..=4 {
                let warper = Warper {
                    occurrence,
                    stride,
                    order: order.clone(),
                    runner_up: false,
                    ..Default::default()
                };
                let found = versus_offline(&mut rng, &warper, &views, &classes, &demo);
                let (online, final_early) = match found {
                    Ok(Some(found)) => found,
                    Ok(None) => continue,
                    Err(e) => {
                        panic!("case {case_no} {occurrence:?} order {order:?} stride {stride}: {e}")
                    }
                };
                early += final_early;
                assert!(online.iter().all(|s| s.runner_up.is_nan()));
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "{compared}");
    assert!(early > 0, "no segment was final before the end");
}

#[test]
fn the_stream_equals_the_offline_warp_at_every_max_advance() {
    // the stream's own step loop for advances other than 2 (scalar) against the offline
    // chain's window minima, including advances beyond every template's length
    let mut rng = Rng(20261221);
    let (mut compared, mut changed) = (0, 0);
    for case_no in 0..240 {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let (templates, classes, demo, _) = case(&mut rng, occurrence);
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let max_advance = [1, 3, 4, 7, 30, usize::MAX][case_no % 6];
        for stride in 1..=2 {
            let warper = Warper {
                occurrence,
                stride,
                runner_up: false,
                max_advance,
                ..Default::default()
            };
            let classic = Warper {
                max_advance: 2,
                ..warper.clone()
            };
            changed += (classic.segment(demo.view(), &views, &classes)
                != warper.segment(demo.view(), &views, &classes)) as usize;
            match versus_offline(&mut rng, &warper, &views, &classes, &demo) {
                Ok(Some(_)) => compared += 1,
                Ok(None) => {}
                Err(e) => panic!(
                    "case {case_no} {occurrence:?} max_advance {max_advance} stride {stride}: {e}"
                ),
            }
        }
    }
    assert!(compared > 300, "{compared}");
    assert!(changed > 50, "the advance changed only {changed} results");
}

#[test]
fn the_stream_with_the_default_features_equals_the_offline_segmenter_at_its_stride() {
    let mut rng = Rng(7);
    for case_no in 0..120 {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let (templates, classes, mut demo, _) = case(&mut rng, occurrence);
        // where it was recorded: an offset the features remove
        demo += 3.0 * (rng.unit() - 0.5);
        let d = demo.ncols();
        let channels = if d > 1 && rng.unit() < 0.5 {
            vec![0..1, 1..d]
        } else {
            vec![]
        };
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let stride = rng.range(0, 3);
        let warper = Warper {
            occurrence,
            stride,
            runner_up: false,
            ..Default::default()
        };
        let programme = Warper {
            certify: false,
            ..warper.clone()
        };
        let offline = WarpSegmenter {
            warper: programme.clone(),
            fixed_resolution: false,
            features: Features::Auto,
            channels: channels.clone(),
        }
        .segment(demo.view(), &views, &classes);
        let mut stream =
            WarpStream::with_features(&warper, &views, &classes, Features::Auto, &channels)
                .unwrap();
        let (got, tail) = stream_all(&mut rng, &mut stream, &demo);
        let Ok(offline) = offline else {
            assert!(tail.is_err());
            continue;
        };
        let mut online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
        online.extend(tail.unwrap());
        same(&offline, &online).unwrap_or_else(|e| panic!("case {case_no}: {e}"));
        if stride == 0 {
            // at the automatic stride the stream gives the default segmenter's chain
            // (the programme's; the default's certified chain costs the same)
            for (w, exact) in [(&programme, true), (&warper, false)] {
                let default = WarpSegmenter {
                    warper: w.clone(),
                    channels: channels.clone(),
                    ..WarpSegmenter::default()
                }
                .segment(demo.view(), &views, &classes)
                .unwrap();
                let check = if exact { same } else { equal_cost };
                check(&default, &online).unwrap_or_else(|e| panic!("case {case_no}: {e}"));
            }
        }
    }
}

#[test]
fn the_stream_forms_the_distance_held_as_offline() {
    // a gripper-like channel (open at 1, closed at a per-class width in the middle of every
    // template): the position channel gains its distance held, online as offline
    let mut rng = Rng(11);
    for case_no in 0..60 {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let d = rng.range(1, 3);
        let n_classes = rng.range(2, 4);
        let classes: Vec<usize> = (0..n_classes).chain(0..n_classes).collect();
        let templates: Vec<Array2<f64>> = classes
            .iter()
            .map(|&c| {
                let n = rng.range(9, 24);
                let mut y = Array2::zeros((n, d + 1));
                y.slice_mut(s![.., ..d]).assign(&walk(&mut rng, n, d));
                for k in 0..n {
                    let held = (n / 3..n - n / 3).contains(&k);
                    y[[k, d]] = if held { 0.1 * (c + 1) as f64 } else { 1.0 };
                }
                y
            })
            .collect();
        let mut seq: Vec<usize> = (0..n_classes).collect();
        rng.shuffle(&mut seq);
        if occurrence == Occurrence::Subset {
            seq.pop();
        }
        let parts: Vec<Array2<f64>> = seq
            .iter()
            .map(|&c| {
                let j = c + n_classes * rng.below(2);
                warped(&mut rng, &templates[j], 0.05)
            })
            .collect();
        let views: Vec<_> = parts.iter().map(|p| p.view()).collect();
        let demo = ndarray::concatenate(ndarray::Axis(0), &views).unwrap() + 2.5;
        let channels = vec![0..d, d..d + 1];
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let (x, _, kinds) = pfcs_core::invariant(demo.view(), &views, &channels);
        assert_eq!(kinds, vec![Kind::Change, Kind::Level], "case {case_no}");
        assert_eq!(
            x.ncols(),
            d + 2,
            "case {case_no}: the distance held is formed"
        );
        let warper = Warper {
            occurrence,
            stride: rng.range(0, 3),
            runner_up: false,
            ..Default::default()
        };
        let offline = WarpSegmenter {
            warper: warper.clone(),
            fixed_resolution: false,
            features: Features::Auto,
            channels: channels.clone(),
        }
        .segment(demo.view(), &views, &classes)
        .unwrap();
        let mut stream =
            WarpStream::with_features(&warper, &views, &classes, Features::Auto, &channels)
                .unwrap();
        let (got, tail) = stream_all(&mut rng, &mut stream, &demo);
        let mut online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
        online.extend(tail.unwrap());
        same(&offline, &online).unwrap_or_else(|e| panic!("case {case_no}: {e}"));
    }
}

#[test]
fn memory_is_bounded_and_segments_come_out_during_a_long_stream() {
    let mut rng = Rng(3);
    let templates: Vec<Array2<f64>> = (0..4).map(|_| walk(&mut rng, 40, 2)).collect();
    let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
    let warper = Warper {
        occurrence: Occurrence::Repeat,
        stride: 2,
        runner_up: false,
        ..Default::default()
    };
    let mut stream = WarpStream::new(&warper, &views, &[0, 1, 2, 3]).unwrap();
    let mut emitted = 0;
    let mut delays = Vec::new();
    let mut live_max = 0;
    for _ in 0..600 {
        let j = rng.below(4);
        let part = warped(&mut rng, &templates[j], 0.1);
        for row in part.rows() {
            for seg in stream.push(row.as_slice().unwrap()).unwrap() {
                delays.push(stream.samples_seen() - seg.stop);
                emitted += 1;
            }
            live_max = live_max.max(stream.records().0);
        }
    }
    let total = stream.samples_seen();
    let rest = stream.finish().unwrap();
    assert!(total > 15_000);
    assert!(emitted + rest.len() > 400, "{emitted} {}", rest.len());
    assert!(rest.len() < 10, "{} left for the end", rest.len());
    // bounded by the cells, not by the length
    assert!(live_max <= 2 * stream.cells() + 16, "{live_max} records");
    assert!(delays.iter().all(|&d| d < 400), "{:?}", delays.iter().max());
    delays.sort();
    eprintln!(
        "{total} samples, {} segments emitted before the end: delay median {}, max {} samples; \
         at most {live_max} records for {} cells",
        delays.len(),
        delays[delays.len() / 2],
        delays.last().unwrap(),
        stream.cells()
    );
}

#[test]
fn a_wide_beam_changes_nothing_on_clear_cases() {
    let mut rng = Rng(11);
    let mut same_count = 0;
    for _ in 0..60 {
        let (templates, classes, demo, _) = case(&mut rng, Occurrence::Repeat);
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let warper = Warper {
            occurrence: Occurrence::Repeat,
            stride: 1,
            runner_up: false,
            ..Default::default()
        };
        let Ok(offline) = warper.segment(demo.view(), &views, &classes) else {
            continue;
        };
        let mut stream = WarpStream::new(&warper, &views, &classes)
            .unwrap()
            .with_beam(Some(1e6));
        let (got, tail) = stream_all(&mut rng, &mut stream, &demo);
        let mut online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
        online.extend(tail.unwrap());
        same(&offline, &online).unwrap();
        same_count += 1;
    }
    assert!(same_count > 40);
}

#[test]
fn bad_input_is_an_error() {
    let a = Array2::from_shape_fn((10, 2), |(i, c)| (i + c) as f64);
    let w = Warper::default();
    assert!(WarpStream::new(&w, &[], &[]).is_err());
    assert!(WarpStream::new(&w, &[a.view()], &[1]).is_err());
    let rep = Warper {
        occurrence: Occurrence::Repeat,
        order: Some(vec![0]),
        ..Default::default()
    };
    assert!(WarpStream::new(&rep, &[a.view()], &[0]).is_err());
    let many: Vec<usize> = (0..13).collect();
    let ys = vec![a.view(); 13];
    assert!(WarpStream::new(&w, &ys, &many).is_err()); // relaxation: offline only
    let known = Warper {
        order: Some(many.clone()),
        ..Default::default()
    };
    assert!(WarpStream::new(&known, &ys, &many).is_ok());
    let mut s = WarpStream::new(&w, &[a.view()], &[0]).unwrap();
    assert!(s.push(&[1.0]).is_err());
    assert!(matches!(
        s.push(&[1.0, f64::NAN]),
        Err(Error::NonFinite { row: 0, col: 1, .. })
    ));
    assert!(matches!(s.finish(), Err(Error::NothingPushed)));
    s.push(&[0.0, 1.0]).unwrap();
    assert!(s.finish().is_err()); // too short for the template
    assert_eq!(s.samples_seen(), 0);
    // more cells than the memory limit allows: refused before they are allocated, with the
    // bytes they would need (10 frames at stride 1: two costs, starts and references a cell)
    let tight = Warper {
        occurrence: Occurrence::Repeat,
        stride: 1,
        memory_limit: Some(100),
        ..Default::default()
    };
    match WarpStream::new(&tight, &[a.view()], &[0]) {
        Err(Error::WarpTooLarge { bytes, limit: 100 }) => {
            assert_eq!(
                bytes,
                10 * 2 * (8 + std::mem::size_of::<usize>() as u128 + 4)
            )
        }
        other => panic!("expected WarpTooLarge, got {:?}", other.map(|s| s.cells())),
    }
    let roomy = Warper {
        memory_limit: Some(1 << 20),
        ..tight
    };
    assert!(WarpStream::new(&roomy, &[a.view()], &[0]).is_ok());
}

/// The chain states of a warper's chain (for the fixed lag's bound on the live records).
fn states(warper: &Warper, n_classes: usize) -> usize {
    match (&warper.order, warper.occurrence) {
        (_, Occurrence::Repeat) => 1,
        (Some(o), _) => o.len() + 1,
        (None, _) => 1 << n_classes,
    }
}

fn total(segs: &[WarpSegment]) -> f64 {
    segs.iter().map(|s| s.cost).sum()
}

/// The cases of the fixed-lag tests: every occurrence, with and without a known order.
fn lag_cases(rng: &mut Rng, n: usize) -> Vec<LagCase> {
    let mut out = Vec::new();
    for case_no in 0..n {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let (templates, classes, demo, seq) = case(rng, occurrence);
        let order = (occurrence == Occurrence::Once && rng.unit() < 0.5).then(|| seq.clone());
        let warper = Warper {
            occurrence,
            stride: rng.range(1, 4),
            order,
            runner_up: false,
            ..Default::default()
        };
        out.push((warper, templates, classes, demo));
    }
    out
}

#[test]
fn a_max_delay_of_the_length_or_more_equals_the_offline_warp() {
    let mut rng = Rng(42);
    let mut compared = 0;
    for (i, (warper, templates, classes, demo)) in lag_cases(&mut rng, 200).into_iter().enumerate()
    {
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let Ok(offline) = warper.segment(demo.view(), &views, &classes) else {
            continue;
        };
        let d = demo.nrows() + rng.below(3);
        let mut stream = WarpStream::new(&warper, &views, &classes)
            .unwrap()
            .with_max_delay(Some(d));
        let (got, tail) = stream_all(&mut rng, &mut stream, &demo);
        let mut online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
        online.extend(tail.unwrap());
        same(&offline, &online).unwrap_or_else(|e| panic!("case {i} max delay {d}: {e}"));
        assert_eq!(stream.forced(), (0, 0));
        compared += 1;
    }
    assert!(compared > 150, "{compared}");
}

#[test]
fn with_a_max_delay_every_segment_comes_within_it_and_the_segments_tile_the_stream() {
    let mut rng = Rng(5);
    let (mut checked, mut beyond, mut differ, mut failed) = (0, 0, 0, 0);
    for (i, (warper, templates, classes, demo)) in lag_cases(&mut rng, 240).into_iter().enumerate()
    {
        let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
        let Ok(offline) = warper.segment(demo.view(), &views, &classes) else {
            continue;
        };
        let n_classes = classes.iter().max().unwrap() + 1;
        let t = demo.nrows();
        let stride = warper.stride;
        // the exact stream's delays, to know whether the bound below says anything
        let mut exact = WarpStream::new(&warper, &views, &classes).unwrap();
        let mut exact_delay = Vec::new();
        for row in demo.rows() {
            for s in exact.push(row.as_slice().unwrap()).unwrap() {
                exact_delay.push((s.stop, exact.samples_seen() - s.stop));
            }
        }
        exact_delay.extend(exact.finish().unwrap().iter().map(|s| (s.stop, t - s.stop)));
        let d: usize = [1, 2, 3, 5, 8, 13, 30][i % 7];
        let bound = d.div_ceil(stride).max(1) * stride; // <= d + stride - 1
        beyond += exact_delay.iter().filter(|&&(_, e)| e > bound).count();
        let mut stream = WarpStream::new(&warper, &views, &classes)
            .unwrap()
            .with_max_delay(Some(d));
        let most = 1 + states(&warper, n_classes) * d.div_ceil(stride).max(1);
        let mut got: Vec<(WarpSegment, usize)> = Vec::new();
        for row in demo.rows() {
            let segs = stream.push(row.as_slice().unwrap()).unwrap();
            got.extend(segs.into_iter().map(|s| (s, stream.samples_seen())));
            let live = stream.records().0;
            assert!(live <= most, "case {i}: {live} records live, bound {most}");
        }
        let rest = stream.finish().unwrap();
        let cut = stream.cut_short();
        failed += cut as usize;
        got.extend(rest.into_iter().map(|s| (s, t)));
        // emitted in order, tiling 0..T, each within the delay bound
        let mut at = 0;
        let mut last_emit = 0;
        for (s, emitted) in &got {
            assert_eq!(s.start, at, "case {i}: {got:?}");
            assert!(s.stop > s.start && s.stop <= t);
            assert!(*emitted >= last_emit && *emitted >= s.stop);
            assert!(
                emitted - s.stop <= bound && bound < d + stride,
                "case {i} d {d} stride {stride}: segment {}..{} emitted at {emitted}",
                s.start,
                s.stop
            );
            at = s.stop;
            last_emit = *emitted;
        }
        assert_eq!(at, t, "case {i}");
        let online: Vec<WarpSegment> = got.into_iter().map(|(s, _)| s).collect();
        assert!(online.iter().all(|s| s.cost >= 0.0));
        if cut {
            // ended partway through the last template: no chain of the occurrence is left
            assert!(stream.forced().0 > 0);
            continue;
        }
        // a chain of the occurrence, never better than the optimum
        let used: Vec<usize> = online.iter().map(|s| s.class).collect();
        let mut distinct = used.clone();
        distinct.sort();
        distinct.dedup();
        match warper.occurrence {
            Occurrence::Once => assert_eq!(distinct.len(), n_classes, "case {i}"),
            Occurrence::Subset => assert_eq!(distinct.len(), used.len(), "case {i}"),
            Occurrence::Repeat => {}
        }
        if let Some(order) = &warper.order {
            assert_eq!(&used, order, "case {i}");
        }
        assert!(
            total(&online) >= total(&offline) * (1.0 - 1e-9) - 1e-12,
            "case {i}: {} below the optimum {}",
            total(&online),
            total(&offline)
        );
        differ += same(&offline, &online).is_err() as usize;
        checked += 1;
    }
    eprintln!(
        "{checked} cases: {beyond} exact segments later than the bound, {differ} chains \
         differ from offline, {failed} cut short at the end"
    );
    assert!(checked > 150, "{checked}");
    assert!(beyond > 20, "the bound never binds: {beyond}");
    assert!(differ > 0, "the fixed lag never changed a chain");
    assert!(failed * 5 < checked, "{failed} of {checked} cut short");
}

#[test]
fn a_small_max_delay_decides_too_early_where_the_end_tells_otherwise() {
    // A: flat at 0; B: flat at 1; C: flat at 0, then flat at 2. The demonstration is
    // 0 (10 samples), 1 (4), 2 (10): after the first 1s, "A then B" is the best so far
    // (cost 0), but only C explains the 2s that follow. The exact stream (and offline)
    // waits and takes C (cost 4: the 1s against 0 or 2); with a delay of 2 samples the
    // boundary after A is decided at sample 12, C from the start is dropped, and the best
    // chain left is A then C started at 10 (its 0s against the 1s and one 2: cost 8).
    let flat = |n: usize, v: f64| Array2::from_elem((n, 1), v);
    let a = flat(10, 0.0);
    let b = flat(10, 1.0);
    let c = ndarray::concatenate![ndarray::Axis(0), flat(10, 0.0), flat(10, 2.0)];
    let demo = ndarray::concatenate![ndarray::Axis(0), flat(10, 0.0), flat(4, 1.0), flat(10, 2.0)];
    let views = [a.view(), b.view(), c.view()];
    let warper = Warper {
        occurrence: Occurrence::Repeat,
        stride: 1,
        runner_up: false,
        ..Default::default()
    };
    let offline = warper.segment(demo.view(), &views, &[0, 1, 2]).unwrap();
    let run = |d: Option<usize>| {
        let mut s = WarpStream::new(&warper, &views, &[0, 1, 2])
            .unwrap()
            .with_max_delay(d);
        let mut out = s.push_many(demo.view()).unwrap();
        out.extend(s.finish().unwrap());
        (out, s.forced())
    };
    let (exact, _) = run(None);
    same(&offline, &exact).unwrap();
    assert_eq!(total(&offline), 4.0);
    assert_eq!(offline.last().unwrap().class, 2);
    let (late, forced) = run(Some(2));
    let got: Vec<_> = late.iter().map(|s| (s.class, s.start, s.stop)).collect();
    assert_eq!(got, vec![(0, 0, 10), (2, 10, 24)], "{late:?}");
    assert_eq!(total(&late), 8.0);
    assert!(forced.0 > 0 && forced.1 > 0, "{forced:?}");
    // a delay that sees the 2s keeps the optimum
    let (wide, _) = run(Some(14));
    same(&offline, &wide).unwrap();
}

#[test]
fn the_stream_equals_offline_on_data_times_extreme_powers_of_two() {
    // At 2^-600 every squared distance underflows and at 2^600 overflows unless the stream
    // computes at the templates' scale, as offline does at the inputs'.
    let mut rng = Rng(99);
    let key = |v: &[WarpSegment]| -> Vec<(usize, usize, usize, usize)> {
        v.iter()
            .map(|s| (s.class, s.template, s.start, s.stop))
            .collect()
    };
    let mut compared = 0;
    for case_no in 0..60 {
        let occurrence = [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset][case_no % 3];
        let (templates, classes, demo, _) = case(&mut rng, occurrence);
        let warper = Warper {
            occurrence,
            stride: rng.range(1, 3),
            runner_up: false,
            ..Default::default()
        };
        for k in [-600, 600] {
            let f = 2f64.powi(k);
            let ys: Vec<Array2<f64>> = templates.iter().map(|y| y * f).collect();
            let x = &demo * f;
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let Ok(offline) = warper.segment_unscaled(x.view(), &views, &classes) else {
                continue;
            };
            let mut raw = WarpStream::new(&warper, &views, &classes).unwrap();
            let mut online = raw.push_many(x.view()).unwrap();
            online.extend(raw.finish().unwrap());
            assert_eq!(key(&offline), key(&online), "case {case_no} 2^{k}");
            let seg = WarpSegmenter {
                warper: warper.clone(),
                fixed_resolution: false,
                features: Features::Auto,
                channels: vec![],
            };
            let offline = seg.segment_unscaled(x.view(), &views, &classes).unwrap();
            let mut auto =
                WarpStream::with_features(&warper, &views, &classes, Features::Auto, &[]).unwrap();
            let mut online = auto.push_many(x.view()).unwrap();
            online.extend(auto.finish().unwrap());
            assert_eq!(
                key(&offline),
                key(&online),
                "features, case {case_no} 2^{k}"
            );
            compared += 1;
        }
    }
    assert!(compared > 80, "{compared}");
}

#[test]
fn the_stream_of_the_default_method_s_warper_runs_the_offline_advance() {
    // WarpSegmenter::default()'s warper asks for the automatic advance: the stream resolves
    // it as the offline warp does (unbounded here), not as a literal 0 or 1
    let mut rng = Rng(11);
    let x = walk(&mut rng, 120, 2);
    let ys = [
        x.slice(s![..60, ..]).to_owned(),
        x.slice(s![60.., ..]).to_owned(),
    ];
    let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
    let demo = ndarray::concatenate![
        ndarray::Axis(0),
        x.slice(s![..60;3, ..]),
        x.slice(s![60..;3, ..])
    ];
    let warper = WarpSegmenter::default().warper;
    let offline = warper
        .segment(demo.view(), &views, &[0, 1])
        .expect("unbounded advances fit");
    let mut stream = WarpStream::new(&warper, &views, &[0, 1]).unwrap();
    let (_, finished) = stream_all(&mut rng, &mut stream, &demo);
    same(&offline, &finished.expect("the stream fits too")).unwrap();
}
