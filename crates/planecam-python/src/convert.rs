//! Conversion between Python and the core: array-likes read as float64 (`read_array`), object
//! and image points, pairs, the principal point, and the output arrays and number formats.
//! Conversion only: no geometry.

use nalgebra::{Matrix3, Vector2, Vector3};
use numpy::ndarray::{Array1, Array2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLikeDyn,
    PyUntypedArray, PyUntypedArrayMethods,
};
use planecam::camera::Distortion;
use planecam::{Arg, Error};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

use crate::errors::{shape_error, to_py_err};
use crate::options::{self, type_error};

/// Point counts from which a single solve releases the GIL: the 4-point closed form takes
/// about 0.2 us, less than releasing and taking back the GIL; the DLT of 8 points takes a few
/// microseconds.
pub(crate) const DETACH_MIN_POINTS: usize = 8;

/// Point counts from which the copy of an input array into Rust runs without the GIL.
const DETACH_MIN_COPY: usize = 4096;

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

/// Five distortion coefficients (k1, k2, p1, p2, k3) from an array-like.
pub(crate) fn read_distortion(
    py: Python<'_>,
    arg: Arg,
    obj: &Bound<'_, PyAny>,
) -> PyResult<Distortion> {
    let arr = read_array(py, arg, obj, "five numbers (k1, k2, p1, p2, k3)")?;
    let a = arr.as_array();
    let values: Vec<f64> = a.iter().copied().collect();
    match <[f64; 5]>::try_from(values.as_slice()) {
        Ok(k) if a.ndim() <= 2 && k.iter().all(|v| v.is_finite()) => Ok(Distortion::from_array(k)),
        Ok(k) if a.ndim() <= 2 => Err(to_py_err(
            py,
            Error::InvalidValue {
                arg,
                problem: format!("must be five finite numbers (k1, k2, p1, p2, k3); got {k:?}"),
            },
        )),
        _ => Err(to_py_err(
            py,
            Error::InvalidValue {
                arg,
                problem: format!(
                    "must be five numbers (k1, k2, p1, p2, k3, OpenCV's order); got {} number(s) in shape {:?}",
                    values.len(),
                    a.shape()
                ),
            },
        )),
    }
}
