//! Errors as Python exceptions, with the command line's messages.
//!
//! Every error raised by looming is a `looming.LoomingError`. Two kinds are
//! also standard exceptions, so that ordinary Python code catches them:
//!
//! | exception | also a | raised for |
//! | --- | --- | --- |
//! | `looming.InvalidInputError` | `ValueError` | bad data or settings: a malformed CSV cell, times that do not increase, an unknown scenario, an invalid filter setting |
//! | `looming.FileError` | `OSError` | a file or folder that cannot be read |
//! | `looming.LoomingError` | — | a computation that failed on valid input (the estimator's height reached zero, its covariance lost positive definiteness) |
//!
//! Wrong argument *types* (a `float32` frame, a 3-D array) are `TypeError`
//! and `ValueError` as in NumPy. The message is the CLI's error line
//! without its `error: ` prefix (the context chain joined by `: `).

use looming_core::estimation::EkfError;
use looming_sim::SimError;
use pyo3::exceptions::{PyException, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    looming,
    LoomingError,
    PyException,
    "Base class of every error raised by looming."
);

/// `InvalidInputError(LoomingError, ValueError)`, made once per interpreter.
static INVALID_INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
/// `FileError(LoomingError, OSError)`, made once per interpreter.
static FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// Which exception an error becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad data or settings: `InvalidInputError` (a `ValueError`).
    InvalidInput,
    /// A file that cannot be read: `FileError` (an `OSError`).
    File,
    /// A computation that failed on valid input: `LoomingError`.
    Computation,
}

/// A subclass of `LoomingError` and `base`, named `looming.<name>`.
fn subclass<'py>(
    py: Python<'py>,
    name: &str,
    base: Bound<'py, PyType>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__doc__", doc)?;
    namespace.set_item("__module__", "looming")?;
    let bases = PyTuple::new(py, [py.get_type::<LoomingError>(), base])?;
    let made = py
        .get_type::<PyType>()
        .call1((name, bases, namespace))?
        .cast_into::<PyType>()?;
    Ok(made.unbind())
}

/// `looming.InvalidInputError`.
pub fn invalid_input_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    INVALID_INPUT_ERROR
        .get_or_try_init(py, || {
            subclass(
                py,
                "InvalidInputError",
                py.get_type::<PyValueError>(),
                "Bad data or settings (also a ValueError).",
            )
        })
        .map(|made| made.bind(py))
}

/// `looming.FileError`.
pub fn file_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    FILE_ERROR
        .get_or_try_init(py, || {
            subclass(
                py,
                "FileError",
                py.get_type::<PyOSError>(),
                "A file or folder that cannot be read (also an OSError).",
            )
        })
        .map(|made| made.bind(py))
}

/// Which exception `error` becomes: a file error when an I/O error is in
/// its chain, a computation error when the estimator diverged, bad input
/// otherwise.
pub fn kind_of(error: &anyhow::Error) -> ErrorKind {
    let diverged = |ekf: &EkfError| {
        matches!(
            ekf,
            EkfError::HeightNotPositive { .. }
                | EkfError::StateNotFinite { .. }
                | EkfError::CovarianceNotPositiveDefinite { .. }
        )
    };
    for cause in error.chain() {
        if cause.is::<std::io::Error>() {
            return ErrorKind::File;
        }
        if let Some(ekf) = cause.downcast_ref::<EkfError>()
            && diverged(ekf)
        {
            return ErrorKind::Computation;
        }
        if let Some(SimError::Estimator { source, .. }) = cause.downcast_ref::<SimError>()
            && diverged(source)
        {
            return ErrorKind::Computation;
        }
    }
    ErrorKind::InvalidInput
}

/// The CLI's message of `error`: its context chain joined by `: `.
pub fn message_of(error: &anyhow::Error) -> String {
    format!("{error:#}")
}

/// `error` as the Python exception of its kind, with the CLI's message.
pub fn to_py_err(py: Python<'_>, error: &anyhow::Error) -> PyErr {
    let message = message_of(error);
    match kind_of(error) {
        ErrorKind::InvalidInput => invalid_input(py, message),
        ErrorKind::File => match file_error(py) {
            Ok(class) => PyErr::from_type(class.clone(), message),
            // Making the class itself failed (out of memory): say so.
            Err(error) => error,
        },
        ErrorKind::Computation => LoomingError::new_err(message),
    }
}

/// `looming.InvalidInputError(message)`.
pub fn invalid_input(py: Python<'_>, message: String) -> PyErr {
    match invalid_input_error(py) {
        Ok(class) => PyErr::from_type(class.clone(), message),
        Err(error) => error,
    }
}

/// Adds the exception classes to the module.
pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = module.py();
    module.add("LoomingError", py.get_type::<LoomingError>())?;
    module.add("InvalidInputError", invalid_input_error(py)?)?;
    module.add("FileError", file_error(py)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_io_error_anywhere_in_the_chain_is_a_file_error() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let error = anyhow::Error::new(io)
            .context("cannot read x.csv")
            .context("outer");
        assert_eq!(kind_of(&error), ErrorKind::File);
        assert_eq!(message_of(&error), "outer: cannot read x.csv: gone");
    }

    #[test]
    fn a_diverged_estimator_is_a_computation_error_and_a_bad_time_is_bad_input() {
        let diverged =
            anyhow::Error::new(EkfError::HeightNotPositive { height_m: -0.1 }).context("row 3");
        assert_eq!(kind_of(&diverged), ErrorKind::Computation);
        let bad_time = anyhow::Error::new(EkfError::NonIncreasingTime {
            previous_t_s: 1.0,
            t_s: 0.5,
        })
        .context("row 3");
        assert_eq!(kind_of(&bad_time), ErrorKind::InvalidInput);
        assert_eq!(
            message_of(&bad_time),
            "row 3: time 0.5 s does not increase (previous step at 1 s)"
        );
    }
}
