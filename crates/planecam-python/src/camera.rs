//! Bindings of the camera model (`planecam::camera`): projection and undistortion of points.

use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use planecam::camera::{Camera, Distortion, Intrinsics};
use planecam::Arg;
use pyo3::prelude::*;

use crate::convert::{
    read_array, read_distortion, read_image_points, read_object_points, ObjectArray,
};
use crate::errors::{shape_error, to_py_err};
use crate::options::guard;
use planecam::Error;

/// A (3, 3) array argument.
fn read_mat3(
    py: Python<'_>,
    arg: Arg,
    obj: &Bound<'_, PyAny>,
    expected: &'static str,
) -> PyResult<Matrix3<f64>> {
    let arr = read_array(py, arg, obj, expected)?;
    let a = arr.as_array();
    if a.shape() != [3, 3] {
        return Err(to_py_err(py, shape_error(arg, expected, a.shape())));
    }
    Ok(Matrix3::from_fn(|i, j| a[[i, j]]))
}

/// The camera of a calibration matrix K and optional distortion coefficients.
pub(crate) fn read_camera(
    py: Python<'_>,
    k: &Bound<'_, PyAny>,
    dist: Option<&Bound<'_, PyAny>>,
) -> PyResult<Camera> {
    let km = read_mat3(py, Arg::CameraMatrix, k, "a (3, 3) calibration matrix")?;
    let intrinsics = Intrinsics::from_k(&km).map_err(|e| to_py_err(py, e))?;
    let distortion = match dist {
        Some(d) if !d.is_none() => read_distortion(py, Arg::Dist, d)?,
        _ => Distortion::ZERO,
    };
    Ok(Camera {
        intrinsics,
        distortion,
    })
}

fn invalid(py: Python<'_>, arg: Arg, problem: String) -> PyErr {
    to_py_err(py, Error::InvalidValue { arg, problem })
}

/// How far from orthonormal a rotation may be (max |R^T R - I|): a rotation written with 9
/// significant digits passes, a scaled or sheared matrix does not.
const ROTATION_TOL: f64 = 1e-6;

/// R finite, orthonormal and of determinant +1 (not zeros, not 2 I, not a reflection).
fn check_rotation(py: Python<'_>, r: &Matrix3<f64>) -> PyResult<()> {
    if !r.iter().all(|x| x.is_finite()) {
        return Err(invalid(
            py,
            Arg::Rotation,
            "must be a finite rotation matrix; it holds NaN or inf".into(),
        ));
    }
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > ROTATION_TOL {
        return Err(invalid(
            py,
            Arg::Rotation,
            format!(
                "must be a rotation matrix (R^T R = I); it is off by {off:.3e} (more than \
                 {ROTATION_TOL:e}): pass an orthonormal R, e.g. from cv2.Rodrigues"
            ),
        ));
    }
    if r.determinant() <= 0.0 {
        return Err(invalid(
            py,
            Arg::Rotation,
            "must be a rotation matrix of determinant +1; it is a reflection (determinant -1)"
                .into(),
        ));
    }
    Ok(())
}

fn pixels<'py>(py: Python<'py>, points: &[nalgebra::Vector2<f64>]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((points.len(), 2), |(i, j)| points[i][j]).into_pyarray(py)
}

/// Pixels (N, 2) of object points seen by a camera at pose (R, t) (see planecam.project_points).
#[pyfunction]
#[pyo3(signature = (object_points, K, dist, R, t))]
#[allow(non_snake_case)]
fn project_points<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    K: &Bound<'py, PyAny>,
    dist: Option<&Bound<'py, PyAny>>,
    R: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(py, "project_points", || {
        let km = read_mat3(py, Arg::CameraMatrix, K, "a (3, 3) calibration matrix")?;
        if km[(2, 2)] != 1.0 {
            // cv2.projectPoints ignores K[2, 2]; scaling by it would give other pixels.
            return Err(invalid(
                py,
                Arg::CameraMatrix,
                format!(
                    "must have K[2, 2] = 1, as [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; got \
                     K[2, 2] = {} (divide K by it if that is meant)",
                    km[(2, 2)]
                ),
            ));
        }
        let camera = read_camera(py, K, dist)?;
        let rotation = read_mat3(py, Arg::Rotation, R, "a (3, 3) rotation matrix")?;
        check_rotation(py, &rotation)?;
        let tarr = read_array(py, Arg::Translation, t, "three numbers (tx, ty, tz)")?;
        let ta = tarr.as_array();
        if ta.len() != 3 {
            return Err(to_py_err(
                py,
                shape_error(Arg::Translation, "three numbers (tx, ty, tz)", ta.shape()),
            ));
        }
        let v: Vec<f64> = ta.iter().copied().collect();
        let translation = Vector3::new(v[0], v[1], v[2]);
        if !translation.iter().all(|x| x.is_finite()) {
            return Err(invalid(
                py,
                Arg::Translation,
                "must be three finite numbers (tx, ty, tz); it holds NaN or inf".into(),
            ));
        }
        let object: Vec<Vector3<f64>> = match read_object_points(py, object_points)? {
            ObjectArray::Plane(o) => o.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect(),
            ObjectArray::Space(o) => o,
        };
        let out = py
            .detach(|| planecam::camera::project_points(&camera, &rotation, &translation, &object))
            .map_err(|e| to_py_err(py, e))?;
        Ok(pixels(py, &out))
    })
}

/// Undistorted pixels (N, 2) of image points (see planecam.undistort_points).
#[pyfunction]
#[pyo3(signature = (image_points, K, dist))]
#[allow(non_snake_case)]
fn undistort_points<'py>(
    py: Python<'py>,
    image_points: &Bound<'py, PyAny>,
    K: &Bound<'py, PyAny>,
    dist: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(py, "undistort_points", || {
        let camera = read_camera(py, K, dist)?;
        let image = read_image_points(py, image_points)?;
        let out = py
            .detach(|| planecam::camera::undistort_points(&camera, &image))
            .map_err(|e| to_py_err(py, e))?;
        Ok(pixels(py, &out))
    })
}

/// Registers the camera-model functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(project_points, m)?)?;
    m.add_function(wrap_pyfunction!(undistort_points, m)?)?;
    Ok(())
}
