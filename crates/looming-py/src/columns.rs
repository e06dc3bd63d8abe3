//! Result columns as a `dict` of NumPy arrays.
//!
//! Numbers become `float64` arrays with NaN where the CLI writes an empty
//! cell (no measurement, no reference), counts become `int64` arrays (or
//! `float64` with NaN when a count may be missing), text becomes a NumPy
//! string array. Columns keep the order they are added in, which is the
//! CLI's column order.

use numpy::{PyArray1, PyArrayMethods as _};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Any 1-D array-like of numbers (a list, an integer or float array) as
/// `float64` values; `ValueError` naming `name` otherwise.
pub fn float_vector(values: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let py = values.py();
    let array = py
        .import("numpy")?
        .getattr("asarray")?
        .call1((values, "float64"))?;
    let array = array.cast::<PyArray1<f64>>().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a 1-D array of numbers, got shape {}",
            array
                .getattr("shape")
                .map_or_else(|_| "?".to_owned(), |shape| shape.to_string())
        ))
    })?;
    Ok(array.readonly().as_array().to_vec())
}

/// Builds the `dict` of columns.
#[derive(Debug)]
pub struct Columns<'py> {
    dict: Bound<'py, PyDict>,
}

impl<'py> Columns<'py> {
    /// An empty set of columns.
    pub fn new(py: Python<'py>) -> Self {
        Self {
            dict: PyDict::new(py),
        }
    }

    /// A `float64` column.
    pub fn numbers(&self, name: &str, values: Vec<f64>) -> PyResult<()> {
        let py = self.dict.py();
        self.dict.set_item(name, PyArray1::from_vec(py, values))
    }

    /// A `float64` column with NaN for `None`.
    pub fn optional_numbers(
        &self,
        name: &str,
        values: impl Iterator<Item = Option<f64>>,
    ) -> PyResult<()> {
        self.numbers(name, values.map(|v| v.unwrap_or(f64::NAN)).collect())
    }

    /// An `int64` column of counts.
    pub fn counts(&self, name: &str, values: impl Iterator<Item = usize>) -> PyResult<()> {
        let py = self.dict.py();
        let values: Vec<i64> = values
            .map(|count| i64::try_from(count).unwrap_or(i64::MAX))
            .collect();
        self.dict.set_item(name, PyArray1::from_vec(py, values))
    }

    /// A NumPy string column.
    pub fn texts<'a>(&self, name: &str, values: impl Iterator<Item = &'a str>) -> PyResult<()> {
        let py = self.dict.py();
        let list: Vec<&str> = values.collect();
        let array = py.import("numpy")?.getattr("array")?.call1((list,))?;
        self.dict.set_item(name, array)
    }

    /// The finished `dict`.
    pub fn into_dict(self) -> Bound<'py, PyDict> {
        self.dict
    }
}
