//! Scale invariance (issue 17): the inputs times `2^k`, `k` in -1000..=1000, give the same
//! labels and segments for every metric, mode and method and every warp configuration;
//! returned curves and costs are the unscaled ones times `2^2k` exactly, or an error that
//! says they cannot be represented.

use ndarray::{Array2, ArrayView2};
use pfcs_core::{
    Error, Features, Method, Metric, Mode, Occurrence, Segmenter, WarpSegment, WarpSegmenter,
    Warper,
};

/// A random walk on the grid of multiples of 2^-20 within ±2^7: every value times 2^k,
/// k in -1000..=1000, is a normal number (or zero), so scaling it is exact.
fn walk(seed: u64, n: usize, d: usize) -> Array2<f64> {
    let mut state = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
    let mut out = Array2::zeros((n, d));
    for k in 1..n {
        for c in 0..d {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let step = ((state >> 40) as i64 - (1 << 23)) as f64 / (1u64 << 24) as f64;
            let v: f64 = out[[k - 1, c]] + step;
            out[[k, c]] = (v.clamp(-100.0, 100.0) * 1048576.0).round() / 1048576.0;
        }
    }
    out
}

fn times(a: &Array2<f64>, k: i32) -> Array2<f64> {
    a.mapv(|v| ldexp(v, k))
}

fn ldexp(v: f64, k: i32) -> f64 {
    let mut v = v;
    let mut k = k;
    while k != 0 {
        let step = k.clamp(-1000, 1000);
        v *= f64::from_bits(((step + 1023) as u64) << 52);
        k -= step;
    }
    v
}

const KS: [i32; 15] = [
    -1000, -900, -600, -300, -129, -128, -127, -1, 1, 127, 128, 129, 300, 900, 1000,
];

#[test]
fn paper_metrics_give_the_same_labels_at_every_power_of_two() {
    let x = walk(1, 2000, 3);
    let ys: Vec<Array2<f64>> = [(100, 260), (700, 780), (1200, 1500)]
        .iter()
        .map(|&(a, b)| x.slice(ndarray::s![a..b, ..]).mapv(|v| v * 0.75 + 0.125))
        .collect();
    for metric in Metric::ALL {
        for mode in [Mode::Fill, Mode::Gaps] {
            for method in [Method::Direct, Method::Fft] {
                let seg = Segmenter {
                    metric,
                    mode,
                    method,
                    ..Segmenter::default()
                };
                let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
                let base = seg.segment(x.view(), &views).unwrap();
                let base_labels = seg.labels(x.view(), &views).unwrap();
                for k in KS {
                    let what = format!("{metric} {mode:?} {method} 2^{k}");
                    let xk = times(&x, k);
                    let yk: Vec<Array2<f64>> = ys.iter().map(|y| times(y, k)).collect();
                    let vk: Vec<ArrayView2<f64>> = yk.iter().map(|y| y.view()).collect();
                    assert_eq!(seg.labels(xk.view(), &vk).unwrap(), base_labels, "{what}");
                    match seg.segment(xk.view(), &vk) {
                        Ok(s) => {
                            assert_eq!(s.labels, base.labels, "{what}");
                            let f = if metric == Metric::Cos { 0 } else { 2 * k };
                            for (c, b) in s.curves.iter().zip(&base.curves) {
                                let want = b.mapv(|v| ldexp(v, f));
                                assert!(
                                    c.iter().zip(&want).all(|(p, q)| p.to_bits() == q.to_bits()),
                                    "{what}: curves"
                                );
                            }
                        }
                        Err(Error::Overflow { .. }) => {
                            assert!(metric != Metric::Cos && k > 0, "{what}")
                        }
                        Err(Error::Underflow { .. }) => {
                            assert!(metric != Metric::Cos && k < 0, "{what}")
                        }
                        Err(e) => panic!("{what}: {e}"),
                    }
                }
            }
        }
    }
}

fn chain(segs: &[WarpSegment]) -> Vec<(usize, usize, usize, u64)> {
    segs.iter()
        .map(|s| (s.class, s.start, s.stop, s.confidence().to_bits()))
        .collect()
}

#[test]
fn the_warp_gives_the_same_chain_at_every_power_of_two() {
    let x = walk(2, 1500, 3);
    let cut = |a: usize, b: usize| x.slice(ndarray::s![a..b, ..]).mapv(|v| v * 1.25 - 0.5);
    let ys = [
        cut(0, 300),
        cut(300, 700),
        cut(700, 1000),
        cut(1000, 1500),
        cut(200, 420),
    ];
    let classes = [0, 1, 2, 3, 0];
    let warper = |occurrence, order: Option<Vec<usize>>, exact_classes| Warper {
        occurrence,
        order,
        exact_classes,
        stride: 4,
        ..Warper::default()
    };
    let mut configs: Vec<(String, WarpSegmenter)> = Vec::new();
    for (name, w) in [
        ("once", warper(Occurrence::Once, None, 12)),
        ("repeat", warper(Occurrence::Repeat, None, 12)),
        ("subset", warper(Occurrence::Subset, None, 12)),
        ("order", warper(Occurrence::Subset, Some(vec![3, 1, 0]), 12)),
        (
            "once order",
            warper(Occurrence::Once, Some(vec![0, 1, 2, 3]), 12),
        ),
        ("relax", warper(Occurrence::Once, None, 0)),
    ] {
        for features in [Features::Raw, Features::Auto] {
            for (channels, fixed_resolution) in [(vec![], false), (vec![0..2, 2..3], true)] {
                configs.push((
                    format!("{name} {features:?} {channels:?}"),
                    WarpSegmenter {
                        warper: w.clone(),
                        fixed_resolution,
                        features,
                        channels,
                    },
                ));
            }
        }
    }
    for (what, seg) in configs {
        let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
        let base = seg.segment(x.view(), &views, &classes).unwrap();
        let unitless = seg.features == Features::Auto && !seg.channels.is_empty();
        for k in KS {
            let xk = times(&x, k);
            let yk: Vec<Array2<f64>> = ys.iter().map(|y| times(y, k)).collect();
            let vk: Vec<ArrayView2<f64>> = yk.iter().map(|y| y.view()).collect();
            let what = format!("{what} 2^{k}");
            let free = seg.segment_unscaled(xk.view(), &vk, &classes).unwrap();
            assert_eq!(chain(&free), chain(&base), "{what}");
            match seg.segment(xk.view(), &vk, &classes) {
                Ok(s) => {
                    assert_eq!(chain(&s), chain(&base), "{what}");
                    let f = if unitless { 0 } else { 2 * k };
                    for (a, b) in s.iter().zip(&base) {
                        assert_eq!(a.cost.to_bits(), ldexp(b.cost, f).to_bits(), "{what}");
                    }
                }
                Err(Error::WarpCostRange { too_large, .. }) => {
                    assert!(!unitless && too_large == (k > 0), "{what}")
                }
                Err(e) => panic!("{what}: {e}"),
            }
        }
    }
}

/// Values of very different sizes (1.6e16 among values near 1): a segment's cost, the
/// difference of two rounded chain costs, came out negative (-5.4e16) and its confidence
/// above 1 (found by `tests/fuzz.rs`). Costs are sums of squares: never below zero.
#[test]
fn costs_of_values_of_very_different_sizes_are_not_negative() {
    let mut x = Array2::<f64>::zeros((17, 1));
    x[[12, 0]] = 6.407567890718974;
    let y0 = Array2::<f64>::zeros((3, 1));
    let y1 = ndarray::array![[-1.557252189083339e16], [0.0]];
    let y2 = Array2::from_shape_vec(
        (18, 1),
        vec![
            1.0, -1.0, -4.6266, -9.7540, 2.0, 7.0751, 1.7151, 3.0681, -5.5729, 1.4073, -5.2881,
            8.2924, 3.6230, 7.0300, 0.0, -3.0, 4.8552, 5.4874,
        ],
    )
    .unwrap();
    let ys = [y0.view(), y1.view(), y2.view()];
    for order in [None, Some(vec![2, 1, 0])] {
        let w = Warper {
            occurrence: Occurrence::Once,
            stride: 2,
            order,
            ..Warper::default()
        };
        for s in w.segment(x.view(), &ys, &[0, 1, 2]).unwrap() {
            assert!(
                s.cost >= 0.0 && (0.0..=1.0).contains(&s.confidence()),
                "{s:?}"
            );
        }
    }
}
