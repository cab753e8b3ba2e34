//! Conversions between numpy arrays, Python objects and the Rust types, and the errors.

use std::fmt::Display;

use gid_rbd::{Force, Se3};
use nalgebra::{DMatrix, Matrix3, Vector3};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A 1-D array argument: any sequence of numbers, converted to `float64` if it is not already.
pub type Vector<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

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

/// Runs `f` on the array's data, without a copy when it is contiguous.
pub fn with_slice<R>(a: &Vector<'_>, f: impl FnOnce(&[f64]) -> R) -> R {
    match a.as_slice() {
        Ok(s) => f(s),
        Err(_) => {
            let v: Vec<f64> = a.as_array().iter().copied().collect();
            f(&v)
        }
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
