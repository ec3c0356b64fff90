//! The Python binding of pfcs-core: convert, release the GIL, compute, map errors. Nothing
//! else lives here; argument coercion is in `python/pfcs`, computation in pfcs-core.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;

use pfcs_core::{Method, Metric, Mode, Segmenter};

/// A pfcs-core error as a `ValueError` (`MemoryError` for a result too large), naming
/// sub-tasks as the caller did.
fn value_error(e: pfcs_core::Error, names: Option<&[String]>) -> PyErr {
    let msg = e.render(&|i| match names.and_then(|n| n.get(i)) {
        Some(name) => format!("sub-task '{name}'"),
        None => format!("sub-task {i}"),
    });
    match e {
        pfcs_core::Error::TooLarge { .. } => PyMemoryError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

fn parse<T: std::str::FromStr<Err = pfcs_core::Error>>(s: &str) -> PyResult<T> {
    s.parse().map_err(|e| value_error(e, None))
}

/// similarity(demo, subtask, metric, method) -> ndarray
///
/// The similarity curve of one sub-task over the demonstration (float64, length T - t + 1).
#[pyfunction]
fn similarity<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    subtask: PyReadonlyArray2<'py, f64>,
    metric: &str,
    method: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (metric, method): (Metric, Method) = (parse(metric)?, parse(method)?);
    let (x, y) = (demo.as_array(), subtask.as_array());
    let curve = py
        .detach(|| pfcs_core::similarity(x, y, metric, method))
        .map_err(|e| value_error(e, None))?;
    Ok(curve.into_pyarray(py))
}

/// The arrays of one segmentation: labels, scores (Q), curves, and the runs as
/// (label, start, stop, score) tuples.
type Arrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Vec<Bound<'py, PyArray1<f64>>>,
    Vec<(i64, usize, usize, f64)>,
);

/// segment(demo, subtasks, names, metric, mode, method) -> (labels, scores, curves, runs)
#[pyfunction]
#[pyo3(signature = (demo, subtasks, names, metric, mode, method))]
fn segment<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    subtasks: Vec<PyReadonlyArray2<'py, f64>>,
    names: Option<Vec<String>>,
    metric: &str,
    mode: &str,
    method: &str,
) -> PyResult<Arrays<'py>> {
    let segmenter = Segmenter { metric: parse(metric)?, mode: parse(mode)?, method: parse(method)? };
    let x = demo.as_array();
    let ys: Vec<_> = subtasks.iter().map(|y| y.as_array()).collect();
    let (seg, runs) = py
        .detach(|| {
            let seg = segmenter.segment(x, &ys)?;
            let runs = seg.segments();
            Ok((seg, runs))
        })
        .map_err(|e| value_error(e, names.as_deref()))?;
    let runs = runs
        .into_iter()
        .map(|s| (s.label.map_or(pfcs_core::UNLABELLED, |l| l as i64), s.start, s.stop, s.score))
        .collect();
    let curves = seg.curves.into_iter().map(|c| c.into_pyarray(py)).collect();
    Ok((seg.labels.into_pyarray(py), seg.scores.into_pyarray(py), curves, runs))
}

/// The compiled core of pfcs; use the `pfcs` package, not this module.
#[pymodule]
fn _pfcs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(similarity, m)?)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add("METRICS", Metric::NAMES.to_vec())?;
    m.add("MODES", Mode::NAMES.to_vec())?;
    m.add("METHODS", Method::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
