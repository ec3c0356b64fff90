//! Segments a demonstration read from stdin, sample by sample, by the online warp
//! ([`WarpStream`]) and prints every segment as soon as it is final.
//!
//! ```text
//! cargo run --release -p pfcs-core --example stream_warp -- \
//!     --template NAME=FILE [--template NAME=FILE ...] \
//!     [--occurrence subset|once|repeat] [--order NAME,NAME,...] [--stride N] \
//!     [--features auto|raw] [--max-delay N] [--beam B] [--stats] [--compare] < DEMO
//! ```
//!
//! Files and stdin: one sample per row, values separated by commas, semicolons, tabs or
//! spaces; blank lines, lines starting with `#` and a header row that is not all numbers are
//! skipped. Templates with the same NAME are one class. `--stride 0` (the default) is the
//! automatic stride. Without `--max-delay` or `--beam` the stream is exact (equal to the
//! offline warp) but a segment may only be final at the end. `--max-delay N` decides every
//! boundary `N` samples after it (fixed-lag decoding, [`WarpStream::with_max_delay`]): each
//! segment is printed at most `N + stride - 1` samples after its stop, and may differ from
//! the offline one. `--beam B` drops hypotheses more than `B` templates' worth of cost
//! behind the best ([`WarpStream::with_beam`]). `--stats` prints, at the end, the delays
//! (samples pushed when a segment was emitted minus its stop), the time per sample and the
//! records held; `--compare` also segments the whole recording offline (the same chain and
//! features at the same stride) and prints whether the two are identical and the fraction
//! of samples given the same class (exact stream: a difference is an error).

use std::io::BufRead;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use ndarray::Array2;
use pfcs_core::{Features, Occurrence, WarpSegment, WarpSegmenter, WarpStream, Warper};

const USAGE: &str = "usage: stream_warp --template NAME=FILE [--template NAME=FILE ...] \
[--occurrence subset|once|repeat] [--order NAME,NAME,...] [--stride N] [--features auto|raw] \
[--max-delay N] [--beam B] [--stats] [--compare] < DEMO";

/// The numbers of a line, `None` if it is blank, a comment or not all numbers.
fn numbers(line: &str) -> Option<Vec<f64>> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return None;
    }
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|f| !f.is_empty())
        .map(|f| f.parse::<f64>().ok())
        .collect()
}

fn read_table(path: &str) -> Result<Array2<f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let rows: Vec<Vec<f64>> = text.lines().filter_map(numbers).collect();
    let d = rows.first().map_or(0, |r| r.len());
    if rows.is_empty() || rows.iter().any(|r| r.len() != d) {
        return Err(format!("{path}: no rows, or rows of different lengths"));
    }
    Array2::from_shape_vec((rows.len(), d), rows.concat()).map_err(|e| e.to_string())
}

struct Args {
    templates: Vec<(String, String)>,
    occurrence: Occurrence,
    order: Option<Vec<String>>,
    stride: usize,
    features: Features,
    stats: bool,
    compare: bool,
    beam: Option<f64>,
    max_delay: Option<usize>,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        templates: Vec::new(),
        occurrence: Occurrence::Subset,
        order: None,
        stride: 0,
        features: Features::Auto,
        stats: false,
        compare: false,
        beam: None,
        max_delay: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--template" => {
                let v = value()?;
                let (name, file) = v.split_once('=').ok_or("--template takes NAME=FILE")?;
                args.templates.push((name.to_string(), file.to_string()));
            }
            "--occurrence" => args.occurrence = value()?.parse().map_err(|e| format!("{e}"))?,
            "--order" => args.order = Some(value()?.split(',').map(String::from).collect()),
            "--stride" => args.stride = value()?.parse().map_err(|_| "--stride takes a number")?,
            "--features" => args.features = value()?.parse().map_err(|e| format!("{e}"))?,
            "--beam" => args.beam = Some(value()?.parse().map_err(|_| "--beam takes a number")?),
            "--max-delay" => {
                args.max_delay = Some(value()?.parse().map_err(|_| "--max-delay takes a number")?)
            }
            "--stats" => args.stats = true,
            "--compare" => args.compare = true,
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    if args.templates.is_empty() {
        return Err(USAGE.into());
    }
    Ok(args)
}

fn run() -> Result<(), String> {
    let args = parse()?;
    // classes numbered by first appearance of their names
    let mut names: Vec<String> = Vec::new();
    let mut classes = Vec::new();
    let mut templates = Vec::new();
    for (name, file) in &args.templates {
        let c = names.iter().position(|n| n == name).unwrap_or_else(|| {
            names.push(name.clone());
            names.len() - 1
        });
        classes.push(c);
        templates.push(read_table(file)?);
    }
    let order = match &args.order {
        None => None,
        Some(o) => Some(
            o.iter()
                .map(|n| {
                    names
                        .iter()
                        .position(|m| m == n)
                        .ok_or(format!("--order: no template is named {n}"))
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    let warper = Warper {
        occurrence: args.occurrence,
        stride: args.stride,
        order,
        runner_up: false,
        ..Default::default()
    };
    let views: Vec<_> = templates.iter().map(|y| y.view()).collect();
    let mut stream = WarpStream::with_features(&warper, &views, &classes, args.features, &[])
        .map_err(|e| e.to_string())?
        .with_beam(args.beam)
        .with_max_delay(args.max_delay);
    eprintln!(
        "{} templates, {} classes, stride {}, {} cells; reading samples from stdin",
        templates.len(),
        names.len(),
        stream.stride(),
        stream.cells()
    );
    let show = |s: &WarpSegment, at: &str| {
        println!(
            "{at}: {} (template {}) samples {}..{} cost {:.6}",
            names[s.class], s.template, s.start, s.stop, s.cost
        );
    };
    let mut all: Vec<(WarpSegment, usize)> = Vec::new();
    let mut demo: Vec<f64> = Vec::new();
    let mut busy = Duration::ZERO;
    let stdin = std::io::stdin();
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.map_err(|e| e.to_string())?;
        let Some(x) = numbers(&line) else {
            continue;
        };
        if args.compare {
            demo.extend_from_slice(&x);
        }
        let t0 = Instant::now();
        let segs = stream
            .push(&x)
            .map_err(|e| format!("stdin line {}: {e}", i + 1))?;
        busy += t0.elapsed();
        for s in segs {
            show(&s, &format!("at sample {}", stream.samples_seen()));
            all.push((s, stream.samples_seen()));
        }
    }
    let t = stream.samples_seen();
    let (_, peak) = stream.records();
    let t0 = Instant::now();
    let rest = stream.finish().map_err(|e| e.to_string())?;
    let finish = t0.elapsed();
    for s in rest {
        show(&s, "at finish");
        all.push((s, t));
    }
    if stream.cut_short() {
        println!(
            "the decided segments left no chain of the occurrence ending with the last sample: \
             the last segment's template is only partly traversed"
        );
    }
    if args.stats {
        let mut delays: Vec<usize> = all.iter().map(|(s, at)| at - s.stop).collect();
        let before_end = all.iter().filter(|(s, _)| s.stop < t).count();
        let mut early: Vec<usize> = all
            .iter()
            .filter(|(s, _)| s.stop < t)
            .map(|(s, at)| at - s.stop)
            .collect();
        delays.sort();
        early.sort();
        let median = |v: &[usize]| v.get(v.len() / 2).copied().unwrap_or(0);
        println!(
            "{t} samples, {} segments ({before_end} ending before the last sample); delay \
             (samples from a segment's stop to its emission), segments ending before the last \
             sample: median {}, max {}",
            all.len(),
            median(&early),
            early.last().copied().unwrap_or(0)
        );
        if let Some(d) = args.max_delay {
            let (blocks, cells) = stream.forced();
            println!(
                "max delay {d} (bound {} samples with stride {}): decided against a live \
                 hypothesis at {blocks} blocks, dropping {cells} cells",
                d.div_ceil(stream.stride()).max(1) * stream.stride(),
                stream.stride()
            );
        }
        println!(
            "time {:.3} us/sample ({:.1} ms for {t} samples, finish {:.3} ms); records held \
             at most {peak} for {} cells",
            busy.as_secs_f64() * 1e6 / t.max(1) as f64,
            busy.as_secs_f64() * 1e3,
            finish.as_secs_f64() * 1e3,
            stream.cells()
        );
    }
    if args.compare {
        let d = templates[0].ncols();
        let x = Array2::from_shape_vec((demo.len() / d, d), demo).map_err(|e| e.to_string())?;
        let offline = WarpSegmenter {
            warper,
            fixed_resolution: false,
            features: args.features,
            channels: Vec::new(),
        }
        .segment(x.view(), &views, &classes)
        .map_err(|e| e.to_string())?;
        let key = |s: &WarpSegment| (s.class, s.template, s.start, s.stop);
        let same = offline.len() == all.len()
            && offline.iter().zip(&all).all(|(a, (b, _))| {
                key(a) == key(b) && (a.cost - b.cost).abs() <= 1e-9 * a.cost.abs().max(1e-300)
            });
        // per sample, the class each gives it
        let labels = |segs: &mut dyn Iterator<Item = &WarpSegment>| {
            let mut l = vec![usize::MAX; t];
            for s in segs {
                l[s.start..s.stop].fill(s.class);
            }
            l
        };
        let (a, b) = (
            labels(&mut offline.iter()),
            labels(&mut all.iter().map(|(s, _)| s)),
        );
        let agree = a.iter().zip(&b).filter(|(p, q)| p == q).count();
        let cost = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>();
        println!(
            "offline warp (same chain, whole recording): {}; same class on {agree} of {t} \
             samples ({:.2}%); chain cost {:.6} online, {:.6} offline",
            if same { "identical" } else { "DIFFERENT" },
            100.0 * agree as f64 / t.max(1) as f64,
            cost(&mut all.iter().map(|(s, _)| s.cost)),
            cost(&mut offline.iter().map(|s| s.cost)),
        );
        if !same && args.max_delay.is_none() && args.beam.is_none() {
            return Err("the exact stream differs from the offline warp".into());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
