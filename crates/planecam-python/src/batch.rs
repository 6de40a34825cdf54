//! `_solve_p4p_batch`: array conversion around `planecam::batch` (the loop, the threads and
//! the status codes live in the core). `planecam.solve_p4p_batch` (python/planecam/_batch.py)
//! wraps the arrays returned here in a `BatchResult`.

use numpy::ndarray::ArrayViewD;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use planecam::batch::{Outputs, PerProblem, Problems};
use planecam::{Arg, Error};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::read_array;
use crate::errors::{shape_error, to_py_err};
use crate::options::solve_options;
use crate::options::{finish, guard, Given, Signals};

/// A copy of the array's numbers in C order (for input that is not contiguous float64).
fn numbers(a: &ArrayViewD<'_, f64>) -> Vec<f64> {
    a.iter().copied().collect()
}

/// B from one argument's leading axis, checked against the B seen so far.
fn batch_size(py: Python<'_>, arg: Arg, b: usize, seen: &mut Option<(usize, Arg)>) -> PyResult<()> {
    match *seen {
        Some((other, other_arg)) if other != b => Err(to_py_err(
            py,
            Error::InvalidValue {
                arg,
                problem: format!("has {b} problems but {other_arg} has {other}"),
            },
        )),
        _ => {
            *seen = Some((b, arg));
            Ok(())
        }
    }
}

/// Solves B problems: returns (f, alpha, R, t, reprojection_error, conditioning, status) as
/// arrays (B,), (B,), (B, 3, 3), (B, 3), (B,), (B,) float64 and (B,) int8.
#[pyfunction]
#[pyo3(signature = (object_points, image_points, principal_point, *, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, principal_point, *, degeneracy_tol=1e-06, planarity_tol=0.0001)"
)]
fn _solve_p4p_batch<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    principal_point: &Bound<'py, PyAny>,
    degeneracy_tol: Given<'py>,
    planarity_tol: Given<'py>,
) -> PyResult<Bound<'py, PyTuple>> {
    guard(py, "solve_p4p_batch", || {
        batch(
            py,
            object_points,
            image_points,
            principal_point,
            &degeneracy_tol,
            &planarity_tol,
        )
    })
}

fn batch<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    principal_point: &Bound<'py, PyAny>,
    degeneracy_tol: &Given<'py>,
    planarity_tol: &Given<'py>,
) -> PyResult<Bound<'py, PyTuple>> {
    let opts = solve_options(py, degeneracy_tol, planarity_tol)?;
    const IMAGE: &str = "a (B, N, 2) array of pixels";
    const OBJECT: &str = "an (N, 2|3) array shared by all problems or a (B, N, 2|3) array";
    const PP: &str = "a pair (cx, cy) or a (B, 2) array";
    let image_arr = read_array(py, Arg::ImagePoints, image_points, IMAGE)?;
    let object_arr = read_array(py, Arg::ObjectPoints, object_points, OBJECT)?;
    let pp_arr = read_array(py, Arg::PrincipalPoint, principal_point, PP)?;
    let (image, object, pp) = (
        image_arr.as_array(),
        object_arr.as_array(),
        pp_arr.as_array(),
    );

    let mut seen = None;
    let (b, n) = match image.shape() {
        [b, n, 2] => (*b, *n),
        shape => return Err(to_py_err(py, shape_error(Arg::ImagePoints, IMAGE, shape))),
    };
    batch_size(py, Arg::ImagePoints, b, &mut seen)?;
    let (object_shared, object_n, dim) = match object.shape() {
        [n, d @ (2 | 3)] => (true, *n, *d),
        [ob, n, d @ (2 | 3)] => {
            batch_size(py, Arg::ObjectPoints, *ob, &mut seen)?;
            (false, *n, *d)
        }
        shape => return Err(to_py_err(py, shape_error(Arg::ObjectPoints, OBJECT, shape))),
    };
    if object_n != n {
        return Err(to_py_err(
            py,
            Error::LengthMismatch {
                object: object_n,
                image: n,
            },
        ));
    }
    let pp_shared = match pp.shape() {
        [2] => true,
        [pb, 2] => {
            batch_size(py, Arg::PrincipalPoint, *pb, &mut seen)?;
            false
        }
        shape => return Err(to_py_err(py, shape_error(Arg::PrincipalPoint, PP, shape))),
    };

    // Contiguous float64 input is read in place; anything else is copied once, here.
    let (image_copy, object_copy, pp_copy);
    let image_s = match image.as_slice() {
        Some(s) => s,
        None => {
            image_copy = numbers(&image);
            &image_copy
        }
    };
    let object_s = match object.as_slice() {
        Some(s) => s,
        None => {
            object_copy = numbers(&object);
            &object_copy
        }
    };
    let pp_s = match pp.as_slice() {
        Some(s) => s,
        None => {
            pp_copy = numbers(&pp);
            &pp_copy
        }
    };
    let per = |shared: bool, s| {
        if shared {
            PerProblem::Shared(s)
        } else {
            PerProblem::Each(s)
        }
    };
    let problems = Problems {
        count: b,
        points: n,
        object: per(object_shared, object_s),
        object_dim: dim,
        image: image_s,
        principal_point: per(pp_shared, pp_s),
    };

    let f = PyArray1::<f64>::zeros(py, b, false);
    let alpha = PyArray1::<f64>::zeros(py, b, false);
    let rotation = PyArray3::<f64>::zeros(py, [b, 3, 3], false);
    let translation = PyArray2::<f64>::zeros(py, [b, 3], false);
    let reprojection_error = PyArray1::<f64>::zeros(py, b, false);
    let conditioning = PyArray1::<f64>::zeros(py, b, false);
    let status = PyArray1::<i8>::zeros(py, b, false);
    {
        let (mut fw, mut aw, mut rw, mut tw, mut ew, mut cw, mut sw) = (
            f.readwrite(),
            alpha.readwrite(),
            rotation.readwrite(),
            translation.readwrite(),
            reprojection_error.readwrite(),
            conditioning.readwrite(),
            status.readwrite(),
        );
        // Fresh arrays are contiguous, so as_slice_mut cannot fail.
        let contiguous = "fresh arrays are contiguous";
        let out = Outputs {
            f: fw.as_slice_mut().expect(contiguous),
            alpha: aw.as_slice_mut().expect(contiguous),
            rotation: rw.as_slice_mut().expect(contiguous),
            translation: tw.as_slice_mut().expect(contiguous),
            reprojection_error: ew.as_slice_mut().expect(contiguous),
            conditioning: cw.as_slice_mut().expect(contiguous),
            status: sw.as_slice_mut().expect(contiguous),
        };
        // Ctrl-C is honoured between chunks of 1024 problems (planecam::interrupt).
        let signals = Signals::default();
        let result = py.detach(|| planecam::batch::solve_batch(&problems, &opts, out, &signals));
        finish(py, &signals, result)?;
    }
    PyTuple::new(
        py,
        [
            f.into_any(),
            alpha.into_any(),
            rotation.into_any(),
            translation.into_any(),
            reprojection_error.into_any(),
            conditioning.into_any(),
            status.into_any(),
        ],
    )
}

/// Registers this module's functions (and constants) in `_planecam`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_solve_p4p_batch, m)?)
}
