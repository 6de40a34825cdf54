//! The error mapping of the bindings: each core error becomes one of the exception classes
//! of `planecam._errors` (`to_py_err`), with its message and data.

use planecam::{Arg, Degeneracy, Error};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

// ---------------------------------------------------------------------------------------------
// Errors: the exception classes live in `planecam._errors` (pure Python, so they pickle and
// carry attributes); each core error becomes one of them, with its message and data.

static INVALID_INPUT: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static DEGENERATE: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static NO_REAL_SOLUTION: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The exception class `name` of `planecam._errors`.
fn error_class<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
) -> PyResult<&'py Bound<'py, PyType>> {
    cell.import(py, "planecam._errors", name)
}

/// The argument an invalid-input error is about, as Python spells it.
fn error_argument(e: &Error) -> Option<&'static str> {
    match e {
        Error::Shape { arg, .. }
        | Error::TooFewPoints { arg, .. }
        | Error::NonFinite { arg, .. }
        | Error::InvalidPoint { arg, .. }
        | Error::InvalidValue { arg, .. }
        | Error::OutOfRange { arg, .. }
        | Error::InvalidElement { arg, .. } => Some(arg.name()),
        Error::TooFewElements { .. } => Some(Arg::Lines.name()),
        Error::InvalidOption { option, .. } => Some(option),
        Error::LengthMismatch { .. } => Some(Arg::ImagePoints.name()),
        Error::NotCoplanar { .. } => Some(Arg::ObjectPoints.name()),
        Error::NoModelFound { .. } => Some(Arg::ImagePoints.name()),
        Error::TooFewViews { .. } | Error::InView { .. } => Some(Arg::Views.name()),
        Error::InFrame { .. } => Some(Arg::Frames.name()),
        Error::Degenerate(_) | Error::NoRealSolution { .. } | Error::Interrupted => None,
    }
}

/// The core error as the Python exception of its kind, with its message and data.
pub(crate) fn to_py_err(py: Python<'_>, e: Error) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let message = e.to_string();
        let kwargs = PyDict::new(py);
        // An error in one view of a calibration: the message names the view, the class and
        // data are those of the error inside.
        let class = match e.innermost() {
            Error::Degenerate(d) => {
                kwargs.set_item("reason", d.reason())?;
                let axes: Vec<String> = d.axes().iter().map(|a| a.to_string()).collect();
                kwargs.set_item("axes", PyTuple::new(py, axes)?)?;
                if let Degeneracy::ParallelToAxis { conditioning, .. }
                | Degeneracy::FrontoParallel { conditioning } = d
                {
                    kwargs.set_item("conditioning", *conditioning)?;
                }
                error_class(py, &DEGENERATE, "DegenerateError")?
            }
            Error::NoRealSolution { u, w } => {
                kwargs.set_item("u", *u)?;
                kwargs.set_item("w", *w)?;
                error_class(py, &NO_REAL_SOLUTION, "NoRealSolutionError")?
            }
            Error::Interrupted => {
                return Ok(pyo3::exceptions::PyKeyboardInterrupt::new_err(message));
            }
            other => {
                let arg = if matches!(e, Error::InView { .. }) {
                    Some(Arg::Views.name())
                } else if matches!(e, Error::InFrame { .. }) {
                    Some(Arg::Frames.name())
                } else {
                    error_argument(other)
                };
                kwargs.set_item("argument", arg)?;
                error_class(py, &INVALID_INPUT, "InvalidInputError")?
            }
        };
        Ok(PyErr::from_value(class.call((message,), Some(&kwargs))?))
    };
    build().unwrap_or_else(|err| err)
}

/// The shape error of `arg`: what was expected and the shape given.
pub(crate) fn shape_error(arg: Arg, expected: &'static str, shape: &[usize]) -> Error {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let got = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    Error::Shape { arg, expected, got }
}
