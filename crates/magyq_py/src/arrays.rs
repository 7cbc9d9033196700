//! numpy arrays in and out: any strides and any real dtype in, converted to float64 once and
//! copied into Rust vectors (the filters then run without the GIL); float64 arrays out.

use magyq_geometry::Frame;
use nalgebra::Vector3;
use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// `obj` as a float64 array (`numpy.asarray(obj, dtype=float64)`), its shape and its values in
/// C order. Real dtypes (float, int, uint, bool) are converted; any other dtype is refused
/// rather than reinterpreted.
pub(crate) fn f64_values(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let kind = a.dtype().kind();
        if !matches!(kind, b'f' | b'i' | b'u' | b'b') {
            return Err(PyTypeError::new_err(format!(
                "{name}: dtype {} is not a real number type (float, int or bool)",
                a.dtype()
            )));
        }
    }
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj, np.getattr("float64")?)).map_err(|e| {
        PyTypeError::new_err(format!("{name}: cannot be read as a float64 array: {e}"))
    })?;
    let arr = arr.cast_into::<PyArrayDyn<f64>>().map_err(|e| {
        PyTypeError::new_err(format!("{name}: cannot be read as a float64 array: {e}"))
    })?;
    let ro = arr.readonly();
    let view = ro.as_array();
    Ok((view.shape().to_vec(), view.iter().copied().collect()))
}

/// A (N,) array.
pub(crate) fn vector(obj: &Bound<'_, PyAny>, name: &str, n: Option<usize>) -> PyResult<Vec<f64>> {
    let (shape, v) = f64_values(obj, name)?;
    if shape.len() != 1 || n.is_some_and(|n| shape[0] != n) {
        let want = n.map_or_else(|| "(N,)".to_owned(), |n| format!("({n},)"));
        return Err(PyValueError::new_err(format!("{name}: shape {shape:?}, expected {want}")));
    }
    Ok(v)
}

/// A (N, k) array as rows.
pub(crate) fn rows<const K: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
) -> PyResult<Vec<[f64; K]>> {
    let (shape, v) = f64_values(obj, name)?;
    if shape != [n, K] {
        return Err(PyValueError::new_err(format!("{name}: shape {shape:?}, expected ({n}, {K})")));
    }
    Ok(v.chunks_exact(K).map(|c| std::array::from_fn(|i| c[i])).collect())
}

/// A (N,) mask of 0/1 or booleans.
pub(crate) fn mask(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<bool>> {
    let v = vector(obj, name, Some(n))?;
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            if x == 1.0 {
                Ok(true)
            } else if x == 0.0 {
                Ok(false)
            } else {
                Err(PyValueError::new_err(format!("{name}[{i}] = {x}: a mask holds 0/1 or bools")))
            }
        })
        .collect()
}

/// A reading row: `None` unless every component is finite (NaN = sensor absent, as the CLI's
/// readers do).
pub(crate) fn reading(r: &[f64; 3]) -> Option<Vector3<f64>> {
    r.iter().all(|c| c.is_finite()).then(|| Vector3::new(r[0], r[1], r[2]))
}

/// Time stamps in ns: `t_ns` as given, or `t_s` rounded to the ns (`round(t_s·1e9)`, as the
/// CSV readers do; exact for stamps below about 10⁶ s — pass `t_ns` for absolute epochs).
pub(crate) fn stamps(
    t_s: Option<&Bound<'_, PyAny>>,
    t_ns: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<i64>> {
    match (t_s, t_ns) {
        (_, Some(t)) if !t.is_none() => {
            if let Ok(a) = t.cast::<PyUntypedArray>()
                && !matches!(a.dtype().kind(), b'i' | b'u')
            {
                return Err(PyTypeError::new_err(format!(
                    "t_ns: dtype {} is not an integer type (nanoseconds)",
                    a.dtype()
                )));
            }
            let np = t.py().import("numpy")?;
            let arr = np.call_method1("asarray", (t, np.getattr("int64")?))?;
            let arr = arr.cast_into::<PyArrayDyn<i64>>()?;
            let ro = arr.readonly();
            let view = ro.as_array();
            if view.ndim() != 1 {
                return Err(PyValueError::new_err(format!(
                    "t_ns: shape {:?}, expected (N,)",
                    view.shape()
                )));
            }
            Ok(view.iter().copied().collect())
        }
        (Some(t), _) if !t.is_none() => {
            let v = vector(t, "t_s", None)?;
            v.iter()
                .enumerate()
                .map(|(i, &t)| {
                    if !t.is_finite() {
                        Err(PyValueError::new_err(format!("t_s[{i}] = {t}: time must be finite")))
                    } else if t.abs() > 9.2e9 {
                        Err(PyValueError::new_err(format!("t_s[{i}] = {t}: time out of range")))
                    } else {
                        Ok((t * 1e9).round() as i64)
                    }
                })
                .collect()
        }
        _ => Err(PyValueError::new_err("t_s (seconds) or t_ns (nanoseconds) is required")),
    }
}

/// `"ned"` / `"enu"`.
pub(crate) fn frame(s: &str, name: &str) -> PyResult<Frame> {
    match s.to_ascii_lowercase().as_str() {
        "ned" => Ok(Frame::Ned),
        "enu" => Ok(Frame::Enu),
        _ => {
            Err(PyValueError::new_err(format!("{name}: {s:?} is not a frame (\"ned\" or \"enu\")")))
        }
    }
}

/// A (N,) float64 array.
pub(crate) fn out1(py: Python<'_>, v: Vec<f64>) -> Py<PyAny> {
    Array1::from(v).into_pyarray(py).into_any().unbind()
}

/// A (N,) bool array.
pub(crate) fn out1_bool(py: Python<'_>, v: Vec<bool>) -> Py<PyAny> {
    Array1::from(v).into_pyarray(py).into_any().unbind()
}

/// A (N,) int64 array.
pub(crate) fn out1_i64(py: Python<'_>, v: Vec<i64>) -> Py<PyAny> {
    Array1::from(v).into_pyarray(py).into_any().unbind()
}

/// A (D, N) float64 array owning `v` (row-major, D rows of N values), without a copy.
pub(crate) fn out2_rows<'py>(
    py: Python<'py>,
    d: usize,
    n: usize,
    v: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = Array2::from_shape_vec((d, n), v)
        .map_err(|e| PyValueError::new_err(format!("internal: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}

/// A (N, K) float64 array from rows.
pub(crate) fn out2<const K: usize>(py: Python<'_>, rows: Vec<[f64; K]>) -> PyResult<Py<PyAny>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let a = Array2::from_shape_vec((n, K), flat)
        .map_err(|e| PyValueError::new_err(format!("internal: {e}")))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}
