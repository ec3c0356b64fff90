//! The Python binding of pfcs-core: convert, release the GIL, compute, map errors. Nothing
//! else lives here; argument coercion is in `python/pfcs`, computation in pfcs-core.

use ndarray::ArrayView2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyValueError};
use pyo3::prelude::*;

use pfcs_core::{
    Cancel, Features, Method, Metric, Mode, Occurrence, Segmenter, WarpSegmenter, Warper,
};

/// jemalloc, configured to hand freed pages back to the kernel lazily (`MADV_FREE`, never
/// forced): the kernel takes them when it needs memory, and until then the next call reuses
/// them without faulting. A result's curves are tens of megabytes on long demonstrations;
/// from glibc (and from jemalloc's default forced purge) every call got fresh pages, whose
/// faults and zeroing were 17-30 % of a call at T = 1e6. Polars ships jemalloc the same way.
#[cfg(all(target_os = "linux", not(target_env = "musl")))]
mod allocator {
    #[global_allocator]
    static ALLOCATOR: tikv_jemallocator::Jemalloc = tikv_jemallocator::Jemalloc;

    /// jemalloc's `malloc_conf`: a C string it reads when it starts.
    #[repr(transparent)]
    pub struct Conf(*const std::ffi::c_char);
    // SAFETY: a pointer to a static, immutable string.
    unsafe impl Sync for Conf {}

    #[unsafe(export_name = "_rjem_malloc_conf")]
    pub static MALLOC_CONF: Conf = Conf(c"muzzy_decay_ms:-1".as_ptr());
}

/// Below this predicted one-core time (the core's cost model, nanoseconds) a call computes
/// on the calling thread even when the pool has more: on the 2-vCPU VM of the benchmarks the
/// table-setting task (1.3 ms predicted, 0.86-0.93 ms on one thread) took 1.15-1.34 ms on
/// two, the second worker's wake-ups costing more than its half of the work.
const SMALL_NS: f64 = 2e6;

/// The pool of larger calls, with rayon's settings (`RAYON_NUM_THREADS`, else every core).
/// It is this extension's own, not rayon's global pool, so that a thread which computed a
/// small call on itself (and is the worker of its own one-thread pool since) still hands
/// large calls to every core.
fn shared_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().build().ok())
        .as_ref()
}

/// Runs `f` (the core's work, GIL released) on the calling thread when it is `small` or the
/// shared pool has one thread, else on the shared pool.
///
/// Handing a call to a one-thread pool gains nothing and costs a wake-up and a sleep:
/// 0.1 ms per call measured on a 2-vCPU VM, a tenth of a table-setting segmentation. Each
/// calling thread becomes the only worker of its own one-thread pool (its lifetime, so made
/// once); nothing else in this extension uses rayon, so no other work can land in it.
fn compute<R: Send>(small: bool, f: impl FnOnce() -> R + Send) -> R {
    thread_local! {
        static OWN_POOL: Option<rayon::ThreadPool> = rayon::current_thread_index()
            .is_none()
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .use_current_thread()
                    .build()
                    .ok()
            })
            .flatten();
    }
    let shared = shared_pool().filter(|p| p.current_num_threads() > 1);
    OWN_POOL.with(|own| match (own, shared) {
        (Some(own), None) => own.install(f),
        (Some(own), Some(_)) if small => own.install(f),
        (_, Some(shared)) => shared.install(f),
        (None, None) => f(),
    })
}

/// Above this predicted one-core time a call is interruptible with a one-thread pool too:
/// it is handed to the shared pool (a wake-up, 0.1 ms) so that this thread can watch for
/// Ctrl-C. Below it a call computes on the calling thread and Ctrl-C waits for it (at most
/// a few tens of milliseconds, the cost model's error included).
const LONG_NS: f64 = 3e7;

/// Whether the core can spread a call's work over the pool's threads (the paper's metrics)
/// or computes it on one whatever the pool holds (the warp).
#[derive(Clone, Copy)]
enum Work {
    Parallel,
    Serial,
}

/// How often the calling thread checks for signals (Ctrl-C) while the core computes.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// Runs `f` (the core's work) with the GIL released, interruptibly: `f` gets a fresh
/// [`Cancel`] token, which the core polls every millisecond or so.
///
/// A call predicted to take less than [`SMALL_NS`] ([`Work::Serial`]: less than [`LONG_NS`])
/// runs as [`compute`] runs it (no watch: it is over before a signal could be acted on).
/// Serial work (the warp: one thread computes it whatever the pool holds) gains nothing
/// from the pool's other workers, only the watch; handing a certified default call
/// (about 1 ms, predicted above [`SMALL_NS`] by the `2^C` programme it may not need) to
/// the pool cost it 0.5 ms on two threads. Any other call is computed on the shared
/// pool while this thread waits on the result and, every [`SIGNAL_POLL`], takes the GIL
/// back for `PyErr_CheckSignals` (which runs Python's signal handlers on the main thread;
/// elsewhere it does nothing). When a handler raises (Ctrl-C: `KeyboardInterrupt`) the
/// token is cancelled, the core returns within its polling granularity and frees what it
/// holds, and the handler's exception is returned. Other threads are not affected.
fn run<R: Send>(
    py: Python<'_>,
    predicted_ns: f64,
    work: Work,
    f: impl FnOnce(Cancel) -> pfcs_core::Result<R> + Send,
) -> Result<pfcs_core::Result<R>, PyErr> {
    let cancel = Cancel::new();
    let small = predicted_ns
        < match work {
            Work::Serial => LONG_NS,
            Work::Parallel => SMALL_NS,
        };
    let shared = shared_pool().filter(|p| p.current_num_threads() > 1 || predicted_ns >= LONG_NS);
    let pool = match shared {
        Some(pool) if !small => pool,
        _ => return Ok(py.detach(|| compute(small, || f(cancel)))),
    };
    let mut out = None;
    let mut raised: Option<PyErr> = None;
    py.detach(|| {
        let done = (std::sync::Mutex::new(false), std::sync::Condvar::new());
        let token = cancel.clone();
        let (out, raised, done) = (&mut out, &mut raised, &done);
        pool.in_place_scope(|scope| {
            scope.spawn(move |_| {
                /// Wakes the waiting thread even if the work panics (rayon then re-raises
                /// the panic on it, and pyo3 turns it into an exception).
                struct Finished<'a>(&'a (std::sync::Mutex<bool>, std::sync::Condvar));
                impl Drop for Finished<'_> {
                    fn drop(&mut self) {
                        let (lock, wake) = self.0;
                        *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
                        wake.notify_all();
                    }
                }
                let _finished = Finished(done);
                *out = Some(f(token));
            });
            let (lock, wake) = done;
            let mut finished = lock.lock().unwrap_or_else(|e| e.into_inner());
            while !*finished {
                let (guard, waited) = wake
                    .wait_timeout(finished, SIGNAL_POLL)
                    .unwrap_or_else(|e| e.into_inner());
                finished = guard;
                if *finished || !waited.timed_out() || raised.is_some() {
                    continue;
                }
                drop(finished); // the worker may finish while this thread holds the GIL
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    *raised = Some(e);
                    cancel.cancel();
                }
                finished = lock.lock().unwrap_or_else(|e| e.into_inner());
            }
        });
    });
    match (raised, out) {
        (Some(e), _) => Err(e),
        (None, Some(r)) => Ok(r),
        // Unreachable: the scope ran the job (a panic would have been re-raised above).
        (None, None) => Ok(Err(pfcs_core::Error::Interrupted)),
    }
}

/// The cost model's one-core time of this call in nanoseconds (0 for an input the core
/// will refuse: it fails fast).
fn predicted_ns(segmenter: &Segmenter, demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> f64 {
    let lens: Vec<usize> = subtasks.iter().map(|y| y.nrows()).collect();
    let (t, d, metric, method) = (
        demo.nrows(),
        demo.ncols(),
        segmenter.metric,
        segmenter.method,
    );
    pfcs_core::plan(metric, t, &lens, d, method).map_or(0.0, |p| {
        if p.method == Method::Fft {
            p.fft_ns
        } else {
            p.direct_ns
        }
    })
}

/// The warp's predicted one-core time in nanoseconds: a nanosecond per cell of the chain
/// (at the automatic stride where the resolution is fixed), the confidences (a repeat
/// pass) on top.
fn warp_ns(
    segmenter: &WarpSegmenter,
    demo: ArrayView2<f64>,
    templates: &[ArrayView2<f64>],
    classes: &[usize],
) -> f64 {
    let mut w = segmenter.warper.clone();
    let n_classes = classes.iter().max().map_or(0, |c| c + 1);
    if segmenter.fixes_resolution(n_classes) {
        w.stride = pfcs_core::auto_stride(templates);
    }
    let cells = w.cells(demo.dim(), templates, classes) as f64;
    let repeat = Warper {
        occurrence: Occurrence::Repeat,
        order: None,
        ..w
    }
    .cells(demo.dim(), templates, classes) as f64;
    cells
        + if segmenter.warper.runner_up {
            repeat
        } else {
            0.0
        }
}

/// A pfcs-core error as a `ValueError` (`MemoryError` for a result too large), naming
/// sub-tasks by `name`.
fn py_error(e: pfcs_core::Error, name: &dyn Fn(usize) -> String) -> PyErr {
    let msg = e.render(name);
    match e {
        pfcs_core::Error::TooLarge { .. }
        | pfcs_core::Error::WarpTooLarge { .. }
        | pfcs_core::Error::WarpUncertified { .. }
        | pfcs_core::Error::LabelsTooLarge { .. } => PyMemoryError::new_err(msg),
        pfcs_core::Error::Interrupted => PyKeyboardInterrupt::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// The channels' column ranges as Python passes them (`(start, stop)` pairs; None: one
/// channel of every column, the core's empty list).
fn column_ranges(channels: Option<Vec<(usize, usize)>>) -> Vec<std::ops::Range<usize>> {
    channels
        .unwrap_or_default()
        .into_iter()
        .map(|(a, b)| a..b)
        .collect()
}

/// How messages name sub-task `i`: by the caller's name, else by index.
fn subtask_name(names: Option<&[String]>, i: usize) -> String {
    match names.and_then(|n| n.get(i)) {
        Some(name) => format!("sub-task '{name}'"),
        None => format!("sub-task {i}"),
    }
}

/// The core's choices, parsed from their names.
fn segmenter(
    metric: &str,
    mode: &str,
    method: &str,
    memory_limit: Option<u128>,
) -> PyResult<Segmenter> {
    Ok(Segmenter {
        metric: parse(metric)?,
        mode: parse(mode)?,
        method: parse(method)?,
        memory_limit,
        cancel: Cancel::never(),
    })
}

fn parse<T: std::str::FromStr<Err = pfcs_core::Error>>(s: &str) -> PyResult<T> {
    s.parse()
        .map_err(|e| py_error(e, &|i| format!("sub-task {i}")))
}

/// similarity(demo, subtask, metric, method, memory_limit) -> ndarray
///
/// The similarity curve of one sub-task over the demonstration (float64, length T - t + 1).
#[pyfunction]
#[pyo3(signature = (demo, subtask, metric, method, memory_limit=None))]
fn similarity<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    subtask: PyReadonlyArray2<'py, f64>,
    metric: &str,
    method: &str,
    memory_limit: Option<u128>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let segmenter = Segmenter {
        metric: parse(metric)?,
        method: parse(method)?,
        memory_limit,
        ..Default::default()
    };
    let (x, y) = (demo.as_array(), subtask.as_array());
    let ns = predicted_ns(&segmenter, x, &[y]);
    let mut curves = run(py, ns, Work::Parallel, |cancel| {
        Segmenter {
            cancel,
            ..segmenter
        }
        .curves(x, &[y])
    })?
    .map_err(|e| py_error(e, &|_| "the sub-task".into()))?;
    Ok(curves.pop().unwrap_or_default().into_pyarray(py))
}

/// The arrays of one segmentation: labels, curves, and the runs as (label, start, stop,
/// score) tuples.
type Arrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Vec<Bound<'py, PyArray1<f64>>>,
    Vec<(i64, usize, usize, f64)>,
);

/// segment(demo, subtasks, names, metric, mode, method, memory_limit) -> (labels, curves, runs)
#[pyfunction]
#[pyo3(signature = (demo, subtasks, names, metric, mode, method, memory_limit=None))]
#[allow(clippy::too_many_arguments)]
fn segment<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    subtasks: Vec<PyReadonlyArray2<'py, f64>>,
    names: Option<Vec<String>>,
    metric: &str,
    mode: &str,
    method: &str,
    memory_limit: Option<u128>,
) -> PyResult<Arrays<'py>> {
    let segmenter = segmenter(metric, mode, method, memory_limit)?;
    let x = demo.as_array();
    let ys: Vec<_> = subtasks.iter().map(|y| y.as_array()).collect();
    let ns = predicted_ns(&segmenter, x, &ys);
    let (seg, runs) = run(py, ns, Work::Parallel, |cancel| {
        let seg = Segmenter {
            cancel,
            ..segmenter
        }
        .segment(x, &ys)?;
        let runs = seg.segments();
        Ok((seg, runs))
    })?
    .map_err(|e| py_error(e, &|i| subtask_name(names.as_deref(), i)))?;
    let runs = runs
        .into_iter()
        .map(|s| {
            (
                s.label.map_or(pfcs_core::UNLABELLED, |l| l as i64),
                s.start,
                s.stop,
                s.score,
            )
        })
        .collect();
    let curves = seg.curves.into_iter().map(|c| c.into_pyarray(py)).collect();
    Ok((seg.labels.into_pyarray(py), curves, runs))
}

/// labels(demo, subtasks, names, metric, mode, method, memory_limit=None) -> ndarray
///
/// The labels alone (fill: computed piece by piece, memory O(T + M) beyond the input).
#[pyfunction]
#[pyo3(signature = (demo, subtasks, names, metric, mode, method, memory_limit=None))]
#[allow(clippy::too_many_arguments)]
fn labels<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    subtasks: Vec<PyReadonlyArray2<'py, f64>>,
    names: Option<Vec<String>>,
    metric: &str,
    mode: &str,
    method: &str,
    memory_limit: Option<u128>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let segmenter = segmenter(metric, mode, method, memory_limit)?;
    let x = demo.as_array();
    let ys: Vec<_> = subtasks.iter().map(|y| y.as_array()).collect();
    let ns = predicted_ns(&segmenter, x, &ys);
    let z = run(py, ns, Work::Parallel, |cancel| {
        Segmenter {
            cancel,
            ..segmenter
        }
        .labels(x, &ys)
    })?
    .map_err(|e| py_error(e, &|i| subtask_name(names.as_deref(), i)))?;
    Ok(z.into_pyarray(py))
}

/// One warped segment: (class, template, start, stop, cost, confidence).
type WarpRow = (usize, usize, usize, usize, f64, f64);

/// warp(demo, templates, classes, names, occurrence, stride, order=None, exact_classes=None, runner_up=True)
///     -> ([(class, template, start, stop, cost, confidence)], gap)
///
/// One-stage dynamic time warping of class-labelled templates over the demonstration;
/// `order`: the classes in the order performed, if known; `exact_classes`: most classes
/// solved by the exact programme (tests lower it to reach the relaxation on small inputs);
/// `runner_up=False` skips the confidences (each then 0), when only the chain is wanted;
/// `features` ("raw" or "auto"), `channels` (column ranges) and `fixed_resolution` (the
/// chain at the automatic stride, a finer one refining its boundaries) make it pfcs's
/// default method (`WarpSegmenter`);
/// `costs=False` returns the costs as computed (the data scaled to [1, 2)), for the labels
/// alone: nothing can then be out of float64's range; `max_advance`: the most template
/// frames one block may advance (`Warper::max_advance`; by default `AUTO_ADVANCE`: any
/// number where the chain is solved exactly, 2 where the relaxation searches). `gap`: how
/// far the chain's cost may be above its problem's optimum, relative to it
/// (`Warper::segment_with_gap`: 0 where exact).
#[pyfunction]
#[pyo3(signature = (demo, templates, classes, names, occurrence, stride, order=None, exact_classes=None, runner_up=true, features="raw", channels=None, fixed_resolution=false, memory_limit=None, costs=true, max_advance=None))]
#[allow(clippy::too_many_arguments)]
fn warp<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    templates: Vec<PyReadonlyArray2<'py, f64>>,
    classes: Vec<usize>,
    names: Option<Vec<String>>,
    occurrence: &str,
    stride: usize,
    order: Option<Vec<usize>>,
    exact_classes: Option<usize>,
    runner_up: bool,
    features: &str,
    channels: Option<Vec<(usize, usize)>>,
    fixed_resolution: bool,
    memory_limit: Option<u128>,
    costs: bool,
    max_advance: Option<usize>,
) -> PyResult<(Vec<WarpRow>, f64)> {
    let warper = Warper {
        occurrence: parse::<Occurrence>(occurrence)?,
        stride,
        order,
        exact_classes: exact_classes.unwrap_or(pfcs_core::MAX_ONCE_CLASSES),
        certify: true,
        runner_up,
        memory_limit,
        cancel: Cancel::never(),
        max_advance: max_advance.unwrap_or(pfcs_core::AUTO_ADVANCE),
        advances: Vec::new(),
    };
    let segmenter = WarpSegmenter {
        warper,
        fixed_resolution,
        features: parse::<Features>(features)?,
        channels: column_ranges(channels),
    };
    let x = demo.as_array();
    let ys: Vec<_> = templates.iter().map(|y| y.as_array()).collect();
    let ns = warp_ns(&segmenter, x, &ys, &classes);
    let (segs, gap) = run(py, ns, Work::Serial, |cancel| {
        let mut segmenter = segmenter;
        segmenter.warper.cancel = cancel;
        if costs {
            segmenter.segment_with_gap(x, &ys, &classes)
        } else {
            segmenter.segment_unscaled_with_gap(x, &ys, &classes)
        }
    })?
    .map_err(|e| py_error(e, &|i| subtask_name(names.as_deref(), i)))?;
    let rows = segs
        .into_iter()
        .map(|s| (s.class, s.template, s.start, s.stop, s.cost, s.confidence()))
        .collect();
    Ok((rows, gap))
}

/// The transformed demonstration, templates and each channel's kind ("level" or "change").
type Invariant<'py> = (
    Bound<'py, PyArray2<f64>>,
    Vec<Bound<'py, PyArray2<f64>>>,
    Vec<&'static str>,
);

/// invariant(demo, templates, channels=None) -> (demo, templates, kinds)
///
/// What the default warp compares (`pfcs_core::invariant`): per channel (column ranges;
/// None: one channel) its level or its changes, decided from the templates alone.
#[pyfunction]
#[pyo3(signature = (demo, templates, channels=None))]
fn invariant<'py>(
    py: Python<'py>,
    demo: PyReadonlyArray2<'py, f64>,
    templates: Vec<PyReadonlyArray2<'py, f64>>,
    channels: Option<Vec<(usize, usize)>>,
) -> PyResult<Invariant<'py>> {
    let x = demo.as_array();
    let ys: Vec<_> = templates.iter().map(|y| y.as_array()).collect();
    let d = x.ncols();
    let groups = column_ranges(channels);
    if ys.iter().any(|y| y.ncols() != d) || groups.iter().any(|r| r.start >= r.end || r.end > d) {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "invariant: every template needs the demonstration's columns, and every channel a \
             non-empty column range within them",
        ));
    }
    let (tx, tys, kinds) = py.detach(|| pfcs_core::invariant(x, &ys, &groups));
    let names = kinds
        .into_iter()
        .map(|k| match k {
            pfcs_core::Kind::Level => "level",
            pfcs_core::Kind::Change => "change",
        })
        .collect();
    Ok((
        tx.into_pyarray(py),
        tys.into_iter().map(|y| y.into_pyarray(py)).collect(),
        names,
    ))
}

/// side_by_side(parts) -> ndarray
///
/// The channels `parts` (each (T, d_i), one T) as one C-contiguous (T, sum d_i) float64
/// matrix, part after part in every row (`pfcs_core::side_by_side`).
#[pyfunction]
fn side_by_side<'py>(
    py: Python<'py>,
    parts: Vec<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let views: Vec<_> = parts.iter().map(|p| p.as_array()).collect();
    let (m, _) = py
        .detach(|| pfcs_core::side_by_side(&views))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(m.into_pyarray(py))
}

/// score_matrix(curves, demo_len) -> ndarray
///
/// Q (T x M): per sample and sub-task the best similarity of a covering window.
#[pyfunction]
fn score_matrix<'py>(
    py: Python<'py>,
    curves: Vec<PyReadonlyArray1<'py, f64>>,
    demo_len: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let views: Vec<_> = curves.iter().map(|c| c.as_array()).collect();
    let q = py
        .detach(|| {
            compute(false, || {
                let owned: Vec<std::borrow::Cow<[f64]>> = views
                    .iter()
                    .map(|v| v.as_slice().map_or_else(|| v.to_vec().into(), Into::into))
                    .collect();
                let slices: Vec<&[f64]> = owned.iter().map(|c| c.as_ref()).collect();
                pfcs_core::score_matrix(&slices, demo_len)
            })
        })
        .map_err(|e| py_error(e, &|i| format!("curve {i}")))?;
    Ok(q.into_pyarray(py))
}

/// plan(demo_len, subtask_lens, d, metric, method) -> dict
///
/// What a segmentation of that size would do, computing nothing: the method Auto picks,
/// the FFT block size and count, and the cost model's predictions in seconds.
#[pyfunction]
fn plan<'py>(
    py: Python<'py>,
    demo_len: usize,
    subtask_lens: Vec<usize>,
    d: usize,
    metric: &str,
    method: &str,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let p = pfcs_core::plan(parse(metric)?, demo_len, &subtask_lens, d, parse(method)?)
        .map_err(|e| py_error(e, &|i| format!("sub-task {i}")))?;
    let out = pyo3::types::PyDict::new(py);
    out.set_item("method", p.method.name())?;
    out.set_item("block", p.block)?;
    out.set_item("blocks", p.blocks)?;
    out.set_item("direct_s", p.direct_ns * 1e-9)?;
    out.set_item("fft_s", p.fft_ns * 1e-9)?;
    Ok(out)
}

/// The compiled core of pfcs; use the `pfcs` package, not this module.
/// A final segment of a stream: (class, template, start, stop, cost).
type StreamRow = (usize, usize, usize, usize, f64);

/// WarpStream(templates, classes, names=None, occurrence="subset", stride=0, order=None,
///            max_advance=None, features="auto", channels=None, max_delay=None,
///            memory_limit=None)
///
/// The warped chain online (`pfcs_core::WarpStream`): `push` rows as they arrive, receive
/// each segment once it is final; `finish` ends the recording and returns the rest. The
/// interpreter is released while a push computes.
#[pyclass(module = "pfcs._pfcs")]
struct WarpStream {
    inner: pfcs_core::WarpStream,
    names: Option<Vec<String>>,
}

#[pymethods]
impl WarpStream {
    #[new]
    #[pyo3(signature = (templates, classes, names=None, occurrence="subset", stride=0, order=None,
                        max_advance=None, features="auto", channels=None, max_delay=None,
                        memory_limit=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        templates: Vec<PyReadonlyArray2<'_, f64>>,
        classes: Vec<usize>,
        names: Option<Vec<String>>,
        occurrence: &str,
        stride: usize,
        order: Option<Vec<usize>>,
        max_advance: Option<usize>,
        features: &str,
        channels: Option<Vec<(usize, usize)>>,
        max_delay: Option<usize>,
        memory_limit: Option<u128>,
    ) -> PyResult<Self> {
        let warper = Warper {
            occurrence: parse::<Occurrence>(occurrence)?,
            stride,
            order,
            runner_up: false,
            memory_limit,
            max_advance: max_advance.unwrap_or(pfcs_core::AUTO_ADVANCE),
            ..Warper::default()
        };
        let features = parse::<Features>(features)?;
        let channels = column_ranges(channels);
        let ys: Vec<_> = templates.iter().map(|y| y.as_array()).collect();
        let inner = py
            .detach(|| {
                pfcs_core::WarpStream::with_features(&warper, &ys, &classes, features, &channels)
            })
            .map_err(|e| py_error(e, &|i| subtask_name(names.as_deref(), i)))?
            .with_max_delay(max_delay);
        Ok(WarpStream { inner, names })
    }

    /// push(samples) -> [(class, template, start, stop, cost)]: the rows of `samples` (n x
    /// dims) in order; the segments that became final. On an error the rows before the bad
    /// one are pushed.
    fn push(
        &mut self,
        py: Python<'_>,
        samples: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Vec<StreamRow>> {
        let x = samples.as_array();
        let inner = &mut self.inner;
        let segs = py.detach(|| inner.push_many(x));
        self.rows(segs)
    }

    /// finish() -> [(class, template, start, stop, cost)]: ends the recording (the last
    /// block, then every segment not yet emitted); the stream can then take a new one.
    fn finish(&mut self, py: Python<'_>) -> PyResult<Vec<StreamRow>> {
        let inner = &mut self.inner;
        let segs = py.detach(|| inner.finish());
        self.rows(segs)
    }

    /// The columns a pushed row must have.
    #[getter]
    fn dims(&self) -> usize {
        self.inner.dims()
    }

    /// Samples per block.
    #[getter]
    fn stride(&self) -> usize {
        self.inner.stride()
    }

    /// Samples pushed since creation or the last `finish`.
    #[getter]
    fn samples_seen(&self) -> usize {
        self.inner.samples_seen()
    }
}

impl WarpStream {
    fn rows(
        &self,
        segs: pfcs_core::Result<Vec<pfcs_core::WarpSegment>>,
    ) -> PyResult<Vec<StreamRow>> {
        let segs = segs.map_err(|e| py_error(e, &|i| subtask_name(self.names.as_deref(), i)))?;
        Ok(segs
            .into_iter()
            .map(|s| (s.class, s.template, s.start, s.stop, s.cost))
            .collect())
    }
}

#[pymodule]
fn _pfcs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(similarity, m)?)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(score_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(labels, m)?)?;
    m.add_function(wrap_pyfunction!(warp, m)?)?;
    m.add_function(wrap_pyfunction!(invariant, m)?)?;
    m.add_function(wrap_pyfunction!(side_by_side, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_class::<WarpStream>()?;
    m.add("OCCURRENCES", Occurrence::NAMES.to_vec())?;
    m.add("METRICS", Metric::NAMES.to_vec())?;
    m.add("MODES", Mode::NAMES.to_vec())?;
    m.add("METHODS", Method::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
