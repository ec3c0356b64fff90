//! Prints a hash of every warp result bit (segments, costs, runner-ups) over a set of
//! configurations, to check that a change leaves the warp's numbers identical (compare two
//! builds' output): `cargo test -p pfcs-core --release --test warp_fingerprint -- --ignored
//! --nocapture`.

use std::hash::{Hash, Hasher};

use ndarray::Array2;
use pfcs_core::{Features, Occurrence, WarpSegmenter, Warper};

mod common;
use common::walk;

#[test]
#[ignore]
fn warp_fingerprint() {
    for (t, d, scale, seed) in [
        (6000usize, 4usize, 1.0, 1u64),
        (3000, 1, 37.0, 2),
        (4000, 3, 1e-3, 3),
    ] {
        let mut x = walk(seed, t, d) * scale;
        if d == 4 {
            // a gripper-like channel: a level that each template starts and ends at
            for k in 0..t {
                x[[k, 3]] = if (k / 300) % 2 == 0 {
                    -9.2
                } else {
                    -3.0 - (k % 7) as f64 * 0.01
                };
            }
        }
        let cuts = [
            (0, 900),
            (900, 2100),
            (2100, 2700),
            (2700, 3000),
            (150, 1050),
            (400, 700),
        ];
        let ys: Vec<Array2<f64>> = cuts
            .iter()
            .map(|&(a, b)| x.slice(ndarray::s![a..b, ..]).mapv(|v| v * 1.01 + 1e-3))
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let classes = [0, 1, 2, 3, 0, 4];
        let channels = if d == 4 { vec![0..3, 3..4] } else { vec![] };
        for (name, occurrence, order, exact) in [
            ("once", Occurrence::Once, None, 12),
            ("repeat", Occurrence::Repeat, None, 12),
            ("subset", Occurrence::Subset, None, 12),
            ("order", Occurrence::Subset, Some(vec![0, 2, 1, 3]), 12),
            ("relax", Occurrence::Once, None, 0),
            ("relax subset", Occurrence::Subset, None, 0),
        ] {
            for features in [Features::Auto, Features::Raw] {
                for fixed_resolution in [true, false] {
                    let seg = WarpSegmenter {
                        warper: Warper {
                            occurrence,
                            order: order.clone(),
                            exact_classes: exact,
                            ..Warper::default()
                        },
                        fixed_resolution,
                        features,
                        channels: channels.clone(),
                    };
                    let r = seg.segment(x.view(), &views, &classes);
                    let mut h = std::collections::hash_map::DefaultHasher::new();
                    match &r {
                        Ok(segs) => {
                            for s in segs {
                                (s.class, s.template, s.start, s.stop).hash(&mut h);
                                s.cost.to_bits().hash(&mut h);
                                s.runner_up.to_bits().hash(&mut h);
                            }
                        }
                        Err(e) => e.to_string().hash(&mut h),
                    }
                    println!(
                        "T={t} d={d} {name} {features:?} fixed={fixed_resolution}: {:016x} ({} segments)",
                        h.finish(),
                        r.map_or(0, |s| s.len())
                    );
                }
            }
        }
    }
}
