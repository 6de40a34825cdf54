//! Reading `estimate`'s `lines=`, `circles=` and `off_plane=` (conversion only): lists of
//! `(segment, pixels)` and `(centre, radius, pixels)` and one `(X, pixels)` pair into the
//! core's [`planecam::Elements`]. Every error names the element ("lines[3]: ..."); the values
//! themselves (counts, zero length, radius, NaN) are checked by the core.

use nalgebra::{Vector2, Vector3};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use planecam::{Arg, Circle, Elements, Error, Line};

use crate::errors::to_py_err;

static AS_ARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

fn element_error(py: Python<'_>, arg: Arg, index: usize, problem: String) -> PyErr {
    to_py_err(
        py,
        Error::InvalidElement {
            arg,
            index,
            problem,
        },
    )
}

/// One part of an element as a float64 array of one of the `shapes` (`None` for "any number
/// of rows" in the first place); `what` names the part in the error.
fn array(
    py: Python<'_>,
    (arg, index): (Arg, usize),
    obj: &Bound<'_, PyAny>,
    what: &str,
    expected: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    // A C-ordered float64 array (what the readers and simulators produce) is copied as it is:
    // numpy.asarray would parse its dtype string and make a new array object first. Only C
    // order: rust-numpy's to_vec also copies Fortran-ordered arrays, in memory order.
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            if let Ok(flat) = a.to_vec() {
                return Ok((a.shape().to_vec(), flat));
            }
        }
    }
    let asarray = AS_ARRAY.import(py, "numpy", "asarray")?;
    let fail = |detail: String| element_error(py, arg, index, format!("{what} {detail}"));
    let a = asarray
        .call1((obj, "float64"))
        .map_err(|e| fail(format!("must be {expected} of numbers ({})", e.value(py))))?;
    let a = a
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| fail(format!("must be {expected} of numbers")))?;
    let view: PyReadonlyArrayDyn<'_, f64> = a.readonly();
    let v = view.as_array();
    Ok((v.shape().to_vec(), v.iter().copied().collect()))
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Pixels: an (M, 2) array.
fn pixels(py: Python<'_>, at: (Arg, usize), obj: &Bound<'_, PyAny>) -> PyResult<Vec<Vector2<f64>>> {
    let (shape, flat) = array(py, at, obj, "pixels", "an (M, 2) array")?;
    match shape.as_slice() {
        [_, 2] => Ok(flat
            .chunks_exact(2)
            .map(|r| Vector2::new(r[0], r[1]))
            .collect()),
        [0] => Ok(Vec::new()),
        s => Err(element_error(
            py,
            at.0,
            at.1,
            format!(
                "pixels must be an (M, 2) array; got shape {}",
                shape_text(s)
            ),
        )),
    }
}

/// The items of a list argument (`None`: none).
fn items<'py>(
    py: Python<'py>,
    arg: Arg,
    obj: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    let fail = || {
        to_py_err(
            py,
            Error::InvalidValue {
                arg,
                problem: "must be a list of tuples".into(),
            },
        )
    };
    obj.try_iter()
        .map_err(|_| fail())?
        .collect::<PyResult<Vec<_>>>()
}

/// The parts of one element: a tuple of `n`.
fn parts<'py>(
    py: Python<'py>,
    (arg, index): (Arg, usize),
    obj: &Bound<'py, PyAny>,
    n: usize,
    form: &str,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let fail = || element_error(py, arg, index, format!("must be a tuple {form}"));
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(fail());
    }
    let p: Vec<_> = obj
        .try_iter()
        .map_err(|_| fail())?
        .collect::<PyResult<_>>()
        .map_err(|_| fail())?;
    if p.len() == n {
        Ok(p)
    } else {
        Err(fail())
    }
}

/// `lines`, `circles` and `off_plane` as the core's elements.
pub(crate) fn read_elements(
    py: Python<'_>,
    lines: Option<&Bound<'_, PyAny>>,
    circles: Option<&Bound<'_, PyAny>>,
    off_plane: Option<&Bound<'_, PyAny>>,
) -> PyResult<Elements> {
    let mut el = Elements::default();
    for (index, item) in items(py, Arg::Lines, lines)?.iter().enumerate() {
        let at = (Arg::Lines, index);
        let p = parts(py, at, item, 2, "(segment, pixels)")?;
        let (shape, flat) = array(py, at, &p[0], "segment", "a (2, 2) or (2, 3) array")?;
        let (a, b) = match shape.as_slice() {
            [2, 2] => (Vector3::new(flat[0], flat[1], 0.0), Vector3::new(flat[2], flat[3], 0.0)),
            [2, 3] => (Vector3::new(flat[0], flat[1], flat[2]), Vector3::new(flat[3], flat[4], flat[5])),
            s => {
                return Err(element_error(
                    py,
                    Arg::Lines,
                    index,
                    format!(
                        "segment must be a (2, 2) array (two plane points) or (2, 3) (two 3-D points); got shape {}",
                        shape_text(s)
                    ),
                ))
            }
        };
        el.lines.push(Line {
            a,
            b,
            pixels: pixels(py, at, &p[1])?,
        });
    }
    for (index, item) in items(py, Arg::Circles, circles)?.iter().enumerate() {
        let at = (Arg::Circles, index);
        let p = parts(py, at, item, 3, "(centre, radius, pixels)")?;
        let (shape, flat) = array(py, at, &p[0], "centre", "a pair (x, y)")?;
        if shape != [2] {
            return Err(element_error(
                py,
                Arg::Circles,
                index,
                format!(
                    "centre must be a pair (x, y); got shape {}",
                    shape_text(&shape)
                ),
            ));
        }
        let radius: f64 = p[1].extract().map_err(|_| {
            element_error(py, Arg::Circles, index, "radius must be a number".into())
        })?;
        el.circles.push(Circle {
            centre: Vector2::new(flat[0], flat[1]),
            radius,
            pixels: pixels(py, at, &p[2])?,
        });
    }
    if let Some(obj) = off_plane.filter(|o| !o.is_none()) {
        let at = (Arg::OffPlane, 0);
        let fail = || {
            to_py_err(
                py,
                Error::InvalidValue {
                    arg: Arg::OffPlane,
                    problem: "must be a pair (X, pixels): X a (K, 3) array of points off the plane, pixels (K, 2)".into(),
                },
            )
        };
        let p: Vec<_> = obj
            .try_iter()
            .map_err(|_| fail())?
            .collect::<PyResult<_>>()
            .map_err(|_| fail())?;
        if p.len() != 2 {
            return Err(fail());
        }
        let (shape, flat) = array(py, at, &p[0], "X", "a (K, 3) array")?;
        el.off_plane = match shape.as_slice() {
            [_, 3] => flat
                .chunks_exact(3)
                .map(|r| Vector3::new(r[0], r[1], r[2]))
                .collect(),
            [0] => Vec::new(),
            _ => return Err(fail()),
        };
        el.off_plane_image = pixels(py, at, &p[1])?;
    }
    Ok(el)
}
