//! Times the warped segmentation on a text demonstration and templates (one row per sample):
//! `cargo run --release -p pfcs-core --example warp_time -- STRIDE OCCURRENCE DEMO TEMPLATE...`
use ndarray::Array2;
use pfcs_core::{Occurrence, Warper};
use std::time::Instant;

fn read(path: &str) -> Array2<f64> {
    let text = std::fs::read_to_string(path).expect("readable file");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse().expect("a number"))
                .collect()
        })
        .collect();
    let d = rows[0].len();
    Array2::from_shape_vec((rows.len(), d), rows.concat()).expect("rectangular")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stride: usize = args[0].parse().expect("stride");
    let occurrence: Occurrence = args[1].parse().expect("once or repeat");
    let demo = read(&args[2]);
    let ys: Vec<Array2<f64>> = args[3..].iter().map(|p| read(p)).collect();
    let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
    let classes: Vec<usize> = (0..views.len()).collect();
    let w = Warper {
        occurrence,
        stride,
        ..Default::default()
    };
    let mut times = Vec::new();
    for _ in 0..7 {
        let t0 = Instant::now();
        let segs = w
            .segment(demo.view(), &views, &classes)
            .expect("segmentation");
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(segs);
    }
    times.sort_by(f64::total_cmp);
    println!("median {:.3} ms (min {:.3})", times[3], times[0]);
}
