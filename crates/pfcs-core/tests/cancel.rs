//! Cancellation (issue 17): every long path polls its token and returns `Interrupted`;
//! an uncancelled token changes nothing.

use std::time::{Duration, Instant};

use ndarray::{Array2, ArrayView2};
use pfcs_core::{
    Cancel, Error, Method, Metric, Mode, Occurrence, Segmenter, WarpSegmenter, Warper,
};

mod common;
use common::walk;

/// The warp's configurations: every occurrence, a known order, the relaxation, the fixed resolution.
fn warpers(cancel: &Cancel) -> Vec<(&'static str, WarpSegmenter)> {
    let w = |occurrence, order: Option<Vec<usize>>, exact_classes, fixed| WarpSegmenter {
        warper: Warper {
            occurrence,
            order,
            exact_classes,
            stride: 1,
            cancel: cancel.clone(),
            ..Warper::default()
        },
        fixed_resolution: fixed,
        ..WarpSegmenter::default()
    };
    vec![
        ("once", w(Occurrence::Once, None, 12, false)),
        ("repeat", w(Occurrence::Repeat, None, 12, false)),
        ("subset", w(Occurrence::Subset, None, 12, false)),
        (
            "order",
            w(Occurrence::Subset, Some(vec![2, 0, 1]), 12, false),
        ),
        (
            "once order",
            w(Occurrence::Once, Some(vec![1, 2, 0]), 12, false),
        ),
        ("relax", w(Occurrence::Once, None, 0, false)),
        ("relax subset", w(Occurrence::Subset, None, 0, false)),
        ("fixed resolution", w(Occurrence::Subset, None, 12, true)),
    ]
}

fn paper(cancel: &Cancel) -> Vec<Segmenter> {
    let mut out = Vec::new();
    for metric in Metric::ALL {
        for mode in [Mode::Fill, Mode::Gaps] {
            for method in [Method::Direct, Method::Fft] {
                out.push(Segmenter {
                    metric,
                    mode,
                    method,
                    cancel: cancel.clone(),
                    ..Segmenter::default()
                });
            }
        }
    }
    out
}

#[test]
fn a_cancelled_token_stops_every_path_and_a_fresh_one_changes_nothing() {
    let x = walk(1, 3000, 3);
    let ys: Vec<Array2<f64>> = [(100, 160), (900, 980), (2000, 2070)]
        .iter()
        .map(|&(a, b)| x.slice(ndarray::s![a..b, ..]).to_owned())
        .collect();
    let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
    let classes = [0, 1, 2];
    let cancelled = Cancel::new();
    cancelled.cancel();
    let fresh = Cancel::new();
    for ((name, stopped), ((_, plain), (_, live))) in warpers(&cancelled)
        .into_iter()
        .zip(warpers(&Cancel::never()).into_iter().zip(warpers(&fresh)))
    {
        assert_eq!(
            stopped.segment(x.view(), &views, &classes),
            Err(Error::Interrupted),
            "{name}"
        );
        assert_eq!(
            stopped.warper.segment(x.view(), &views, &classes),
            Err(Error::Interrupted),
            "{name}"
        );
        assert_eq!(
            live.segment(x.view(), &views, &classes),
            plain.segment(x.view(), &views, &classes),
            "{name}"
        );
    }
    for (stopped, (plain, live)) in paper(&cancelled)
        .into_iter()
        .zip(paper(&Cancel::never()).into_iter().zip(paper(&fresh)))
    {
        let what = format!("{:?} {:?} {:?}", plain.metric, plain.mode, plain.method);
        assert_eq!(
            stopped.segment(x.view(), &views).err(),
            Some(Error::Interrupted),
            "{what}"
        );
        assert_eq!(
            stopped.labels(x.view(), &views).err(),
            Some(Error::Interrupted),
            "{what}"
        );
        assert_eq!(
            stopped.curves(x.view(), &views).err(),
            Some(Error::Interrupted),
            "{what}"
        );
        let (a, b) = (
            plain.segment(x.view(), &views).unwrap(),
            live.segment(x.view(), &views).unwrap(),
        );
        assert_eq!(a.labels, b.labels, "{what}");
        assert_eq!(a.curves, b.curves, "{what}");
        assert_eq!(
            plain.labels(x.view(), &views).unwrap(),
            live.labels(x.view(), &views).unwrap(),
            "{what}"
        );
    }
}

/// Cancelled from another thread while it runs, a long call returns within a few tens
/// of milliseconds (allowing for a loaded test machine).
#[test]
fn a_running_call_stops_soon_after_it_is_cancelled() {
    let x = walk(2, 300_000, 3);
    let ys: Vec<Array2<f64>> = [(5000, 5060), (9000, 9070), (20000, 20050)]
        .iter()
        .map(|&(a, b)| x.slice(ndarray::s![a..b, ..]).to_owned())
        .collect();
    let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
    let long: Vec<Array2<f64>> = [10_000, 100_000, 200_000]
        .iter()
        .map(|&a| x.slice(ndarray::s![a..a + 2000, ..]).to_owned())
        .collect();
    let long_views: Vec<ArrayView2<f64>> = long.iter().map(|y| y.view()).collect();
    let classes = [0, 1, 2];
    let stop_after = |run: &(dyn Fn(Cancel) -> Option<Error> + Sync), what: &str| {
        let cancel = Cancel::new();
        std::thread::scope(|s| {
            let token = cancel.clone();
            let h = s.spawn(move || run(token));
            std::thread::sleep(Duration::from_millis(30));
            let at = Instant::now();
            cancel.cancel();
            let err = h.join().unwrap();
            let took = at.elapsed();
            // A call may finish before the flag is seen: then it is no error.
            assert!(
                matches!(err, None | Some(Error::Interrupted)),
                "{what}: {err:?}"
            );
            assert!(took < Duration::from_millis(500), "{what}: {took:?}");
        });
    };
    for (name, w) in warpers(&Cancel::never()) {
        stop_after(
            &|cancel| {
                let mut w = w.clone();
                w.warper.cancel = cancel;
                w.segment(x.view(), &views, &classes).err()
            },
            name,
        );
    }
    for seg in paper(&Cancel::never()) {
        let what = format!("{:?} {:?} {:?}", seg.metric, seg.mode, seg.method);
        stop_after(
            &|cancel| {
                let s = Segmenter {
                    cancel,
                    ..seg.clone()
                };
                s.segment(x.view(), &long_views).err()
            },
            &what,
        );
        stop_after(
            &|cancel| {
                let s = Segmenter {
                    cancel,
                    ..seg.clone()
                };
                s.labels(x.view(), &long_views).err()
            },
            &what,
        );
    }
}
