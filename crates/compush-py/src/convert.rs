//! Conversions between the core's types and Python objects (tuples, dicts, numpy arrays).
//!
//! Only re-expression happens here: frames are changed with the core's own `rotate`, and no
//! quantity is computed that the core does not already hold.

use compush_core::geometry::Shape;
use compush_core::model::rotate;
use compush_core::{Episode, EpisodeResult, LineOfAction, Vec2, OBS_SIZE};
use numpy::{
    Element, PyArray1, PyArray2, PyArrayMethods, PyReadwriteArray1, PyReadwriteArray2, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// `(x, y)` from a vector.
pub fn pair(v: Vec2) -> (f64, f64) {
    (v.x, v.y)
}

/// A vector from `(x, y)`.
pub fn vec2(p: Option<(f64, f64)>) -> Option<Vec2> {
    p.map(|(x, y)| Vec2::new(x, y))
}

/// A line of action as a dict: `point`, `direction`, `heading` [rad], `converged`, `duration` [s].
pub fn line_dict<'py>(py: Python<'py>, l: &LineOfAction) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("point", pair(l.point))?;
    d.set_item("direction", pair(l.direction))?;
    d.set_item("heading", l.heading)?;
    d.set_item("converged", l.converged)?;
    d.set_item("duration", l.duration)?;
    Ok(d)
}

/// The lines as a list of dicts.
pub fn lines_list<'py>(py: Python<'py>, lines: &[LineOfAction]) -> PyResult<Bound<'py, PyList>> {
    let items = lines.iter().map(|l| line_dict(py, l)).collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// An episode result as a dict (see `_core.pyi`).
pub fn result_dict<'py>(py: Python<'py>, r: &EpisodeResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("com_true", pair(r.com_true))?;
    d.set_item("com_estimate", r.com_estimate.map(pair))?;
    d.set_item("error_m", r.error)?;
    d.set_item("error_pct", r.error_pct)?;
    d.set_item("elapsed_s", r.elapsed)?;
    d.set_item("phases_converged", r.phases_converged)?;
    d.set_item("success", r.success)?;
    d.set_item("lines", lines_list(py, &r.lines)?)?;
    Ok(d)
}

/// What a renderer needs to draw an episode (see `_core.pyi`).
pub fn scene_dict<'py>(py: Python<'py>, e: &Episode) -> PyResult<Bound<'py, PyDict>> {
    let model = e.model();
    let payload = e.payload();
    let com = e.body().mass.com;
    // The payload frame's origin is the centroid; the state tracks the CoM.
    let centroid = payload.position - rotate(com, payload.yaw);
    let n_phases = model.attachments.len();
    let attachment = model.attachments[e.phase().min(n_phases - 1)];
    let d = PyDict::new(py);
    d.set_item("centroid", pair(centroid))?;
    d.set_item("yaw", payload.yaw)?;
    let outline: Vec<(f64, f64)> = model.shape.outline().vertices().iter().map(|v| pair(*v)).collect();
    d.set_item("outline", outline)?;
    if let Shape::Disk { radius } = model.shape {
        d.set_item("radius", radius)?;
    }
    d.set_item("com_true", pair(com))?;
    d.set_item("attachment_point", pair(attachment.point))?;
    d.set_item("attachment_normal", pair(attachment.inward_normal))?;
    d.set_item("heading", e.observation().heading)?;
    d.set_item("lines", lines_list(py, e.lines())?)?;
    d.set_item("phase", e.phase())?;
    d.set_item("n_phases", n_phases)?;
    d.set_item("time", e.time())?;
    d.set_item("measured_valid", e.measurement().valid)?;
    d.set_item("diameter", model.diameter)?;
    Ok(d)
}

/// The current observation as a float32 `(8,)` array.
pub fn observation<'py>(py: Python<'py>, obs: [f32; OBS_SIZE]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_slice(py, &obs)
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
