//! The extension module `graph_persistence._native`: numpy arrays in, the library on them
//! with the interpreter released, numpy arrays out.
//!
//! Inputs are read while attached to the interpreter (no other Python thread can change the
//! arrays meanwhile) into the library's own graph; the computation then runs detached, on a
//! worker thread when it is large, so that Ctrl-C raises `KeyboardInterrupt` at once.

use crate::input::{self, EdgeArrays, InputError, OptionArgs};
use crate::output;
use graph_persistence::{
    bottleneck as lib_bottleneck, diagram_density as lib_density, persistence as lib_persistence,
    wasserstein as lib_wasserstein, Diagram, EssentialPolicy, Options, Order, Persistence,
    PersistenceError, WeightedGraph,
};
use numpy::ndarray::{Array2, ArrayD, IxDyn};
use numpy::prelude::*;
use numpy::{Element, PyArray1, PyArray2, PyArrayDyn, PyUntypedArray};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, OnceLock};
use std::time::{Duration, Instant};

/// Graphs of at least this many edges run on a worker thread that can be abandoned on Ctrl-C;
/// smaller ones finish in a few milliseconds and run in place.
const WORKER_EDGES: usize = 100_000;

fn error(e: InputError) -> PyErr {
    PyValueError::new_err(e.message)
}

fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Stack of the worker threads: at least the 8 MB of a main thread (the representative
/// cycles recurse with their length), so that moving work off the main thread never turns a
/// deep computation into a stack overflow. Only reserved address space until used.
const WORKER_STACK: usize = 64 << 20;

/// The pool of the batches: rayon's threads with [`WORKER_STACK`] (the global pool's are 2 MB).
fn batch_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("graph-persistence-{i}"))
            .stack_size(WORKER_STACK)
            .build()
            .ok()
    })
    .as_ref()
}

/// Runs `work` detached from the interpreter. With `worker`, on its own thread while this one
/// wakes every 20 ms to let Python handle signals: on Ctrl-C `cancel` is raised (for work that
/// can stop early) and `KeyboardInterrupt` propagates; the abandoned thread's result is
/// dropped when it ends.
fn run_detached<T, F>(
    py: Python<'_>,
    worker: bool,
    cancel: Option<Arc<AtomicBool>>,
    work: F,
) -> PyResult<T>
where
    F: FnOnce() -> T + Send + 'static,
    T: Send + 'static,
{
    if !worker {
        return Ok(py.detach(work));
    }
    let (tx, mut rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("graph-persistence".into())
        .stack_size(WORKER_STACK)
        .spawn(move || {
            // The receiver is gone after an interrupt: nobody wants the result then.
            let _ = tx.send(work());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(Duration::from_millis(20)), rx));
        rx = back;
        match got {
            Ok(v) => return Ok(v),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    if let Some(flag) = &cancel {
                        flag.store(true, Ordering::Relaxed);
                    }
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the computation ended without a result (an internal error: please report it)",
                ))
            }
        }
    }
}

/// `obj` as a C-contiguous numpy array (no copy when it already is one), of `dtype` if given.
fn contiguous<'py>(
    obj: &Bound<'py, PyAny>,
    dtype: Option<&str>,
    what: &str,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    let np = obj.py().import("numpy")?;
    let kwargs = PyDict::new(obj.py());
    if let Some(d) = dtype {
        kwargs.set_item("dtype", d)?;
    }
    let a = np
        .call_method("ascontiguousarray", (obj,), Some(&kwargs))
        .map_err(|e| {
            // numpy's word on a ragged list or a wrong type, in one line naming the argument;
            // anything else (MemoryError, KeyboardInterrupt) as it is.
            let py = obj.py();
            if e.is_instance_of::<PyValueError>(py) || e.is_instance_of::<PyTypeError>(py) {
                PyTypeError::new_err(format!(
                    "{what}: numpy cannot make an array of it ({})",
                    e.value(py)
                ))
            } else {
                e
            }
        })?;
    Ok(a.cast_into::<PyUntypedArray>()?)
}

/// The dtype kind (`b'i'`, `b'u'`, `b'f'`, ...) and item size of an array or array-like.
fn kind_of(a: &Bound<'_, PyUntypedArray>) -> (u8, usize) {
    let d = a.dtype();
    (d.kind(), d.itemsize())
}

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype().to_string()
}

/// `obj` as a contiguous integer array in native byte order, or a `TypeError`.
fn integer_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyUntypedArray>> {
    let a = contiguous(obj, None, what)?;
    let (kind, size) = kind_of(&a);
    if kind != b'i' && kind != b'u' {
        return Err(PyTypeError::new_err(format!(
            "{what} must be an integer array, got dtype {}",
            dtype_name(&a)
        )));
    }
    // Spelled without a byte order, numpy's dtype is the native one.
    let native = format!("{}{size}", kind as char);
    contiguous(a.as_any(), Some(&native), what)
}

/// `obj` as a contiguous float64 array (integers and narrower floats converted).
fn float_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = contiguous(obj, None, what)?;
    let (kind, _) = kind_of(&a);
    if a.len() > 0 && !matches!(kind, b'f' | b'i' | b'u') {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a real-valued array, got dtype {}",
            dtype_name(&a)
        )));
    }
    let a = contiguous(a.as_any(), Some("float64"), what)?;
    Ok(a.cast_into::<PyArrayDyn<f64>>()?)
}

macro_rules! by_int_dtype {
    ($kind:expr, $size:expr, |$T:ident| $body:expr, $other:expr) => {
        match ($kind, $size) {
            (b'i', 1) => {
                type $T = i8;
                $body
            }
            (b'i', 2) => {
                type $T = i16;
                $body
            }
            (b'i', 4) => {
                type $T = i32;
                $body
            }
            (b'i', 8) => {
                type $T = i64;
                $body
            }
            (b'u', 1) => {
                type $T = u8;
                $body
            }
            (b'u', 2) => {
                type $T = u16;
                $body
            }
            (b'u', 4) => {
                type $T = u32;
                $body
            }
            (b'u', 8) => {
                type $T = u64;
                $body
            }
            _ => $other,
        }
    };
}

/// The elements of a contiguous array of element type `T`.
fn with_slice<T: Element, R>(
    a: &Bound<'_, PyUntypedArray>,
    f: impl FnOnce(&[T]) -> PyResult<R>,
) -> PyResult<R> {
    let typed = a.cast::<PyArrayDyn<T>>()?;
    let ro = typed
        .try_readonly()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let s = ro
        .as_slice()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    f(s)
}

/// The integers of `a` converted to `T` (the ids of edges of dtype `target`), or a
/// `ValueError` naming the first that does not fit.
fn ints_as<T: crate::ids::Id>(
    a: &Bound<'_, PyUntypedArray>,
    what: &str,
    target: &str,
) -> PyResult<Vec<T>> {
    let (kind, size) = kind_of(a);
    by_int_dtype!(
        kind,
        size,
        |S| with_slice::<S, _>(a, |s| {
            s.iter()
                .map(|&x| {
                    T::narrow(crate::ids::Id::wide(x)).ok_or_else(|| {
                        value_error(format!(
                            "{what}: id {x} does not fit the dtype of edges ({target})"
                        ))
                    })
                })
                .collect()
        }),
        Err(PyTypeError::new_err(format!(
            "{what} must be an integer array"
        )))
    )
}

/// Shifts as `(row-major i32 values, d)`; one-dimensional shifts are one column.
fn shifts_of(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<i32>, usize)> {
    let a = integer_array(obj, "shifts")?;
    let shape = a.shape().to_vec();
    let d = match shape.as_slice() {
        [_] => 1,
        [_, d] => *d,
        _ => {
            return Err(value_error(format!(
                "shifts must have shape (m, d), got shape {shape:?}"
            )))
        }
    };
    let (kind, size) = kind_of(&a);
    let values: Vec<i32> = by_int_dtype!(
        kind,
        size,
        |S| with_slice::<S, _>(&a, |s| {
            s.iter()
                .enumerate()
                .map(|(i, &x)| {
                    i32::try_from(crate::ids::Id::wide(x)).ok().ok_or_else(|| {
                        value_error(format!(
                            "edge {} has shift component {x}, beyond the 32-bit range of shifts",
                            i / d.max(1)
                        ))
                    })
                })
                .collect()
        }),
        Err(PyTypeError::new_err("shifts must be an integer array"))
    )?;
    Ok((values, d))
}

/// A graph read from Python, ready to be computed detached.
struct Prepared {
    graph: WeightedGraph,
    options: Options,
    names: Names,
    /// Where the JSON's sampled Betti curve starts, before the end is known.
    extreme: Option<f64>,
}

/// The arguments of one graph, as Python passed them.
struct GraphArgs<'a, 'py> {
    edges: &'a Bound<'py, PyAny>,
    weights: &'a Bound<'py, PyAny>,
    shifts: Option<&'a Bound<'py, PyAny>>,
    vertices: Option<&'a Bound<'py, PyAny>>,
    vertex_values: Option<&'a Bound<'py, PyAny>>,
}

fn prepare(py: Python<'_>, g: &GraphArgs<'_, '_>, args: &OptionArgs) -> PyResult<Prepared> {
    let weights = float_array(g.weights, "weights")?;
    if weights.ndim() != 1 {
        return Err(value_error(format!(
            "weights must have shape (m,), got shape {:?}",
            weights.shape()
        )));
    }
    let shifts = g.shifts.map(shifts_of).transpose()?;
    let options = input::options(args, shifts.is_some()).map_err(error)?;
    let values = g
        .vertex_values
        .map(|v| float_array(v, "vertex_values"))
        .transpose()?;
    let vertices = g
        .vertices
        .map(|v| integer_array(v, "vertices"))
        .transpose()?;
    let flat = |shape: &[usize], what: &str| match shape {
        [_] => Ok(()),
        _ => Err(value_error(format!(
            "{what} must be one-dimensional, got shape {shape:?}"
        ))),
    };
    if let Some(v) = &values {
        flat(v.shape(), "vertex_values")?;
    }
    if let Some(v) = &vertices {
        flat(v.shape(), "vertices")?;
    }
    let mut edges = contiguous(g.edges, None, "edges")?;
    let (mut kind, mut size) = kind_of(&edges);
    if edges.len() == 0 && kind != b'i' && kind != b'u' {
        // `[]` and other empty inputs: no edges, ids of the vertices' dtype (else int64).
        (kind, size) = vertices.as_ref().map_or((b'i', 8), kind_of);
        let np = py.import("numpy")?;
        let dtype = format!("{}{size}", kind as char);
        edges = np
            .call_method1("empty", ((0, 2), dtype))?
            .cast_into::<PyUntypedArray>()?;
    }
    let shape = edges.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 {
        return Err(value_error(format!(
            "edges must have shape (m, 2), got shape {shape:?}"
        )));
    }
    if kind != b'i' && kind != b'u' {
        return Err(PyTypeError::new_err(format!(
            "edges must be an integer array of shape (m, 2), got dtype {}",
            dtype_name(&edges)
        )));
    }
    let edges = integer_array(edges.as_any(), "edges")?;
    let ro_weights = weights
        .try_readonly()
        .map_err(|e| value_error(e.to_string()))?;
    let w = ro_weights
        .as_slice()
        .map_err(|e| value_error(e.to_string()))?;
    let ro_values = values
        .as_ref()
        .map(|v| v.try_readonly().map_err(|e| value_error(e.to_string())))
        .transpose()?;
    let vv = ro_values
        .as_ref()
        .map(|r| r.as_slice().map_err(|e| value_error(e.to_string())))
        .transpose()?;
    let shifts_ref = shifts.as_ref().map(|(s, d)| (s.as_slice(), *d));
    let extreme = output::extreme_weight(w, &options);
    let (graph, names) = by_int_dtype!(
        kind,
        size,
        |T| {
            let vertex_list = vertices
                .as_ref()
                .map(|v| ints_as::<T>(v, "vertices", &dtype_name(&edges)))
                .transpose()?;
            with_slice::<T, _>(&edges, |endpoints| {
                let built = input::build_graph(&EdgeArrays {
                    endpoints,
                    weights: w,
                    shifts: shifts_ref,
                    vertices: vertex_list.as_deref(),
                    vertex_values: vv,
                })
                .map_err(error)?;
                let names = Names {
                    offset: built.offset,
                    count: built.ids.len(),
                    ids: PyArray1::from_vec(py, built.ids).into_any().unbind(),
                };
                Ok((built.graph, names))
            })?
        },
        return Err(PyTypeError::new_err(format!(
            "edges must be an integer array, got dtype {}",
            dtype_name(&edges)
        )))
    );
    Ok(Prepared {
        graph,
        options,
        names,
        extreme,
    })
}

/// What the detached computation hands back: the result and its arrays' contents.
struct Computed {
    result: Persistence,
    points: Vec<Vec<f64>>,
    windings: Option<Vec<i32>>,
    grid_start: f64,
    parallel_edges: usize,
}

fn compute(
    graph: &WeightedGraph,
    options: &Options,
    extreme: Option<f64>,
) -> Result<Computed, PersistenceError> {
    let result = lib_persistence(graph, options)?;
    let points = result
        .diagrams
        .par_iter()
        .map(|d| output::points(d, options.order))
        .collect();
    let dim = graph.shift_dim();
    let windings = (result.spanning.is_some())
        .then(|| result.diagram(1).map(|d| output::windings(d, dim)))
        .flatten();
    let grid_start = output::grid_start(extreme, options.order, result.end);
    let parallel_edges = output::parallel_edges(graph);
    Ok(Computed {
        parallel_edges,
        result,
        points,
        windings,
        grid_start,
    })
}

/// The caller's vertex ids, and how a vertex index of the library's graph maps to one.
struct Names {
    /// `Some(lo)`: vertex `k` is id `lo + k`; `None`: the k-th of `ids`.
    offset: Option<i128>,
    /// Number of ids.
    count: usize,
    /// The ids (a numpy array of the dtype of `edges`).
    ids: Py<PyAny>,
}

impl Names {
    fn name(&self, py: Python<'_>, k: usize) -> String {
        match self.offset {
            Some(lo) => (lo + k as i128).to_string(),
            None => self
                .ids
                .bind(py)
                .get_item(k)
                .and_then(|x| x.str().map(|s| s.to_string()))
                .unwrap_or_else(|_| k.to_string()),
        }
    }
}

/// The library's error, with the vertex named by its id in the caller's numbering.
fn computation_error(py: Python<'_>, e: &PersistenceError, names: &Names) -> PyErr {
    error(input::persistence_error(e, |k| names.name(py, k)))
}

fn readonly<'py, T>(a: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    let kwargs = PyDict::new(a.py());
    kwargs.set_item("write", false)?;
    a.as_any().call_method("setflags", (), Some(&kwargs))?;
    Ok(a)
}

fn rows_f64(py: Python<'_>, flat: Vec<f64>, cols: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let k = flat.len() / cols.max(1);
    let a = Array2::from_shape_vec((k, cols), flat).map_err(|e| value_error(e.to_string()))?;
    readonly(a.into_pyarray(py))
}

/// A Betti curve's breakpoints and values.
type Curve<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i64>>);

/// Persistence diagrams of one graph and the counts that explain them.
///
/// Made by `persistence()`, the builders and `persistence_batch()`. Diagrams are `(k, 2)`
/// float64 arrays of `(birth, death)` rows; an essential class (one that never dies) has
/// death `-inf` under the superlevel order and `+inf` under sublevel.
#[pyclass(frozen, name = "Persistence", module = "graph_persistence")]
pub struct PyPersistence {
    result: Persistence,
    parallel_edges: usize,
    options: Options,
    grid_start: f64,
    names: Names,
    diagrams: Vec<Py<PyArray2<f64>>>,
    windings: Option<Py<PyArray2<i32>>>,
    shift_dim: usize,
}

impl PyPersistence {
    fn new(
        py: Python<'_>,
        c: Computed,
        names: Names,
        options: Options,
        shift_dim: usize,
    ) -> PyResult<Self> {
        let diagrams = c
            .points
            .into_iter()
            .map(|p| rows_f64(py, p, 2).map(Bound::unbind))
            .collect::<PyResult<_>>()?;
        let windings = c
            .windings
            .map(|w| {
                let k = w.len() / shift_dim.max(1);
                let a = Array2::from_shape_vec((k, shift_dim), w)
                    .map_err(|e| value_error(e.to_string()))?;
                readonly(a.into_pyarray(py)).map(Bound::unbind)
            })
            .transpose()?;
        Ok(PyPersistence {
            parallel_edges: c.parallel_edges,
            result: c.result,
            options,
            grid_start: c.grid_start,
            names,
            diagrams,
            windings,
            shift_dim,
        })
    }

    /// A dimension argument: 0, 1 or 2.
    fn dim(dim: i64) -> PyResult<usize> {
        match dim {
            0..=2 => Ok(dim as usize),
            _ => Err(value_error(format!(
                "dimension must be 0, 1 or 2, got {dim}"
            ))),
        }
    }

    fn empty_rows(py: Python<'_>) -> PyResult<Bound<'_, PyArray2<f64>>> {
        rows_f64(py, Vec::new(), 2)
    }

    fn loops(&self) -> PyResult<&[graph_persistence::PersistencePair]> {
        if !self.options.cycles {
            return Err(value_error(
                "cycles were not computed: pass cycles=True to persistence()",
            ));
        }
        Ok(self.result.diagram(1).map_or(&[][..], |d| &d.pairs[..]))
    }
}

#[pymethods]
impl PyPersistence {
    /// `"superlevel"` (thresholds fall: an edge is present at t when weight >= t) or
    /// `"sublevel"`.
    #[getter]
    fn order(&self) -> &'static str {
        input::order_name(self.result.order)
    }

    /// `"open"` (edges with a non-zero shift left out) or `"periodic"` (the quotient on the
    /// torus).
    #[getter]
    fn boundary(&self) -> &'static str {
        input::boundary_name(self.result.boundary)
    }

    /// The filtration's end: where total persistence closes the essential classes (the floor;
    /// for sublevel the ceiling, or the last value entered when it is infinite).
    #[getter]
    fn end(&self) -> f64 {
        self.result.end
    }

    /// Number of vertices: the distinct ids of the edges (or the `vertices` given).
    #[getter]
    fn vertices(&self) -> usize {
        self.names.count
    }

    /// Edges in the complex (within the floor or ceiling, and not cut by the open boundary).
    #[getter]
    fn edges(&self) -> usize {
        self.result.edges
    }

    /// Edges beyond the floor (or ceiling), left out of the complex.
    #[getter]
    fn excluded_edges(&self) -> usize {
        self.result.excluded_edges
    }

    /// Edges left out because they cross the boundary (open boundary only).
    #[getter]
    fn cut_edges(&self) -> usize {
        self.result.cut_edges
    }

    /// Filled triangles (with `triangles=True`).
    #[getter]
    fn triangles(&self) -> usize {
        self.result.triangles
    }

    /// The input's vertex ids by internal index, ascending, in the dtype of `edges`.
    #[getter]
    fn vertex_ids(&self, py: Python<'_>) -> Py<PyAny> {
        self.names.ids.clone_ref(py)
    }

    /// The diagrams by dimension: 0 and 1, and 2 with triangles (read-only arrays).
    #[getter]
    fn diagrams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.diagrams.iter().map(|d| d.clone_ref(py)))
    }

    /// The `(k, 2)` diagram of dimension `dim`. `essential="inf"` gives essential classes
    /// death `-inf` (superlevel) or `+inf` (sublevel); `"end"` closes them at `end`; `"drop"`
    /// leaves them out. A dimension not computed (2 without triangles) is empty.
    #[pyo3(signature = (dim, *, essential = "inf"))]
    fn diagram<'py>(
        &self,
        py: Python<'py>,
        dim: i64,
        essential: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dim = Self::dim(dim)?;
        let Some(d) = self.diagrams.get(dim) else {
            return Self::empty_rows(py);
        };
        match essential {
            "inf" => Ok(d.bind(py).clone()),
            "end" | "drop" => {
                let pairs = &self.result.diagrams[dim].pairs;
                let mut flat = Vec::with_capacity(2 * pairs.len());
                for p in pairs {
                    match (p.death(), essential) {
                        (Some(death), _) => flat.extend([p.birth, death]),
                        (None, "end") => flat.extend([p.birth, self.result.end]),
                        (None, _) => {}
                    }
                }
                rows_f64(py, flat, 2)
            }
            other => Err(value_error(format!(
                "essential must be 'inf', 'end' or 'drop', got {other:?}"
            ))),
        }
    }

    /// The same intervals in GUDHI's convention, as `SimplexTree.persistence_intervals_in_dimension`
    /// gives them for the graph filtered by `-weight` (superlevel: every value negated, so
    /// birth < death and an essential class dies at `+inf`) or by `weight` (sublevel: as is).
    fn gudhi_intervals<'py>(
        &self,
        py: Python<'py>,
        dim: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dim = Self::dim(dim)?;
        let Some(d) = self.result.diagrams.get(dim) else {
            return Self::empty_rows(py);
        };
        let mut flat = output::points(d, self.result.order);
        if self.result.order == Order::Superlevel {
            flat.iter_mut().for_each(|x| *x = -*x);
        }
        rows_f64(py, flat, 2)
    }

    /// Every interval as GUDHI's `SimplexTree.persistence()` lists them: `(dim, (birth,
    /// death))` tuples in GUDHI's convention (see `gudhi_intervals`), highest dimension first,
    /// then by decreasing lifetime.
    fn gudhi_persistence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let sign = if self.result.order == Order::Superlevel {
            -1.0
        } else {
            1.0
        };
        let mut all: Vec<(usize, f64, f64)> = Vec::new();
        for d in self.result.diagrams.iter().rev() {
            let mut rows: Vec<(usize, f64, f64)> = d
                .pairs
                .iter()
                .map(|p| {
                    let death = p.death().map_or(f64::INFINITY, |x| sign * x);
                    (d.dimension, sign * p.birth, death)
                })
                .collect();
            rows.sort_by(|a, b| (b.2 - b.1).total_cmp(&(a.2 - a.1)));
            all.extend(rows);
        }
        let items = all
            .into_iter()
            .map(|(dim, b, d)| (dim, (b, d)).into_pyobject(py))
            .collect::<PyResult<Vec<Bound<'py, PyTuple>>>>()?;
        PyList::new(py, items)
    }

    /// `Σ |death − birth|^p` over dimension `dim`, essential classes closed at `end`.
    #[pyo3(signature = (dim, p = 1.0))]
    fn total_persistence(&self, dim: i64, p: f64) -> PyResult<f64> {
        let dim = Self::dim(dim)?;
        if !(p.is_finite() && p > 0.0) {
            return Err(value_error(format!("p must be a positive number, got {p}")));
        }
        Ok(self.result.total_persistence_p(dim, p))
    }

    /// β_dim at threshold `t` (superlevel: counting what is present at t, edges of weight >=
    /// t). `t` a number gives an int; an array gives an int64 array of its shape (the curve
    /// sampled on a grid).
    fn betti<'py>(
        &self,
        py: Python<'py>,
        dim: i64,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dim = Self::dim(dim)?;
        let curve = self.result.betti_curve(dim);
        let is_array = t.cast::<PyUntypedArray>().is_ok()
            || t.cast::<PyList>().is_ok()
            || t.cast::<PyTuple>().is_ok();
        if !is_array {
            let x: f64 = t.extract().map_err(|_| {
                PyTypeError::new_err("t must be a number or an array of thresholds")
            })?;
            if x.is_nan() {
                return Err(value_error("threshold t is NaN"));
            }
            return Ok(curve.at(x).into_pyobject(py)?.into_any());
        }
        let grid = float_array(t, "t")?;
        let ro = grid
            .try_readonly()
            .map_err(|e| value_error(e.to_string()))?;
        let values = ro.as_slice().map_err(|e| value_error(e.to_string()))?;
        if values.iter().any(|x| x.is_nan()) {
            return Err(value_error("thresholds t contain NaN"));
        }
        let counts: Vec<i64> = values.iter().map(|&x| curve.at(x) as i64).collect();
        let a = ArrayD::from_shape_vec(IxDyn(grid.shape()), counts)
            .map_err(|e| value_error(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// The exact Betti curve of dimension `dim`: `(thresholds, betti)`, float64 and int64
    /// arrays in filtration order; β equals `betti[i]` from `thresholds[i]` on (inclusive) to
    /// the next threshold, and 0 before the first.
    fn betti_curve<'py>(&self, py: Python<'py>, dim: i64) -> PyResult<Curve<'py>> {
        let dim = Self::dim(dim)?;
        let curve = self.result.betti_curve(dim);
        let t: Vec<f64> = curve.steps.iter().map(|s| s.0).collect();
        let b: Vec<i64> = curve.steps.iter().map(|s| s.1 as i64).collect();
        Ok((PyArray1::from_vec(py, t), PyArray1::from_vec(py, b)))
    }

    /// Periodic only: the `(k, d)` int32 winding vectors of the dimension-1 points, row for row
    /// with `diagram(1)`; non-zero exactly for loops that wind. `None` for an open boundary.
    #[getter]
    fn windings(&self, py: Python<'_>) -> Option<Py<PyArray2<i32>>> {
        self.windings.as_ref().map(|w| w.clone_ref(py))
    }

    /// Number of loops that wind (periodic; 0 otherwise).
    #[getter]
    fn winding_loops(&self) -> usize {
        self.result.winding_loops()
    }

    /// Periodic only: entry k is the threshold at which some component's windings first span
    /// rank k + 1 (NaN: never). `None` for an open boundary.
    #[getter]
    fn rank_thresholds<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.result.spanning.as_ref().map(|s| {
            let v: Vec<f64> = s
                .rank_thresholds
                .iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect();
            PyArray1::from_vec(py, v)
        })
    }

    /// Periodic only: entry k is the first threshold at which some component wraps along axis
    /// k (NaN: never). `None` for an open boundary.
    #[getter]
    fn axis_thresholds<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.result.spanning.as_ref().map(|s| {
            let v: Vec<f64> = s
                .axis_thresholds
                .iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect();
            PyArray1::from_vec(py, v)
        })
    }

    /// With `cycles=True`: for each row of `diagram(1)`, the int64 row indices of `edges`
    /// along a closed walk that starts with the birth edge.
    fn cycles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let arrays = self.loops()?.iter().map(|p| {
            let c: Vec<i64> = p.cycle().unwrap_or(&[]).iter().map(|&k| k as i64).collect();
            PyArray1::from_vec(py, c)
        });
        PyList::new(py, arrays)
    }

    /// With `cycles=True`: for each cycle, int8 `1` where the walk goes from `edges[k, 0]` to
    /// `edges[k, 1]` (the shift counts positively) and `-1` against.
    fn cycle_directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let arrays = self
            .loops()?
            .iter()
            .map(|p| PyArray1::from_vec(py, p.cycle_directions().unwrap_or(&[]).to_vec()));
        PyList::new(py, arrays)
    }

    /// With `cycles=True` and `triangles=True`: for each loop that dies, the edge rows of a
    /// cycle still alive just before its death (a set, mod 2); `None` for loops that never die.
    fn death_cycles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .loops()?
            .iter()
            .map(|p| match p.death_cycle() {
                Some(c) => {
                    let c: Vec<i64> = c.iter().map(|&k| k as i64).collect();
                    PyArray1::from_vec(py, c).into_any()
                }
                None => py.None().into_bound(py),
            })
            .collect::<Vec<_>>();
        PyList::new(py, items)
    }

    /// The JSON `persistence diagram` writes for the same graph and options (the command
    /// line's layout; `betti_grid=K` adds its `betti_curve` sampled at K thresholds).
    #[pyo3(signature = (*, betti_grid = None, pretty = false))]
    fn to_json(&self, betti_grid: Option<usize>, pretty: bool) -> PyResult<String> {
        output::cli_json(
            &self.result,
            &self.options,
            self.names.count,
            self.parallel_edges,
            self.grid_start,
            betti_grid,
            pretty,
        )
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        let points: Vec<String> = self
            .result
            .diagrams
            .iter()
            .map(|d| d.pairs.len().to_string())
            .collect();
        format!(
            "Persistence(order='{}', boundary='{}', vertices={}, edges={}, points=[{}]{})",
            self.order(),
            self.boundary(),
            self.names.count,
            self.result.edges,
            points.join(", "),
            if self.shift_dim > 0 {
                format!(", winding_loops={}", self.result.winding_loops())
            } else {
                String::new()
            }
        )
    }
}

fn option_args<'a>(
    order: &'a str,
    floor: Option<f64>,
    ceiling: Option<f64>,
    boundary: Option<&'a str>,
    triangles: bool,
    cycles: bool,
    keep_zero: bool,
) -> OptionArgs<'a> {
    OptionArgs {
        order,
        floor,
        ceiling,
        boundary,
        triangles,
        cycles,
        keep_zero,
    }
}

/// Persistent homology of the weighted graph with edges `edges[k] = (u, v)` of weight
/// `weights[k]`.
///
/// edges: (m, 2) array of any integer dtype. Ids may be sparse or negative: the ids that
///     occur are the vertices (`vertex_ids`), and messages name vertices by these ids.
/// weights: (m,) real array; every weight finite.
/// shifts: optional (m, d) integer array, d = 1..3: the lattice shift of the image of
///     `edges[k, 1]` seen from `edges[k, 0]` on a periodic domain.
/// order: "superlevel" (thresholds fall: an edge is present at t when weight >= t; a vertex
///     enters with its strongest edge) or "sublevel".
/// floor: superlevel only (default 0): edges below it are left out; essential classes are
///     closed there for total persistence. -inf keeps every edge.
/// ceiling: sublevel only (default +inf): edges above it are left out.
/// boundary: "open" (shifted edges left out) or "periodic" (the quotient on the torus, with
///     windings and spanning thresholds); default "periodic" when shifts are given.
/// triangles: fill every 3-cycle when its last edge enters, so loops can die.
/// cycles: attach representative cycles (edge rows) to the loops.
/// keep_zero: keep points with death == birth.
/// vertices: optional 1-D integer array, the whole vertex set (isolated vertices included);
///     every edge's ids must be among them.
/// vertex_values: optional values aligned with `vertices`: where each vertex enters (no later
///     than its edges).
///
/// Bad input raises ValueError (TypeError for a wrong dtype) naming the edge row and what is
/// wrong. The computation releases the GIL; Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (
    edges, weights, *, shifts = None, order = "superlevel", floor = None, ceiling = None,
    boundary = None, triangles = false, cycles = false, keep_zero = false, vertices = None,
    vertex_values = None
))]
#[allow(clippy::too_many_arguments)]
fn persistence(
    py: Python<'_>,
    edges: &Bound<'_, PyAny>,
    weights: &Bound<'_, PyAny>,
    shifts: Option<&Bound<'_, PyAny>>,
    order: &str,
    floor: Option<f64>,
    ceiling: Option<f64>,
    boundary: Option<&str>,
    triangles: bool,
    cycles: bool,
    keep_zero: bool,
    vertices: Option<&Bound<'_, PyAny>>,
    vertex_values: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyPersistence> {
    let args = option_args(
        order, floor, ceiling, boundary, triangles, cycles, keep_zero,
    );
    let g = GraphArgs {
        edges,
        weights,
        shifts,
        vertices,
        vertex_values,
    };
    let Prepared {
        graph,
        options,
        names,
        extreme,
    } = prepare(py, &g, &args)?;
    let shift_dim = graph.shift_dim();
    let big = graph.edges().len() >= WORKER_EDGES;
    let computed = run_detached(py, big, None, move || compute(&graph, &options, extreme))?
        .map_err(|e| computation_error(py, &e, &names))?;
    PyPersistence::new(py, computed, names, options, shift_dim)
}

/// One graph of a batch: `(edges, weights)`, `(edges, weights, shifts)` or a dict with those
/// keys (and optionally `vertices`, `vertex_values`).
fn batch_item<'py>(item: &Bound<'py, PyAny>, i: usize) -> PyResult<[Option<Bound<'py, PyAny>>; 5]> {
    if let Ok(d) = item.cast::<PyDict>() {
        let get = |k: &str| d.get_item(k);
        let (Some(e), Some(w)) = (get("edges")?, get("weights")?) else {
            return Err(value_error(format!(
                "graph {i}: a dict needs the keys 'edges' and 'weights'"
            )));
        };
        let opt = |k: &str| -> PyResult<Option<Bound<'py, PyAny>>> {
            Ok(get(k)?.filter(|x| !x.is_none()))
        };
        return Ok([
            Some(e),
            Some(w),
            opt("shifts")?,
            opt("vertices")?,
            opt("vertex_values")?,
        ]);
    }
    let parts: Vec<Bound<'py, PyAny>> = item
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "graph {i}: expected (edges, weights[, shifts]) or a dict"
            ))
        })?
        .collect::<PyResult<_>>()?;
    match parts.len() {
        2 | 3 => {
            let mut it = parts.into_iter();
            let e = it.next();
            let w = it.next();
            let s = it.next().filter(|x| !x.is_none());
            Ok([e, w, s, None, None])
        }
        n => Err(value_error(format!(
            "graph {i}: expected (edges, weights[, shifts]), got {n} items"
        ))),
    }
}

fn prefixed(py: Python<'_>, e: PyErr, i: usize) -> PyErr {
    let message = format!("graph {i}: {}", e.value(py));
    if e.is_instance_of::<PyTypeError>(py) {
        PyTypeError::new_err(message)
    } else if e.is_instance_of::<PyValueError>(py) {
        value_error(message)
    } else {
        e
    }
}

/// Persistence of many graphs, in parallel on all cores; results in input order.
#[pyfunction]
#[pyo3(signature = (
    graphs, *, order = "superlevel", floor = None, ceiling = None, boundary = None,
    triangles = false, cycles = false, keep_zero = false
))]
#[allow(clippy::too_many_arguments)]
fn persistence_batch(
    py: Python<'_>,
    graphs: &Bound<'_, PyAny>,
    order: &str,
    floor: Option<f64>,
    ceiling: Option<f64>,
    boundary: Option<&str>,
    triangles: bool,
    cycles: bool,
    keep_zero: bool,
) -> PyResult<Vec<PyPersistence>> {
    let args = option_args(
        order, floor, ceiling, boundary, triangles, cycles, keep_zero,
    );
    let mut prepared = Vec::new();
    for (i, item) in graphs.try_iter()?.enumerate() {
        let item = item?;
        let [e, w, s, v, vv] = batch_item(&item, i)?;
        let (Some(e), Some(w)) = (e, w) else {
            return Err(value_error(format!(
                "graph {i}: edges and weights are needed"
            )));
        };
        let g = GraphArgs {
            edges: &e,
            weights: &w,
            shifts: s.as_ref(),
            vertices: v.as_ref(),
            vertex_values: vv.as_ref(),
        };
        prepared.push(prepare(py, &g, &args).map_err(|e| prefixed(py, e, i))?);
        // Reading a long batch takes a while too.
        py.check_signals()?;
    }
    let (jobs, kept): (Vec<_>, Vec<_>) = prepared
        .into_iter()
        .map(|p| ((p.graph, p.options, p.extreme), (p.names, p.options)))
        .unzip();
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let dims: Vec<usize> = jobs.iter().map(|j| j.0.shift_dim()).collect();
    let results = run_detached(py, true, Some(cancel), move || {
        let run = || {
            jobs.par_iter()
                .map(|(g, o, x)| (!flag.load(Ordering::Relaxed)).then(|| compute(g, o, *x)))
                .collect::<Vec<_>>()
        };
        match batch_pool() {
            Some(pool) => pool.install(run),
            None => run(),
        }
    })?;
    let mut out = Vec::with_capacity(results.len());
    for (i, ((r, (names, options)), dim)) in results.into_iter().zip(kept).zip(dims).enumerate() {
        let r = r.ok_or_else(|| PyRuntimeError::new_err("the batch was cancelled"))?;
        let c = r.map_err(|e| prefixed(py, computation_error(py, &e, &names), i))?;
        out.push(PyPersistence::new(py, c, names, options, dim)?);
    }
    Ok(out)
}

/// A diagram argument: a `(k, 2)` array of `(birth, death)` rows, death ±inf for essential.
fn diagram_arg(obj: &Bound<'_, PyAny>, which: &str) -> PyResult<Diagram> {
    let a = float_array(obj, which)?;
    let shape = a.shape().to_vec();
    let ok = matches!(shape.as_slice(), [_, 2]) || a.len() == 0;
    if !ok {
        return Err(value_error(format!(
            "{which} must have shape (k, 2): (birth, death) rows, got shape {shape:?}"
        )));
    }
    let ro = a.try_readonly().map_err(|e| value_error(e.to_string()))?;
    let rows = ro.as_slice().map_err(|e| value_error(e.to_string()))?;
    output::diagram_from_points(rows, which).map_err(error)
}

fn policy(essential: &str) -> PyResult<EssentialPolicy> {
    essential.parse().map_err(|e: String| value_error(e))
}

/// The end at which `floor` closes essential points: required when there are any.
fn end_for(diagrams: &[&Diagram], end: Option<f64>, needed: bool) -> PyResult<f64> {
    let any = diagrams.iter().any(|d| d.essential_count() > 0);
    match end {
        Some(e) => Ok(e),
        None if any && needed => Err(value_error(
            "the diagrams have essential points (infinite deaths): give end= (the filtration's \
             end, Persistence.end) to close them there, or essential='match'",
        )),
        None => Ok(0.0),
    }
}

/// Diagrams this large make the exact matching take a while: compute on a worker thread.
const WORKER_POINTS: usize = 400;

/// The bottleneck distance between two diagrams (ground metric L∞, exact).
#[pyfunction]
#[pyo3(signature = (a, b, *, end = None, essential = "floor"))]
fn bottleneck(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    end: Option<f64>,
    essential: &str,
) -> PyResult<f64> {
    let (da, db) = (diagram_arg(a, "a")?, diagram_arg(b, "b")?);
    let policy = policy(essential)?;
    let end = end_for(&[&da, &db], end, policy == EssentialPolicy::Floor)?;
    let big = da.pairs.len() + db.pairs.len() >= WORKER_POINTS;
    run_detached(py, big, None, move || lib_bottleneck(&da, &db, end, policy))?
        .map_err(|e| value_error(e.to_string()))
}

/// The p-Wasserstein distance between two diagrams (ground metric L∞, exact).
#[pyfunction]
#[pyo3(signature = (a, b, p = 1.0, *, end = None, essential = "floor"))]
fn wasserstein(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    p: f64,
    end: Option<f64>,
    essential: &str,
) -> PyResult<f64> {
    let (da, db) = (diagram_arg(a, "a")?, diagram_arg(b, "b")?);
    let policy = policy(essential)?;
    let end = end_for(&[&da, &db], end, policy == EssentialPolicy::Floor)?;
    let big = da.pairs.len() + db.pairs.len() >= WORKER_POINTS;
    run_detached(py, big, None, move || {
        lib_wasserstein(&da, &db, p, end, policy)
    })?
    .map_err(|e| value_error(e.to_string()))
}

/// The superposed-diagram histogram: `(counts, edges, outside)` with `counts[i, j]` the mean
/// number of points per diagram with birth in bin i and death in bin j of `bins` equal bins
/// over `[lo, hi]` (`edges`, `bins + 1` values); essential points sit at death = `end`.
#[pyfunction]
#[pyo3(signature = (diagrams, lo, hi, bins, *, end = None))]
#[allow(clippy::type_complexity)]
fn diagram_density<'py>(
    py: Python<'py>,
    diagrams: &Bound<'py, PyAny>,
    lo: f64,
    hi: f64,
    bins: usize,
    end: Option<f64>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, usize)> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(value_error(format!(
            "lo and hi must be finite with lo < hi, got {lo} and {hi}"
        )));
    }
    if bins == 0 {
        return Err(value_error("bins must be at least 1"));
    }
    let ds: Vec<Diagram> = diagrams
        .try_iter()?
        .enumerate()
        .map(|(i, d)| diagram_arg(&d?, &format!("diagram {i}")))
        .collect::<PyResult<_>>()?;
    let refs: Vec<&Diagram> = ds.iter().collect();
    let end = end_for(&refs, end, true)?;
    let dens = lib_density(&refs, end, lo, hi, bins);
    let flat: Vec<f64> = dens.counts.into_iter().flatten().collect();
    let counts =
        Array2::from_shape_vec((bins, bins), flat).map_err(|e| value_error(e.to_string()))?;
    Ok((
        counts.into_pyarray(py),
        PyArray1::from_vec(py, dens.birth_edges),
        dens.outside,
    ))
}

/// `k` evenly spaced thresholds from `start` to `stop`, both included.
#[pyfunction]
fn linear_grid(py: Python<'_>, start: f64, stop: f64, k: usize) -> Bound<'_, PyArray1<f64>> {
    PyArray1::from_vec(py, graph_persistence::linear_grid(start, stop, k))
}

/// For bench.py: seconds of `reps` calls of the library's `persistence()` alone (default
/// options, the result freed within the time) on the graph of these arrays, built once, in
/// this process and build.
#[pyfunction]
#[pyo3(signature = (edges, weights, reps = 5))]
fn _library_seconds(
    py: Python<'_>,
    edges: &Bound<'_, PyAny>,
    weights: &Bound<'_, PyAny>,
    reps: usize,
) -> PyResult<Vec<f64>> {
    let args = option_args("superlevel", None, None, None, false, false, false);
    let g = GraphArgs {
        edges,
        weights,
        shifts: None,
        vertices: None,
        vertex_values: None,
    };
    let p = prepare(py, &g, &args)?;
    let (graph, options) = (p.graph, p.options);
    run_detached(py, true, None, move || {
        (0..reps)
            .map(|_| {
                let start = Instant::now();
                let r = lib_persistence(std::hint::black_box(&graph), &options);
                // Freeing the result is part of the cost of a call, here as in Python.
                drop(std::hint::black_box(r));
                start.elapsed().as_secs_f64()
            })
            .collect()
    })
}

/// Persistent homology of weighted networks (the compiled part of `graph_persistence`).
#[pymodule(name = "_native")]
mod native {
    #[pymodule_export]
    use super::{
        _library_seconds, bottleneck, diagram_density, linear_grid, persistence, persistence_batch,
        wasserstein, PyPersistence,
    };

    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::types::PyModuleMethods;
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
