//! Conversions between numpy arrays, Python objects and the Rust types, and the errors.

use std::fmt::Display;

use gid_rbd::{Force, Se3};
use nalgebra::{DMatrix, Matrix3, Vector3};
use numpy::{
    npyffi, AllowTypeChange, PyArray1, PyArrayLike1, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A 1-D array argument: any sequence of numbers, converted to `float64` if it is not already.
///
/// An aligned, contiguous `float64` numpy array (the common case) is read in place: no copy, no
/// allocation and none of `numpy`'s borrow bookkeeping (which allocates a map entry per array
/// and call). Anything else (a list, another dtype, a strided view) is converted once.
pub enum Vector<'py> {
    /// A behaved `float64` array, read in place.
    Array(Bound<'py, PyArray1<f64>>),
    /// Anything else, converted by `numpy`.
    Converted(PyArrayLike1<'py, f64, AllowTypeChange>),
}

impl<'a, 'py> FromPyObject<'a, 'py> for Vector<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(a) = ob.cast::<PyArray1<f64>>() {
            if behaved(&a, 0) {
                return Ok(Vector::Array(a.to_owned()));
            }
        }
        Ok(Vector::Converted(ob.extract()?))
    }
}

/// `ValueError` with the error's message: bad input.
pub fn value_error(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `OSError` with the error's message: a file that cannot be read.
pub fn os_error(e: impl Display) -> PyErr {
    PyOSError::new_err(e.to_string())
}

/// A model error as Python sees it: `OSError` when the file cannot be read, else `ValueError`.
pub fn model_error(e: gid_rbd::ModelError) -> PyErr {
    match e {
        gid_rbd::ModelError::Io { .. } => os_error(e),
        e => value_error(e),
    }
}

/// Whether the array is contiguous, aligned and has all of `flags` (e.g. writeable): whether its
/// data may be read (or written) as a slice.
fn behaved(a: &Bound<'_, PyArray1<f64>>, flags: std::os::raw::c_int) -> bool {
    // SAFETY: a live array object; only its flags field is read.
    let f = unsafe { (*a.as_array_ptr()).flags };
    let need = npyffi::NPY_ARRAY_ALIGNED | flags;
    f & need == need && a.is_contiguous()
}

/// Runs `f` on the array's data, without a copy when it is contiguous.
pub fn with_slice<R>(a: &Vector<'_>, f: impl FnOnce(&[f64]) -> R) -> R {
    match a {
        // SAFETY: the array is aligned and contiguous (checked on extraction, and numpy never
        // changes an existing array's layout); the GIL is held and `f` runs no Python code (no
        // callers pass one that does), so nothing writes to the data while `f` reads it — the
        // guarantee numpy's own C loops rely on.
        Vector::Array(x) => f(unsafe { x.as_slice() }.unwrap_or(&[])),
        Vector::Converted(x) => match x.as_slice() {
            Ok(s) => f(s),
            Err(_) => {
                let v: Vec<f64> = x.as_array().iter().copied().collect();
                f(&v)
            }
        },
    }
}

/// The array's values.
pub fn to_vec(a: &Vector<'_>) -> Vec<f64> {
    with_slice(a, <[f64]>::to_vec)
}

/// A fixed-size vector argument (`what` names it in the error).
pub fn to_array<const N: usize>(a: &Vector<'_>, what: &str) -> PyResult<[f64; N]> {
    let v = to_vec(a);
    <[f64; N]>::try_from(v.as_slice())
        .map_err(|_| value_error(format!("{what} has {} entries; expected {N}", v.len())))
}

/// A 1-D numpy array.
pub fn array1<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

/// `x` as a new numpy array, or written into `out` (a writeable, aligned, contiguous `float64`
/// array of `x.len()` entries), which is returned.
pub fn output<'py>(
    py: Python<'py>,
    x: &[f64],
    out: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let Some(out) = out else {
        return Ok(array1(py, x));
    };
    let wrong = || {
        value_error(format!(
            "out must be a writeable contiguous float64 array of {} entries",
            x.len()
        ))
    };
    let a = out.cast_into::<PyArray1<f64>>().map_err(|_| wrong())?;
    if !behaved(&a, npyffi::NPY_ARRAY_WRITEABLE) || a.len() != x.len() {
        return Err(wrong());
    }
    // SAFETY: aligned, contiguous, writeable and `x.len()` long (checked above); the GIL is held,
    // no Python code runs during the copy, and `x` is the model's own buffer, never numpy's.
    unsafe { a.as_slice_mut() }
        .map_err(|_| wrong())?
        .copy_from_slice(x);
    Ok(a)
}

/// A C-ordered 2-D numpy array from a (column-major) matrix.
pub fn array2<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    rows_array(py, m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

/// A C-ordered `rows × cols` numpy array of `at(r, c)`.
pub fn rows_array<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            v.push(at(r, c));
        }
    }
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

/// A 3×3 matrix as a numpy array.
pub fn matrix3<'py>(py: Python<'py>, m: &Matrix3<f64>) -> PyResult<Bound<'py, PyAny>> {
    rows_array(py, 3, 3, |r, c| m[(r, c)])
}

/// A pose as `(rotation 3×3, translation 3)`.
pub fn pose<'py>(py: Python<'py>, m: &Se3) -> PyResult<Bound<'py, PyAny>> {
    let t = (matrix3(py, &m.rot)?, array1(py, m.trans.as_slice()));
    Ok(t.into_pyobject(py)?.into_any())
}

/// A pose from a rotation matrix (3×3, any nested sequence) and a translation.
pub fn se3_from(rotation: &Bound<'_, PyAny>, translation: &Vector<'_>) -> PyResult<Se3> {
    let rows: Vec<Vec<f64>> = rotation
        .extract()
        .map_err(|_| value_error("rotation must be a 3×3 array of numbers"))?;
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return Err(value_error("rotation must be a 3×3 array of numbers"));
    }
    let rot = Matrix3::from_fn(|r, c| rows[r][c]);
    let p = to_array::<3>(translation, "translation")?;
    Ok(Se3::new(rot, Vector3::from(p)))
}

/// Wrenches `[angular; linear]` as an `n × 6` array.
pub fn wrenches<'py>(py: Python<'py>, f: &[Force]) -> PyResult<Bound<'py, PyAny>> {
    rows_array(py, f.len(), 6, |r, c| {
        if c < 3 {
            f[r].ang[c]
        } else {
            f[r].lin[c - 3]
        }
    })
}

/// A JSON value as a Python object (objects as dicts, arrays as lists, null as None).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match n.as_i64() {
            Some(i) if n.is_i64() => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for x in items {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}
