//! Conversions between the core's types and Python objects (tuples, typed result objects,
//! numpy arrays).
//!
//! Only re-expression happens here: frames are changed with the core's own `rotate`, and no
//! quantity is computed that the core does not already hold.

use compush_core::geometry::Shape;
use compush_core::model::rotate;
use compush_core::{Episode, EpisodeResult, LineOfAction, Model, RewardTerms, Vec2, OBS_SIZE};
use numpy::{
    Element, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadwriteArray1, PyReadwriteArray2,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat};

/// `(x, y)` from a vector.
pub fn pair(v: Vec2) -> (f64, f64) {
    (v.x, v.y)
}

/// A vector from `(x, y)`.
pub fn vec2(p: Option<(f64, f64)>) -> Option<Vec2> {
    p.map(|(x, y)| Vec2::new(x, y))
}

/// A line of action (`compush_core::LineOfAction`), payload frame, from the centroid.
#[pyclass(frozen, eq, module = "compush._core", name = "LineOfAction")]
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    #[pyo3(get)]
    point: (f64, f64),
    #[pyo3(get)]
    direction: (f64, f64),
    #[pyo3(get)]
    heading: f64,
    #[pyo3(get)]
    converged: bool,
    #[pyo3(get)]
    in_estimate: bool,
    #[pyo3(get)]
    duration: f64,
    #[pyo3(get)]
    speed: f64,
    #[pyo3(get)]
    offset_sd: Option<f64>,
}

#[pymethods]
impl Line {
    fn __repr__(&self) -> String {
        format!(
            "LineOfAction(point={:?}, direction={:?}, heading={:?}, converged={}, in_estimate={}, duration={:?})",
            self.point,
            self.direction,
            self.heading,
            py_bool(self.converged),
            py_bool(self.in_estimate),
            self.duration
        )
    }
}

/// `repr` of an optional value as Python writes it (`None`, or the value).
fn py_opt<T: std::fmt::Debug>(v: &Option<T>) -> String {
    v.as_ref().map_or_else(|| "None".to_string(), |x| format!("{x:?}"))
}

fn py_bool(b: bool) -> &'static str {
    if b {
        "True"
    } else {
        "False"
    }
}

/// The lines of an episode of `model`, each marked with whether the estimate uses it.
pub fn lines(model: &Model, lines: &[LineOfAction]) -> Vec<Line> {
    lines
        .iter()
        .map(|l| Line {
            point: pair(l.point),
            direction: pair(l.direction),
            heading: l.heading,
            converged: l.converged,
            in_estimate: model.line_in_estimate(l),
            duration: l.duration,
            speed: l.speed,
            offset_sd: l.offset_sd,
        })
        .collect()
}

/// A finished episode's result (`compush_core::EpisodeResult`; see `_core.pyi`).
#[pyclass(frozen, eq, module = "compush._core", name = "EpisodeResult")]
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    #[pyo3(get)]
    com_true: (f64, f64),
    #[pyo3(get)]
    com_estimate: Option<(f64, f64)>,
    #[pyo3(get)]
    error_m: Option<f64>,
    #[pyo3(get)]
    error_pct: Option<f64>,
    #[pyo3(get)]
    elapsed_s: f64,
    #[pyo3(get)]
    phases_converged: usize,
    #[pyo3(get)]
    success: bool,
    #[pyo3(get)]
    lines: Vec<Line>,
    #[pyo3(get)]
    com_covariance: Option<((f64, f64), (f64, f64))>,
    #[pyo3(get)]
    com_in_region: Option<bool>,
}

#[pymethods]
impl Outcome {
    fn __repr__(&self) -> String {
        format!(
            "EpisodeResult(com_true={:?}, com_estimate={}, error_pct={}, elapsed_s={:?}, phases_converged={}, success={})",
            self.com_true,
            py_opt(&self.com_estimate),
            py_opt(&self.error_pct),
            self.elapsed_s,
            self.phases_converged,
            py_bool(self.success)
        )
    }
}

/// An episode's result as a typed object.
pub fn result(model: &Model, r: &EpisodeResult) -> Outcome {
    Outcome {
        com_true: pair(r.com_true),
        com_estimate: r.com_estimate.map(pair),
        error_m: r.error,
        error_pct: r.error_pct,
        elapsed_s: r.elapsed,
        phases_converged: r.phases_converged,
        success: r.success,
        lines: lines(model, &r.lines),
        com_covariance: r.com_covariance.map(|c| ((c[(0, 0)], c[(0, 1)]), (c[(1, 0)], c[(1, 1)]))),
        com_in_region: r.com_in_region,
    }
}

/// What a renderer needs to draw an episode (see `_core.pyi`).
#[pyclass(frozen, eq, module = "compush._core", name = "Scene")]
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    #[pyo3(get)]
    centroid: (f64, f64),
    #[pyo3(get)]
    yaw: f64,
    #[pyo3(get)]
    outline: Vec<(f64, f64)>,
    #[pyo3(get)]
    radius: Option<f64>,
    #[pyo3(get)]
    com_true: (f64, f64),
    #[pyo3(get)]
    com_estimate: Option<(f64, f64)>,
    #[pyo3(get)]
    attachment_point: (f64, f64),
    #[pyo3(get)]
    attachment_normal: (f64, f64),
    #[pyo3(get)]
    heading: f64,
    #[pyo3(get)]
    lines: Vec<Line>,
    #[pyo3(get)]
    phase: usize,
    #[pyo3(get)]
    n_phases: usize,
    #[pyo3(get)]
    time: f64,
    #[pyo3(get)]
    done: bool,
    #[pyo3(get)]
    measured_valid: bool,
    #[pyo3(get)]
    diameter: f64,
}

#[pymethods]
impl Scene {
    fn __repr__(&self) -> String {
        format!(
            "Scene(centroid={:?}, yaw={:?}, phase={}/{}, time={:?}, done={}, lines={})",
            self.centroid,
            self.yaw,
            self.phase,
            self.n_phases,
            self.time,
            py_bool(self.done),
            self.lines.len()
        )
    }
}

/// The scene of an episode.
pub fn scene(e: &Episode) -> Scene {
    let model = e.model();
    let payload = e.payload();
    let com = e.body().mass.com;
    // The payload frame's origin is the centroid; the state tracks the CoM.
    let centroid = payload.position - rotate(com, payload.yaw);
    let n_phases = model.attachments.len();
    let attachment = model.attachments[e.phase().min(n_phases - 1)];
    let radius = match model.shape {
        Shape::Disk { radius } => Some(radius),
        _ => None,
    };
    Scene {
        centroid: pair(centroid),
        yaw: payload.yaw,
        outline: model.shape.outline().vertices().iter().map(|v| pair(*v)).collect(),
        radius,
        com_true: pair(com),
        com_estimate: e.result().and_then(|r| r.com_estimate).map(pair),
        attachment_point: pair(attachment.point),
        attachment_normal: pair(attachment.inward_normal),
        heading: e.observation().heading,
        lines: lines(model, e.lines()),
        phase: e.phase(),
        n_phases,
        time: e.time(),
        done: e.is_done(),
        measured_valid: e.measurement().valid,
        diameter: model.diameter,
    }
}

/// The current observation as a float32 `(8,)` array.
pub fn observation<'py>(py: Python<'py>, obs: [f32; OBS_SIZE]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, &obs)
}

/// The one value of a Gymnasium action: a float32 or float64 array of shape (1,) (what the
/// action space samples and agents predict) or a Python float. Anything else is a TypeError
/// before anything is stepped; the env then converts it with its own messages and calls again.
pub fn action(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if let Ok(a) = obj.cast::<PyArray1<f32>>() {
        if let (1, Some(v)) = (a.len(), a.get_owned(0)) {
            return Ok(f64::from(v));
        }
    } else if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if let (1, Some(v)) = (a.len(), a.get_owned(0)) {
            return Ok(v);
        }
    } else if let Ok(f) = obj.cast_exact::<PyFloat>() {
        return Ok(f.value());
    } else if let Ok(a) = obj.cast::<PyUntypedArray>() {
        // A float array of shape (1,) in another byte order: numpy converts its one value.
        if a.shape() == [1] && a.dtype().kind() == b'f' {
            return obj.call_method0(intern!(obj.py(), "item"))?.extract::<f64>();
        }
    }
    Err(PyTypeError::new_err(format!(
        "action must be a float or a float32/float64 array of shape (1,), got {}",
        describe(obj)
    )))
}

/// The per-step `info` of the single env: `phase`, `phase_ended`, `time_s` and
/// `reward_terms` (`error`, `time`).
pub fn step_info<'py>(
    py: Python<'py>,
    phase: usize,
    phase_ended: bool,
    time_s: f64,
    reward: &RewardTerms,
) -> PyResult<Bound<'py, PyDict>> {
    let terms = PyDict::new(py);
    terms.set_item(intern!(py, "error"), reward.error)?;
    terms.set_item(intern!(py, "time"), reward.time)?;
    let info = PyDict::new(py);
    info.set_item(intern!(py, "phase"), phase)?;
    info.set_item(intern!(py, "phase_ended"), phase_ended)?;
    info.set_item(intern!(py, "time_s"), time_s)?;
    info.set_item(intern!(py, "reward_terms"), terms)?;
    Ok(info)
}

/// Describes what `obj` is, for error messages: dtype and shape of an array, else its type.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dtype = a.dtype().str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
        let shape = match a.shape() {
            [n] => format!("({n},)"),
            dims => format!("({})", dims.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
        };
        let layout = if a.is_c_contiguous() { "" } else { ", not C-contiguous" };
        format!("an array of dtype {dtype} and shape {shape}{layout}")
    } else {
        let name = obj.get_type().name().map(|s| s.to_string()).unwrap_or_else(|_| "?".into());
        format!("a {name}")
    }
}

fn wrong(name: &str, want: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    PyValueError::new_err(format!(
        "{name} must be a C-contiguous, writeable numpy array of {want}, got {}",
        describe(obj)
    ))
}

/// Borrows `obj` as a writeable, C-contiguous 1-D array of `T` and length `n`; the error names
/// the argument, the expected and the actual dtype and shape.
pub fn writeable_1d<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    dtype: &str,
    n: usize,
) -> PyResult<PyReadwriteArray1<'py, T>> {
    let want = format!("dtype {dtype} and shape ({n},)");
    let array = obj.cast::<PyArray1<T>>().map_err(|_| wrong(name, &want, obj))?;
    if array.len() != n || !array.is_c_contiguous() {
        return Err(wrong(name, &want, obj));
    }
    array.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!(
            "{name} cannot be written ({e}): pass a writeable array that no other argument shares"
        ))
    })
}

/// Borrows `obj` as a read-only, C-contiguous 1-D array of `T` (numpy dtype `dtype`) and length `n`.
pub fn readonly_1d<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    dtype: &str,
    n: usize,
) -> PyResult<numpy::PyReadonlyArray1<'py, T>> {
    let want = format!("dtype {dtype} and shape ({n},)");
    let err =
        || PyValueError::new_err(format!("{name} must be a C-contiguous numpy array of {want}, got {}", describe(obj)));
    let array = obj.cast::<PyArray1<T>>().map_err(|_| err())?;
    if array.len() != n || !array.is_c_contiguous() {
        return Err(err());
    }
    array.try_readonly().map_err(|e| PyValueError::new_err(format!("{name} cannot be read ({e})")))
}

/// Borrows `obj` as a writeable, C-contiguous float32 array of shape `(n, OBS_SIZE)`.
pub fn observations_2d<'py>(obj: &Bound<'py, PyAny>, name: &str, n: usize) -> PyResult<PyReadwriteArray2<'py, f32>> {
    let want = format!("dtype float32 and shape ({n}, {OBS_SIZE})");
    let array = obj.cast::<PyArray2<f32>>().map_err(|_| wrong(name, &want, obj))?;
    if array.shape() != [n, OBS_SIZE] || !array.is_c_contiguous() {
        return Err(wrong(name, &want, obj));
    }
    array.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!(
            "{name} cannot be written ({e}): pass a writeable array that no other argument shares"
        ))
    })
}

/// Reads `obj` as a C-contiguous float64 array of shape `(n, width)` into rows.
pub fn rows<const W: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; W]>> {
    let err = || PyValueError::new_err(format!("{name} must be a C-contiguous float64 numpy array of shape (n, {W})"));
    let array = obj.cast::<PyArray2<f64>>().map_err(|_| err())?;
    let view = array.try_readonly().map_err(|_| err())?;
    let shape = view.shape();
    if shape[1] != W {
        return Err(err());
    }
    let flat = view.as_slice().map_err(|_| err())?;
    Ok(flat.chunks_exact(W).map(|c| std::array::from_fn(|i| c[i])).collect())
}
