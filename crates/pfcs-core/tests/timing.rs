//! Timings of the core without Python (ignored by default; run with
//! `cargo test -p pfcs-core --release --test timing -- --ignored --nocapture`).
//! Used to compare engine changes; medians of interleaved repeats.

use std::time::Instant;

use ndarray::{s, Array2};
use pfcs_core::{Method, Metric, Mode, Segmenter};

/// A smooth random-walk-like demonstration like the harness's `make_demo`.
fn demo(t: usize, d: usize, seed: u64) -> Array2<f64> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut x = Array2::zeros((t, d));
    let mut vel = vec![0.0; d];
    let mut pos = vec![0.0; d];
    for k in 0..t {
        for j in 0..d {
            vel[j] = 0.995 * vel[j] + 0.01 * next();
            pos[j] += vel[j];
            x[[k, j]] = pos[j];
        }
    }
    x
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// On-CPU nanoseconds of every thread of this process (`/proc/self/task/*/schedstat`):
/// unlike wall time, not inflated by waiting for a CPU on a loaded machine.
fn cpu_ns() -> u64 {
    std::fs::read_dir("/proc/self/task")
        .map(|dir| {
            dir.filter_map(|e| e.ok())
                .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
                .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
                .sum()
        })
        .unwrap_or(0)
}

/// Median seconds per call (wall, or CPU with `PFCS_CPU=1`), several calls per sample for
/// small inputs.
fn time_segment(
    x: &Array2<f64>,
    ys: &[Array2<f64>],
    metric: Metric,
    mode: Mode,
    reps: usize,
) -> f64 {
    time_method(x, ys, metric, mode, Method::Auto, reps)
}

fn time_method(
    x: &Array2<f64>,
    ys: &[Array2<f64>],
    metric: Metric,
    mode: Mode,
    method: Method,
    reps: usize,
) -> f64 {
    let cpu = std::env::var("PFCS_CPU").is_ok();
    let scoped = std::env::var("PFCS_SCOPE").is_ok();
    let inner = if x.nrows() < 100_000 { 20 } else { 1 };
    let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
    let seg = Segmenter {
        metric,
        mode,
        method,
        memory_limit: None,
        ..Default::default()
    };
    let _ = seg.segment(x.view(), &views).unwrap();
    let mut times = Vec::new();
    for _ in 0..reps.div_ceil(inner) {
        let (t0, c0) = (Instant::now(), cpu_ns());
        for _ in 0..inner {
            let call = || {
                let r = seg.segment(x.view(), &views).unwrap();
                let runs = r.segments();
                std::hint::black_box((r, runs));
            };
            // PFCS_SCOPE=1: the whole call inside one rayon worker (one hand-off to the
            // pool instead of one per parallel loop).
            if scoped {
                rayon::scope(|_| call());
            } else {
                call();
            }
        }
        let dt = if cpu {
            (cpu_ns() - c0) as f64 * 1e-9
        } else {
            t0.elapsed().as_secs_f64()
        };
        times.push(dt / inner as f64);
    }
    median(times)
}

#[test]
#[ignore]
fn timing() {
    let (t, d, m, w) = (1_000_000, 3, 5, 2000);
    let x = demo(t, d, 1);
    let ys: Vec<Array2<f64>> = (0..m)
        .map(|i| {
            let a = (i * (t - w)) / m;
            x.slice(s![a..a + w, ..]).mapv(|v| v + 1e-3)
        })
        .collect();
    let small = demo(7338, d, 2);
    let sys: Vec<Array2<f64>> = [1007usize, 3169, 1381, 1666, 1629]
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            small
                .slice(s![i * 1000..i * 1000 + w, ..])
                .mapv(|v| v + 1e-3)
        })
        .collect();
    let only = std::env::var("PFCS_CASE").unwrap_or_default();
    for metric in [Metric::Sse, Metric::Cos] {
        if !only.is_empty() && only != format!("big-{metric}") {
            continue;
        }
        let ms = time_segment(&x, &ys, metric, Mode::Fill, 9) * 1e3;
        println!("T=1e6 {metric} fill: {ms:.1} ms");
    }
    for metric in Metric::ALL {
        if !only.is_empty() && only != format!("small-{metric}") {
            continue;
        }
        let ms = time_segment(
            &small,
            &sys,
            metric,
            Mode::Gaps,
            std::env::var("PFCS_REPS").map_or(201, |r| r.parse().unwrap()),
        ) * 1e3;
        println!("T=7338 {metric} gaps: {ms:.3} ms");
    }
}

/// Prints a hash of the bits of curves and labels over a set of configurations, to check
/// that an engine change leaves every number identical (compare two builds' output).
#[test]
#[ignore]
fn fingerprint() {
    use std::hash::{Hash, Hasher};
    for (t, d, lens) in [
        (200_000usize, 3usize, vec![2000usize, 1500, 700, 2000, 90]),
        (7338, 3, vec![1007, 3169, 1381, 1666, 1629]),
        (50_000, 7, vec![2, 8, 33, 200, 5000]),
        (3001, 1, vec![3001, 2, 1500]),
    ] {
        let x = demo(t, d, 7);
        let ys: Vec<Array2<f64>> = lens
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let a = (i * 7919) % (t - w + 1);
                x.slice(s![a..a + w, ..]).mapv(|v| v * 1.01 + 1e-3)
            })
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        for metric in Metric::ALL {
            for method in [Method::Fft, Method::Auto] {
                for mode in [Mode::Fill, Mode::Gaps] {
                    let seg = Segmenter {
                        metric,
                        mode,
                        method,
                        memory_limit: None,
                        ..Default::default()
                    };
                    let r = seg.segment(x.view(), &views).unwrap();
                    let mut h = std::collections::hash_map::DefaultHasher::new();
                    for c in &r.curves {
                        for v in c {
                            v.to_bits().hash(&mut h);
                        }
                    }
                    let hc = h.finish();
                    r.labels.to_vec().hash(&mut h);
                    let q = r.scores().unwrap();
                    for v in q.iter() {
                        v.to_bits().hash(&mut h);
                    }
                    let l = seg.labels(x.view(), &views).unwrap();
                    assert_eq!(l, r.labels);
                    println!(
                        "T={t} d={d} {metric} {method} {mode}: curves {hc:016x} all {:016x}",
                        h.finish()
                    );
                }
            }
        }
    }
}

/// Auto against Direct and Fft over the harness's `auto` grid (SSE, fill).
#[test]
#[ignore]
fn auto_grid() {
    for t in [10_000usize, 100_000] {
        for (d, m) in [(3usize, 5usize), (7, 20)] {
            let x = demo(t, d, 3);
            for w in [2usize, 8, 32, 200, 2000] {
                let ys: Vec<Array2<f64>> = (0..m)
                    .map(|i| {
                        let a = (i * (t - w)) / m;
                        x.slice(s![a..a + w, ..]).mapv(|v| v + 1e-3)
                    })
                    .collect();
                let reps = if t > 50_000 { 3 } else { 7 };
                let r: Vec<f64> = [Method::Auto, Method::Direct, Method::Fft]
                    .iter()
                    .map(|&me| {
                        if me == Method::Direct && w * t * m * d > 2_000_000_000 {
                            return f64::INFINITY;
                        }
                        time_method(&x, &ys, Metric::Sse, Mode::Fill, me, reps) * 1e3
                    })
                    .collect();
                println!(
                    "T={t} d={d} M={m} t={w}: auto {:.2} direct {:.2} fft {:.2} ms  auto/best {:.3}",
                    r[0], r[1], r[2], r[0] / r[1].min(r[2])
                );
            }
        }
    }
}
