//! How long a cancelled call takes to return (issue 17):
//! `cargo run -p pfcs-core --release --example cancel_latency -- [warp|cos|sse|labels] [T]
//! [delays in ms...]`. `warp`: the default `WarpSegmenter` on T samples with five 60-sample
//! sub-tasks; `cos` / `sse`: `Segmenter` gaps / fill with five 4000-sample sub-tasks;
//! `labels`: `Segmenter::labels` (COS fill). The call is cancelled after each delay in turn.

use std::time::{Duration, Instant};

use ndarray::Array2;
use pfcs_core::{Cancel, Metric, Mode, Segmenter, WarpSegmenter};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map_or("warp", |a| a.as_str()).to_string();
    let t: usize = args.get(1).map_or(800_000, |a| a.parse().expect("T"));
    let delays: Vec<u64> = if args.len() > 2 {
        args[2..].iter().map(|a| a.parse().expect("ms")).collect()
    } else {
        vec![100, 200, 500, 1000, 1500, 2500]
    };
    let mut state = 1u64;
    let mut x = Array2::zeros((t, 3));
    for k in 1..t {
        for c in 0..3 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            x[[k, c]] = x[[k - 1, c]] + ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
    }
    let (len, gap) = if what == "warp" {
        (60, 70)
    } else {
        (4000, t / 6)
    };
    let subs: Vec<Array2<f64>> = (0..5)
        .map(|i| {
            let a = 1000 + gap * i;
            x.slice(ndarray::s![a..a + len, ..]).to_owned()
        })
        .collect();
    let views: Vec<_> = subs.iter().map(|y| y.view()).collect();
    let classes: Vec<usize> = (0..5).collect();
    for ms in delays {
        let cancel = Cancel::new();
        let (x, views, classes, what) = (&x, &views, &classes, what.as_str());
        let token = cancel.clone();
        std::thread::scope(|s| {
            let h = s.spawn(move || {
                let started = Instant::now();
                let r = match what {
                    "warp" => {
                        let mut seg = WarpSegmenter::default();
                        seg.warper.cancel = token;
                        seg.segment(x.view(), views, classes).map(|v| v.len())
                    }
                    _ => {
                        let seg = Segmenter {
                            metric: if what == "sse" {
                                Metric::Sse
                            } else {
                                Metric::Cos
                            },
                            mode: if what == "cos" {
                                Mode::Gaps
                            } else {
                                Mode::Fill
                            },
                            cancel: token,
                            ..Default::default()
                        };
                        if what == "labels" {
                            seg.labels(x.view(), views).map(|z| z.len())
                        } else {
                            seg.segment(x.view(), views).map(|z| z.labels.len())
                        }
                    }
                };
                (r, started.elapsed())
            });
            std::thread::sleep(Duration::from_millis(ms));
            let at = Instant::now();
            cancel.cancel();
            let (r, took) = h.join().unwrap();
            println!(
                "{what}: cancelled at {ms} ms: {r:?} {:.1} ms later (the whole call: {:.0} ms)",
                at.elapsed().as_secs_f64() * 1e3,
                took.as_secs_f64() * 1e3
            );
        });
    }
}
