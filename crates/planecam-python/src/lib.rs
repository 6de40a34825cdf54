//! Python bindings of the planecam core: array conversion, GIL release, error mapping.
//! No geometry here: every number is computed by the `planecam` crate.

// Python functions take their keyword arguments one by one, as Python callers see them.
#![allow(clippy::too_many_arguments)]

mod batch;
mod calibrate;
mod camera;
mod estimate;
mod experiment;
mod geometry;
mod options;
mod result;
mod robust;

use result::HasCamera;

use nalgebra::{Matrix3, Vector2, Vector3};
use numpy::ndarray::{Array1, Array2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLikeDyn,
    PyUntypedArray, PyUntypedArrayMethods,
};
use options::{guard, type_error, Given};
use planecam::interrupt::Never;
use planecam::{Arg, Degeneracy, Error, SolveOptions};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// Point counts from which a single solve releases the GIL: the 4-point closed form takes
/// about 0.2 us, less than releasing and taking back the GIL; the DLT of 8 points takes a few
/// microseconds.
pub(crate) const DETACH_MIN_POINTS: usize = 8;

/// Point counts from which the copy of an input array into Rust runs without the GIL.
const DETACH_MIN_COPY: usize = 4096;

// ---------------------------------------------------------------------------------------------
// Errors: the exception classes live in `planecam._errors` (pure Python, so they pickle and
// carry attributes); each core error becomes one of them, with its message and data.

static INVALID_INPUT: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static DEGENERATE: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static NO_REAL_SOLUTION: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn error_class<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
) -> PyResult<&'py Bound<'py, PyType>> {
    cell.import(py, "planecam._errors", name)
}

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
        Error::Degenerate(_) | Error::NoRealSolution { .. } | Error::Interrupted => None,
    }
}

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

pub(crate) fn shape_error(arg: Arg, expected: &'static str, shape: &[usize]) -> Error {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let got = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    Error::Shape { arg, expected, got }
}

// ---------------------------------------------------------------------------------------------
// Input conversion: any array-like of numbers, read as float64.

static AS_ARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static MASKED_ARRAY: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The most dimensions any array argument has ((B, N, 2) for batches): more is a shape error,
/// found before rust-numpy's views (which panic beyond 32 dimensions) see the array.
const MAX_NDIM: usize = 3;

/// Any array-like of real numbers as a float64 array. Refused with `InvalidTypeError`: what
/// numpy cannot convert, complex, boolean, object, string and other non-numeric dtypes, and
/// masked arrays (their mask would be ignored); with a shape error: more than [`MAX_NDIM`]
/// dimensions (`expected` describes the shape wanted).
pub(crate) fn read_array<'py>(
    py: Python<'py>,
    arg: Arg,
    obj: &Bound<'py, PyAny>,
    expected: &'static str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    let name = arg.name();
    let array = if obj.cast::<PyUntypedArray>().is_ok() {
        obj.clone()
    } else {
        let asarray = AS_ARRAY.import(py, "numpy", "asarray")?;
        match asarray.call1((obj,)) {
            Ok(a) => a,
            Err(e) if options::is_conversion_error(py, &e) => {
                return Err(type_error(
                    py,
                    name,
                    format!(
                        "{name} must be an array of numbers; could not convert it ({})",
                        e.value(py)
                    ),
                ))
            }
            Err(e) => return Err(e),
        }
    };
    let Ok(untyped) = array.cast::<PyUntypedArray>() else {
        return Err(type_error(
            py,
            name,
            format!("{name} must be an array of numbers"),
        ));
    };
    if !array.is_exact_instance_of::<PyUntypedArray>()
        && array.is_instance(MASKED_ARRAY.import(py, "numpy.ma", "MaskedArray")?)?
    {
        return Err(type_error(
            py,
            name,
            format!(
                "{name} is a masked array: planecam does not apply masks; pass the valid rows \
                 only (for example a[~a.mask.any(axis=1)].data)"
            ),
        ));
    }
    let dtype = untyped.dtype();
    let problem = match dtype.kind() {
        b'f' | b'i' | b'u' => None,
        b'c' => Some("holds complex numbers: pass real coordinates (a.real, if that is meant)"),
        b'b' => Some("holds booleans: pass numbers"),
        b'O' => Some(
            "holds Python objects that are not all real numbers (None, strings, complex \
             numbers, integers too large for a float, ...): pass numbers",
        ),
        b'U' | b'S' => Some("holds strings: pass numbers"),
        _ => Some("does not hold numbers"),
    };
    if let Some(problem) = problem {
        return Err(type_error(
            py,
            name,
            format!("{name} must be an array of numbers; it {problem} (dtype {dtype})"),
        ));
    }
    if untyped.ndim() > MAX_NDIM {
        return Err(to_py_err(py, shape_error(arg, expected, untyped.shape())));
    }
    array
        .extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>()
        .map_err(|err| {
            type_error(
                py,
                name,
                format!(
                    "{name} must be an array of numbers; could not convert it ({})",
                    err.value(py)
                ),
            )
        })
}

/// Object points read from Python (owned): 2-D plane coordinates or 3-D points.
pub(crate) enum ObjectArray {
    Plane(Vec<Vector2<f64>>),
    Space(Vec<Vector3<f64>>),
}

impl ObjectArray {
    /// The core's view of these points.
    pub(crate) fn points(&self) -> planecam::ObjectPoints<'_> {
        match self {
            ObjectArray::Plane(p) => planecam::ObjectPoints::Plane(p),
            ObjectArray::Space(p) => planecam::ObjectPoints::Space(p),
        }
    }
}

/// The rows of a 2-D array through `f`: straight from the buffer when it is C-contiguous (the
/// common case, and much cheaper than ndarray's generic row iterator), else row by row.
fn rows<T: Send>(
    py: Python<'_>,
    a: &numpy::ndarray::ArrayViewD<'_, f64>,
    f: impl Fn(&[f64]) -> T + Send + Sync,
) -> Vec<T> {
    if a.shape()[0] >= DETACH_MIN_COPY {
        py.detach(|| rows_of(a, f))
    } else {
        rows_of(a, f)
    }
}

fn rows_of<T>(a: &numpy::ndarray::ArrayViewD<'_, f64>, f: impl Fn(&[f64]) -> T) -> Vec<T> {
    let width = a.shape()[1];
    match a.as_slice() {
        Some(flat) if width > 0 => flat.chunks_exact(width).map(f).collect(),
        _ => a
            .outer_iter()
            .map(|r| f(&r.iter().copied().collect::<Vec<f64>>()))
            .collect(),
    }
}

pub(crate) fn read_object_points(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<ObjectArray> {
    const EXPECTED: &str =
        "an (N, 2) array of plane coordinates or an (N, 3) array of coplanar points";
    let arr = read_array(py, Arg::ObjectPoints, obj, EXPECTED)?;
    let a = arr.as_array();
    match a.shape() {
        [_, 2] => Ok(ObjectArray::Plane(rows(py, &a, |r| {
            Vector2::new(r[0], r[1])
        }))),
        [_, 3] => Ok(ObjectArray::Space(rows(py, &a, |r| {
            Vector3::new(r[0], r[1], r[2])
        }))),
        shape => Err(to_py_err(
            py,
            shape_error(Arg::ObjectPoints, EXPECTED, shape),
        )),
    }
}

pub(crate) fn read_image_points(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
) -> PyResult<Vec<Vector2<f64>>> {
    const EXPECTED: &str = "an (N, 2) array of pixels";
    let arr = read_array(py, Arg::ImagePoints, obj, EXPECTED)?;
    let a = arr.as_array();
    match a.shape() {
        [_, 2] => Ok(rows(py, &a, |r| Vector2::new(r[0], r[1]))),
        shape => Err(to_py_err(
            py,
            shape_error(Arg::ImagePoints, EXPECTED, shape),
        )),
    }
}

pub(crate) fn read_pair(
    py: Python<'_>,
    arg: Arg,
    obj: &Bound<'_, PyAny>,
    expected: &'static str,
) -> PyResult<Vector2<f64>> {
    // Fast path for the common `(cx, cy)` tuple of numbers: the same float64 values numpy's
    // conversion would give, without building an array (about 0.5 us). Anything else (lists,
    // arrays, strings, wrong lengths) takes the general path and its error messages.
    if let Ok((x, y)) = obj.extract::<(f64, f64)>() {
        return Ok(Vector2::new(x, y));
    }
    let arr = read_array(py, arg, obj, expected)?;
    let a = arr.as_array();
    match a.shape() {
        [2] => Ok(Vector2::new(a[[0]], a[[1]])),
        shape => Err(to_py_err(py, shape_error(arg, expected, shape))),
    }
}

pub(crate) fn principal_point(
    py: Python<'_>,
    pp: Option<&Bound<'_, PyAny>>,
    size: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vector2<f64>> {
    let invalid = |problem: &str| {
        to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::PrincipalPoint,
                problem: problem.into(),
            },
        )
    };
    match (pp, size) {
        (Some(pp), None) => read_pair(py, Arg::PrincipalPoint, pp, "a pair (cx, cy)"),
        (None, Some(size)) => {
            let wh = read_pair(py, Arg::ImageSize, size, "a pair (width, height)")?;
            planecam::camera::principal_point_from_image_size(wh.x, wh.y).map_err(|e| to_py_err(py, e))
        }
        (None, None) => Err(invalid(
            "is needed: pass principal_point=(cx, cy), or image_size=(width, height) for the image centre",
        )),
        (Some(_), Some(_)) => Err(invalid("and image_size were both given: pass only one of them")),
    }
}

// ---------------------------------------------------------------------------------------------
// Output conversion.

pub(crate) fn mat3<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]).into_pyarray(py)
}

pub(crate) fn vec3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

/// About six significant digits, in plain or exponent notation (like Python's `{:.6g}`).
pub(crate) fn g(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&a) {
        let digits = if a > 0.0 && a.is_finite() {
            (5 - a.log10().floor() as i32).clamp(0, 10)
        } else {
            0
        };
        let s = format!("{x:.*}", digits as usize);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

pub(crate) fn fmt_vec(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", g(v.x), g(v.y), g(v.z))
}

/// The result of `solve_p4p`: intrinsics, pose (world to camera, X_cam = R X + t), the
/// homography used and the fit quality. Immutable; array attributes are fresh copies.
#[pyclass(frozen, name = "Solution", module = "planecam")]
struct PySolution {
    inner: planecam::Solution,
}

impl result::HasCamera for PySolution {
    fn camera(&self) -> result::CameraView<'_> {
        let s = &self.inner;
        result::CameraView {
            intrinsics: &s.intrinsics,
            rotation: &s.rotation,
            translation: &s.translation,
            reprojection_rms: s.reprojection_rms,
            plane: s.plane.as_ref(),
        }
    }
}

result::camera_result_class!(PySolution, {
    /// The homography used, plane (x, y, 1) to pixels, unit Frobenius norm.
    #[getter(H)]
    fn h<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat3(py, &self.inner.homography)
    }
    /// The conditioning kappa of the paper's 2x2 system (eq. 10/11), in [0, 1]: 0 means the
    /// plane is parallel to a camera axis; relative errors in f grow like 1 / kappa.
    #[getter]
    fn conditioning(&self) -> f64 {
        self.inner.conditioning
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Solution(f={}, alpha={}, fx={}, fy={}, principal_point=({}, {}), \
             rvec={}, t={}, reprojection_error={}, conditioning={})",
            g(s.intrinsics.f),
            g(s.intrinsics.alpha),
            g(s.intrinsics.fx()),
            g(s.intrinsics.fy()),
            g(s.intrinsics.cx),
            g(s.intrinsics.cy),
            fmt_vec(&s.rvec()),
            fmt_vec(&s.translation),
            g(s.reprojection_rms),
            g(s.conditioning),
        )
    }
});

/// Focal length, aspect ratio and pose from N >= 4 coplanar points (Hu, Lei & Wu 2001).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, principal_point=None, image_size=None, *, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, principal_point=None, image_size=None, *, degeneracy_tol=1e-06, planarity_tol=0.0001)"
)]
fn solve_p4p(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
) -> PyResult<PySolution> {
    guard(py, "solve_p4p", || {
        let opts = solve_options(py, &degeneracy_tol, &planarity_tol)?;
        let object = read_object_points(py, object_points)?;
        let image = read_image_points(py, image_points)?;
        let pp = self::principal_point(py, principal_point, image_size)?;
        let run = || planecam::solve_p4p(object.points(), &image, pp, &opts, &Never);
        let result = if image.len() >= DETACH_MIN_POINTS {
            py.detach(run)
        } else {
            run()
        };
        result
            .map(|inner| PySolution { inner })
            .map_err(|e| to_py_err(py, e))
    })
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

/// The homography H (3, 3) taking plane points (x, y, 1) to pixels: exact for 4 points,
/// normalized DLT for more. Unit Frobenius norm, sign not fixed.
#[pyfunction]
fn homography<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(py, "homography", || {
        let object = match read_object_points(py, object_points)? {
            ObjectArray::Plane(o) => o,
            ObjectArray::Space(_) => {
                return Err(to_py_err(
                    py,
                    Error::Shape {
                        arg: Arg::ObjectPoints,
                        expected: "an (N, 2) array of plane coordinates",
                        got: "(N, 3)".into(),
                    },
                ))
            }
        };
        let image = read_image_points(py, image_points)?;
        let run = || planecam::find_homography(&object, &image);
        let result = if image.len() >= DETACH_MIN_POINTS {
            py.detach(run)
        } else {
            run()
        };
        result.map(|h| mat3(py, &h)).map_err(|e| to_py_err(py, e))
    })
}

#[pymodule]
fn _planecam(m: &Bound<'_, PyModule>) -> PyResult<()> {
    estimate::register(m)?;
    camera::register(m)?;
    m.add_class::<PySolution>()?;
    m.add_function(wrap_pyfunction!(solve_p4p, m)?)?;
    m.add_function(wrap_pyfunction!(homography, m)?)?;
    experiment::register(m)?;
    geometry::register(m)?;
    batch::register(m)?;
    robust::register(m)?;
    calibrate::register(m)?;
    m.add("DEFAULT_DEGENERACY_TOL", planecam::DEFAULT_DEGENERACY_TOL)?;
    m.add("DEFAULT_PLANARITY_TOL", planecam::DEFAULT_PLANARITY_TOL)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
