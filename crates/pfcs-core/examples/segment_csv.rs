//! Segments a demonstration read from a CSV or whitespace-separated text file by sub-task
//! demonstrations read the same way, and prints the segments as a table.
//!
//! ```text
//! cargo run -p pfcs-core --release --example segment_csv -- DEMO.csv [NAME=]SUB.csv ... \
//!     [--metric ccs|sse|cos] [--mode fill|gaps] [--method auto|direct|fft] \
//!     [--stream] [--compare] [--truth START,START,...]
//! ```
//!
//! Files: one sample per row, columns separated by commas, semicolons, tabs or spaces; an
//! optional header row (a first line that is not all numbers); blank lines and lines
//! starting with `#` are skipped.
//!
//! - `--stream` runs the online [`StreamSegmenter`] instead of the offline segmenter and
//!   prints its detections (with the sample at which each one was reported).
//! - `--compare` runs offline gaps and the stream and prints how far their labels agree.
//! - `--truth` gives ground truth as segment starts, segment `j` belonging to sub-task `j`
//!   (in the order given); per-sub-task and overall accuracy are printed.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use ndarray::Array2;
use pfcs_core::{Error, Method, Metric, Mode, Segmenter, StreamSegmenter, UNLABELLED};

const USAGE: &str = "usage: segment_csv DEMO.csv [NAME=]SUB.csv ... [--metric ccs|sse|cos] \
[--mode fill|gaps] [--method auto|direct|fft] [--stream] [--compare] [--truth START,START,...]";

/// A numeric table read from a file, with the file line of every row.
struct Table {
    data: Array2<f64>,
    lines: Vec<usize>,
}

/// Stream labels, detections with the sample whose push returned them (`T`: finish), and
/// the latency bound.
type Streamed = (Vec<i64>, Vec<(pfcs_core::Detection, usize)>, usize);

struct Args {
    demo: String,
    subtasks: Vec<(String, String)>,
    metric: Metric,
    mode: Mode,
    method: Method,
    stream: bool,
    compare: bool,
    truth: Option<Vec<usize>>,
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let args = match parse_args(&argv) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn parse_args(argv: &[String]) -> Result<Args, String> {
    let mut positional = Vec::new();
    let (mut metric, mut mode, mut method) = (Metric::Cos, Mode::Gaps, Method::Auto);
    let (mut stream, mut compare, mut truth) = (false, false, None);
    let mut it = argv.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match a.as_str() {
            "--metric" => {
                metric = value("--metric")?
                    .parse()
                    .map_err(|e: Error| e.to_string())?
            }
            "--mode" => mode = value("--mode")?.parse().map_err(|e: Error| e.to_string())?,
            "--method" => {
                method = value("--method")?
                    .parse()
                    .map_err(|e: Error| e.to_string())?
            }
            "--stream" => stream = true,
            "--compare" => compare = true,
            "--truth" => {
                let v = value("--truth")?;
                let starts = v
                    .split(',')
                    .map(|s| {
                        s.trim()
                            .parse::<usize>()
                            .map_err(|_| format!("--truth: '{s}' is not a sample index"))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                if starts.first() != Some(&0) || starts.windows(2).any(|w| w[0] >= w[1]) {
                    return Err("--truth: starts must begin at 0 and increase".into());
                }
                truth = Some(starts);
            }
            s if s.starts_with("--") => return Err(format!("unknown option '{s}'")),
            _ => positional.push(a.clone()),
        }
    }
    let mut positional = positional.into_iter();
    let demo = positional.next().ok_or("no demonstration file given")?;
    let subtasks: Vec<(String, String)> = positional
        .map(|p| match p.split_once('=') {
            Some((name, path)) if !name.is_empty() => (name.to_string(), path.to_string()),
            _ => {
                let stem = Path::new(&p)
                    .file_stem()
                    .map_or(p.clone(), |s| s.to_string_lossy().into_owned());
                (stem, p)
            }
        })
        .collect();
    if subtasks.is_empty() {
        return Err("no sub-task files given".into());
    }
    Ok(Args {
        demo,
        subtasks,
        metric,
        mode,
        method,
        stream,
        compare,
        truth,
    })
}

/// Splits a line into fields: by commas, else semicolons, else tabs/spaces.
fn fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else if line.contains(';') {
        line.split(';').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

fn read_table(path: &str) -> Result<Table, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read '{path}': {e}"))?;
    let mut values = Vec::new();
    let mut lines = Vec::new();
    let mut cols: Option<usize> = None;
    let mut first_content = true;
    for (no, raw) in text.lines().enumerate() {
        let line_no = no + 1;
        let line = raw.trim().trim_start_matches('\u{feff}');
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f = fields(line);
        let parsed: Vec<Result<f64, &str>> =
            f.iter().map(|s| s.parse::<f64>().map_err(|_| *s)).collect();
        if std::mem::take(&mut first_content) && parsed.iter().any(Result::is_err) {
            continue; // a header row
        }
        let mut row = Vec::with_capacity(parsed.len());
        for (c, v) in parsed.into_iter().enumerate() {
            match v {
                Ok(x) => row.push(x),
                Err(s) => {
                    return Err(format!(
                        "{path}:{line_no}: column {}: '{s}' is not a number",
                        c + 1
                    ))
                }
            }
        }
        match cols {
            None => cols = Some(row.len()),
            Some(n) if n != row.len() => {
                return Err(format!(
                    "{path}:{line_no}: {} columns, but earlier rows have {n}",
                    row.len()
                ))
            }
            _ => {}
        }
        values.extend(row);
        lines.push(line_no);
    }
    let cols = cols.ok_or_else(|| format!("'{path}' has no numeric rows"))?;
    let data = Array2::from_shape_vec((lines.len(), cols), values)
        .map_err(|e| format!("'{path}': {e}"))?;
    Ok(Table { data, lines })
}

/// The library's message, with sub-task names and file lines where it names a row.
fn describe(e: &Error, args: &Args, demo: &Table, subs: &[Table]) -> String {
    let name = |i: usize| {
        args.subtasks
            .get(i)
            .map_or(format!("sub-task {i}"), |(n, p)| {
                format!("sub-task '{n}' ({p})")
            })
    };
    let mut msg = e.render(&name);
    if let Error::NonFinite { input, row, .. } = e {
        let (path, lines) = match input {
            pfcs_core::Input::Demo => (args.demo.as_str(), &demo.lines),
            pfcs_core::Input::Subtask(i) => (args.subtasks[*i].1.as_str(), &subs[*i].lines),
        };
        if let Some(l) = lines.get(*row) {
            let _ = write!(msg, " (file {path}, line {l})");
        }
    }
    msg
}

fn run(args: &Args) -> Result<String, String> {
    let demo = read_table(&args.demo)?;
    let subs = args
        .subtasks
        .iter()
        .map(|(_, p)| read_table(p))
        .collect::<Result<Vec<_>, _>>()?;
    let names: Vec<&str> = args.subtasks.iter().map(|(n, _)| n.as_str()).collect();
    let why = |e: Error| describe(&e, args, &demo, &subs);
    let (t, d) = demo.data.dim();
    let mut out = String::new();
    let offline = |mode| -> Result<Vec<i64>, String> {
        let views: Vec<_> = subs.iter().map(|s| s.data.view()).collect();
        let seg = Segmenter {
            metric: args.metric,
            mode,
            method: args.method,
            memory_limit: None,
            ..Default::default()
        };
        Ok(seg
            .segment(demo.data.view(), &views)
            .map_err(why)?
            .labels
            .to_vec())
    };
    let streamed = || -> Result<Streamed, String> {
        let mut s =
            StreamSegmenter::new(subs.iter().map(|s| s.data.clone()).collect(), args.metric)
                .map_err(why)?;
        let mut found = Vec::new();
        for (k, row) in demo.data.rows().into_iter().enumerate() {
            let sample: Vec<f64> = row.to_vec();
            found.extend(
                s.push(&sample)
                    .map_err(why)?
                    .into_iter()
                    .map(|det| (det, k)),
            );
        }
        found.extend(s.finish().into_iter().map(|det| (det, t)));
        let mut labels = vec![UNLABELLED; t];
        for (det, _) in &found {
            labels[det.start..det.stop].fill(det.subtask as i64);
        }
        Ok((labels, found, s.latency()))
    };

    let _ = writeln!(
        out,
        "{}: {t} samples x {d} dimensions; metric {}",
        args.demo, args.metric
    );
    if args.stream || args.compare {
        let (labels, found, latency) = streamed()?;
        let _ = writeln!(
            out,
            "stream detections (latency bound {latency} samples after a detection's end):"
        );
        let _ = writeln!(
            out,
            "{:>4}  {:<12} {:>8} {:>8} {:>8} {:>14} {:>12}",
            "#", "sub-task", "start", "stop", "samples", "score", "reported at"
        );
        for (n, (det, at)) in found.iter().enumerate() {
            let at = if *at == t {
                "finish".to_string()
            } else {
                at.to_string()
            };
            let _ = writeln!(
                out,
                "{n:>4}  {:<12} {:>8} {:>8} {:>8} {:>14.6} {:>12}",
                names[det.subtask],
                det.start,
                det.stop,
                det.stop - det.start,
                det.score + 0.0,
                at
            );
        }
        if let Some(starts) = &args.truth {
            accuracy(&mut out, "stream", &labels, starts, &names)?;
        }
        if args.compare {
            let gaps = offline(Mode::Gaps)?;
            print_segments(&mut out, "offline gaps", &gaps, &names);
            if let Some(starts) = &args.truth {
                accuracy(&mut out, "offline gaps", &gaps, starts, &names)?;
            }
            let same = gaps.iter().zip(&labels).filter(|(a, b)| a == b).count();
            let _ = writeln!(
                out,
                "label agreement stream vs offline gaps: {same}/{t} = {:.2}%",
                100.0 * same as f64 / t as f64
            );
            let _ = writeln!(
                out,
                "{:<12} {:>8} {:>8} {:>8} {:>8}",
                "sub-task", "offline", "stream", "both", "IoU"
            );
            for (i, name) in names.iter().enumerate() {
                let l = i as i64;
                let a = gaps.iter().filter(|&&g| g == l).count();
                let b = labels.iter().filter(|&&s| s == l).count();
                let both = gaps
                    .iter()
                    .zip(&labels)
                    .filter(|(g, s)| **g == l && **s == l)
                    .count();
                let union = a + b - both;
                let iou = if union == 0 {
                    f64::NAN
                } else {
                    both as f64 / union as f64
                };
                let _ = writeln!(out, "{name:<12} {a:>8} {b:>8} {both:>8} {iou:>8.3}");
            }
        }
    } else {
        let labels = offline(args.mode)?;
        print_segments(&mut out, &format!("offline {}", args.mode), &labels, &names);
        if let Some(starts) = &args.truth {
            accuracy(
                &mut out,
                &format!("offline {}", args.mode),
                &labels,
                starts,
                &names,
            )?;
        }
    }
    Ok(out)
}

fn print_segments(out: &mut String, title: &str, labels: &[i64], names: &[&str]) {
    let _ = writeln!(out, "{title} segments:");
    let _ = writeln!(
        out,
        "{:>4}  {:<12} {:>8} {:>8} {:>8}",
        "#", "sub-task", "start", "stop", "samples"
    );
    let mut start = 0;
    let mut n = 0;
    for k in 1..=labels.len() {
        if k == labels.len() || labels[k] != labels[start] {
            let name = usize::try_from(labels[start])
                .ok()
                .and_then(|i| names.get(i))
                .copied()
                .unwrap_or("-");
            let _ = writeln!(out, "{n:>4}  {name:<12} {start:>8} {k:>8} {:>8}", k - start);
            n += 1;
            start = k;
        }
    }
}

fn accuracy(
    out: &mut String,
    title: &str,
    labels: &[i64],
    starts: &[usize],
    names: &[&str],
) -> Result<(), String> {
    let t = labels.len();
    if starts.len() > names.len() || starts.last().is_some_and(|&s| s >= t) {
        return Err(format!(
            "--truth: {} segments for {} sub-tasks and {t} samples; give one start per sub-task, each below {t}",
            starts.len(),
            names.len()
        ));
    }
    let mut truth = vec![UNLABELLED; t];
    for (j, &s) in starts.iter().enumerate() {
        let e = starts.get(j + 1).copied().unwrap_or(t);
        truth[s..e].fill(j as i64);
    }
    let _ = write!(out, "{title} accuracy:");
    for (j, name) in names.iter().enumerate().take(starts.len()) {
        let total = truth.iter().filter(|&&c| c == j as i64).count();
        let right = truth
            .iter()
            .zip(labels)
            .filter(|(c, l)| **c == j as i64 && *l == *c)
            .count();
        let _ = write!(
            out,
            " {name} {:.2}%",
            100.0 * right as f64 / total.max(1) as f64
        );
    }
    let right = truth.iter().zip(labels).filter(|(c, l)| c == l).count();
    let _ = writeln!(out, "; overall {:.2}%", 100.0 * right as f64 / t as f64);
    Ok(())
}
