//! Conversions between Rust values and Python objects: serde values become plain
//! dicts and lists (through Python's `json`), vectors arrive as numpy arrays or
//! sequences of floats.

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use serde::Serialize;

/// `value` as plain Python data (dicts, lists, floats, strings, `None`).
pub fn to_python<'py>(py: Python<'py>, value: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A vector of floats from Python: a one-dimensional float64 numpy array (read in
/// place when contiguous) or any sequence of numbers.
#[derive(FromPyObject)]
pub enum Vector<'py> {
    Array(PyReadonlyArray1<'py, f64>),
    Sequence(Vec<f64>),
}

impl Vector<'_> {
    /// The values, borrowed when possible; `scratch` holds a copy otherwise.
    pub fn slice<'a>(&'a self, scratch: &'a mut Vec<f64>) -> &'a [f64] {
        match self {
            Vector::Array(array) => match array.as_slice() {
                Ok(slice) => slice,
                Err(_) => {
                    scratch.clear();
                    scratch.extend(array.as_array().iter().copied());
                    scratch
                }
            },
            Vector::Sequence(values) => values,
        }
    }
}
