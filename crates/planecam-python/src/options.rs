//! The one place where the bindings read options (keyword arguments) and guard the boundary.
//!
//! - Conversion: [`number`], [`optional_number`], [`whole`], [`flag`], [`choice`],
//!   [`callback`] read a float, an int, a bool, a string or a callable from any Python object
//!   and raise `InvalidTypeError` (an `InvalidInputError` and a `TypeError`) naming the option
//!   when its Python type is wrong, or `InvalidInputError` when it is out of range. Ranges
//!   that Rust callers need too are checked by the core's option structs; these helpers check
//!   what only Python can get wrong (types, integers beyond any machine size).
//! - [`Given`]: a keyword argument as given (absent or any object, `None` included), so that a
//!   default stays a default and `degeneracy_tol=None` is an error, not a silent default.
//! - [`guard`]: every `#[pyfunction]` body runs inside it; a Rust panic becomes
//!   `planecam.InternalError` instead of `pyo3_runtime.PanicException` (a `BaseException`).
//! - [`Signals`] and [`finish`]: an [`Interrupt`] that runs Python's signal handlers (Ctrl-C)
//!   from detached Rust code, and the conversion of `Error::Interrupted` back into the
//!   `KeyboardInterrupt` the handler raised.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use planecam::interrupt::Interrupt;
use planecam::parallel::MAX_THREADS;
use planecam::{Error, SolveOptions};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString, PyType};
use pyo3::Borrowed;

use crate::errors::to_py_err;

static INVALID_TYPE: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INTERNAL: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static REAL: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INTEGRAL: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn repr(obj: &Bound<'_, PyAny>) -> String {
    let text = obj.repr().map_or_else(|_| "?".into(), |r| r.to_string());
    if text.chars().count() > 60 {
        let head: String = text.chars().take(57).collect();
        format!("{head}...")
    } else {
        text
    }
}

/// `planecam.InvalidTypeError(message, argument=argument)`.
pub(crate) fn type_error(py: Python<'_>, argument: &str, message: String) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let class = INVALID_TYPE.import(py, "planecam._errors", "InvalidTypeError")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("argument", argument)?;
        Ok(PyErr::from_value(class.call((message,), Some(&kwargs))?))
    };
    build().unwrap_or_else(|e| e)
}

fn range_error(argument: &'static str, problem: String) -> Error {
    Error::InvalidOption {
        option: argument,
        problem,
    }
}

/// Whether a conversion error is the object's fault (its type or value), not a
/// `KeyboardInterrupt` or `MemoryError` that must go through unchanged.
pub(crate) fn is_conversion_error(py: Python<'_>, e: &PyErr) -> bool {
    e.is_instance_of::<PyTypeError>(py)
        || e.is_instance_of::<PyValueError>(py)
        || e.is_instance_of::<PyOverflowError>(py)
}

fn is_instance(
    obj: &Bound<'_, PyAny>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
) -> PyResult<bool> {
    let class = cell.import(obj.py(), "numbers", name)?;
    obj.is_instance(class)
}

/// A real number (Python int or float, numpy integer or floating scalar; not a bool, a
/// string, a complex number or an array) as f64. `OverflowError` (an int beyond the float
/// range) becomes a range error.
pub(crate) fn number(
    py: Python<'_>,
    option: &'static str,
    obj: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    if let Ok(f) = obj.cast_exact::<PyFloat>() {
        return Ok(f.value());
    }
    let real = !obj.is_instance_of::<PyBool>()
        && (obj.is_instance_of::<PyInt>() || is_instance(obj, &REAL, "Real")?);
    if !real {
        return Err(type_error(
            py,
            option,
            format!("{option} must be a real number; got {}", repr(obj)),
        ));
    }
    match obj.extract::<f64>() {
        Ok(x) => Ok(x),
        Err(e) if e.is_instance_of::<PyOverflowError>(py) => Err(to_py_err(
            py,
            range_error(
                option,
                format!(
                    "must be a finite number; got {} (too large for a float)",
                    repr(obj)
                ),
            ),
        )),
        Err(e) if is_conversion_error(py, &e) => Err(type_error(
            py,
            option,
            format!("{option} must be a real number; got {}", repr(obj)),
        )),
        Err(e) => Err(e),
    }
}

/// [`number`] or `None`.
pub(crate) fn optional_number(
    py: Python<'_>,
    option: &'static str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<f64>> {
    obj.filter(|o| !o.is_none())
        .map(|o| number(py, option, o))
        .transpose()
}

/// A whole number (Python int or numpy integer; not a bool or a float) in `[lo, hi]`, as
/// `T`; `what` says what is expected ("a whole number >= 1"). The default if absent.
pub(crate) fn whole<T: TryFrom<i128>>(
    py: Python<'_>,
    option: &'static str,
    obj: Option<&Bound<'_, PyAny>>,
    default: T,
    (lo, hi): (i128, i128),
    what: &str,
) -> PyResult<T> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let integral = !obj.is_instance_of::<PyBool>()
        && (obj.is_instance_of::<PyInt>() || is_instance(obj, &INTEGRAL, "Integral")?);
    if !integral {
        return Err(type_error(
            py,
            option,
            format!("{option} must be {what}; got {}", repr(obj)),
        ));
    }
    let value = match obj.extract::<i128>() {
        Ok(v) => Some(v),
        Err(e) if is_conversion_error(py, &e) => None,
        Err(e) => return Err(e),
    };
    match value.filter(|v| (lo..=hi).contains(v)).map(T::try_from) {
        Some(Ok(v)) => Ok(v),
        _ => Err(to_py_err(
            py,
            range_error(option, format!("must be {what}; got {}", repr(obj))),
        )),
    }
}

/// `True` or `False` (or a numpy bool); the default if absent.
pub(crate) fn flag(
    py: Python<'_>,
    option: &'static str,
    obj: &Given<'_>,
    default: bool,
) -> PyResult<bool> {
    let Some(obj) = obj.get() else {
        return Ok(default);
    };
    // PyO3's bool conversion takes exactly `bool` and numpy's bool, not ints or other truthy
    // objects.
    if let Ok(b) = obj.extract::<bool>() {
        return Ok(b);
    }
    Err(type_error(
        py,
        option,
        format!("{option} must be True or False; got {}", repr(obj)),
    ))
}

/// A string (its value is checked by the core, which knows the valid names).
pub(crate) fn choice<'a>(
    py: Python<'_>,
    option: &'static str,
    obj: &'a Bound<'_, PyAny>,
    valid: &str,
) -> PyResult<std::borrow::Cow<'a, str>> {
    match obj.cast::<PyString>() {
        Ok(s) => Ok(s.to_cow()?),
        Err(_) => Err(type_error(
            py,
            option,
            format!(
                "{option} must be a string, one of {valid}; got {}",
                repr(obj)
            ),
        )),
    }
}

/// `None` or a callable.
pub(crate) fn callback(
    py: Python<'_>,
    option: &'static str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<Py<PyAny>>> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(None),
        Some(o) if o.is_callable() => Ok(Some(o.clone().unbind())),
        Some(o) => Err(type_error(
            py,
            option,
            format!("{option} must be a callable or None; got {}", repr(o)),
        )),
    }
}

/// A keyword argument as given: `Given::ABSENT` as the signature's default, `Some(obj)` for
/// any object passed, `None` included.
pub(crate) struct Given<'py>(Option<Bound<'py, PyAny>>);

impl<'py> Given<'py> {
    pub(crate) const ABSENT: Given<'static> = Given(None);

    pub(crate) fn get(&self) -> Option<&Bound<'py, PyAny>> {
        self.0.as_ref()
    }

    /// The number given, or `default`; `None` and non-numbers are errors.
    pub(crate) fn number(
        &self,
        py: Python<'_>,
        option: &'static str,
        default: f64,
    ) -> PyResult<f64> {
        self.0
            .as_ref()
            .map_or(Ok(default), |o| number(py, option, o))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Given<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Given(Some(ob.to_owned())))
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Runs a binding's body; a Rust panic inside becomes `planecam.InternalError` (the last line
/// of defence: no input is meant to reach a panic).
pub(crate) fn guard<T>(
    py: Python<'_>,
    function: &str,
    body: impl FnOnce() -> PyResult<T>,
) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(result) => result,
        Err(payload) => {
            let message = format!(
                "internal error in planecam.{function}: {}; this is a bug, please report it \
                 with the input that caused it",
                panic_message(payload.as_ref())
            );
            let build = || -> PyResult<PyErr> {
                let class = INTERNAL.import(py, "planecam._errors", "InternalError")?;
                Ok(PyErr::from_value(class.call1((message.clone(),))?))
            };
            Err(build().unwrap_or_else(|e| e))
        }
    }
}

/// `f` without the GIL, a panic inside it becoming `planecam.InternalError`.
pub(crate) fn detached<T: Send>(
    py: Python<'_>,
    function: &str,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    guard(py, function, || Ok(py.detach(f)))
}

/// An [`Interrupt`] for Rust code running without the GIL: takes the GIL, runs Python's signal
/// handlers, and says stop when one raised (Ctrl-C: `KeyboardInterrupt`), keeping the error.
/// Only the main thread runs signal handlers, so only a call from it can be interrupted.
#[derive(Default)]
pub(crate) struct Signals {
    raised: Mutex<Option<PyErr>>,
}

impl Signals {
    /// Keeps an error to raise once the computation has stopped (a failing callback).
    pub(crate) fn keep(&self, e: PyErr) {
        if let Ok(mut slot) = self.raised.lock() {
            slot.get_or_insert(e);
        }
    }

    fn take(&self) -> Option<PyErr> {
        self.raised.lock().ok().and_then(|mut slot| slot.take())
    }
}

impl Interrupt for Signals {
    fn should_stop(&self) -> bool {
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                self.keep(e);
                true
            }
        })
    }
}

/// The Python result of a computation run with `signals`: the error a signal handler or a
/// callback raised if it was interrupted, else the core's error mapped as usual.
pub(crate) fn finish<T>(
    py: Python<'_>,
    signals: &Signals,
    result: planecam::Result<T>,
) -> PyResult<T> {
    match result {
        Ok(v) => Ok(v),
        Err(Error::Interrupted) => Err(signals
            .take()
            .unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted"))),
        Err(e) => Err(to_py_err(py, e)),
    }
}

/// The tolerances of the linear solver from their keyword arguments (ranges: the core's
/// `SolveOptions::check`).
pub(crate) fn solve_options(
    py: Python<'_>,
    degeneracy_tol: &Given<'_>,
    planarity_tol: &Given<'_>,
) -> PyResult<SolveOptions> {
    let opts = SolveOptions {
        degeneracy_tol: degeneracy_tol.number(
            py,
            "degeneracy_tol",
            planecam::DEFAULT_DEGENERACY_TOL,
        )?,
        planarity_tol: planarity_tol.number(
            py,
            "planarity_tol",
            planecam::DEFAULT_PLANARITY_TOL,
        )?,
    };
    // Checked here, before any work, for every binding (the calibration does not call it).
    opts.check().map_err(|e| to_py_err(py, e))?;
    Ok(opts)
}

/// `threads` as given: None (0: all cores) or 1 to `MAX_THREADS` (the batches' and the sequences' option).
pub(crate) fn read_threads(py: Python<'_>, threads: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let what = format!("None (all cores) or a whole number of threads in [1, {MAX_THREADS}]");
    whole(py, "threads", threads, 0, (1, MAX_THREADS as i128), &what)
}
