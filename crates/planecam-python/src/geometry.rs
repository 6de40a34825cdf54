//! Bindings of the core's geometry that the page (`planecam ui`) needs: the rotation of an
//! axis-angle vector (`planecam::rotation`) and the radius where the lens distortion folds over
//! (`planecam::camera::Distortion::monotonic_radius`). Conversion only.

use nalgebra::Vector3;
use numpy::PyArray2;
use planecam::camera::Distortion;
use pyo3::prelude::*;

use crate::convert::mat3;

/// The rotation matrix (3, 3) of an axis-angle vector (Rodrigues' formula).
#[pyfunction]
fn rvec_to_rotation<'py>(py: Python<'py>, rvec: [f64; 3]) -> Bound<'py, PyArray2<f64>> {
    mat3(
        py,
        &planecam::rotation::rvec_to_rotation(&Vector3::from(rvec)),
    )
}

/// The largest undistorted normalized radius up to which the radial distortion (k1, k2, p1, p2,
/// k3) is one-to-one, searched up to `limit` (`limit` itself if it is one-to-one all the way).
#[pyfunction]
fn monotonic_radius(dist: [f64; 5], limit: f64) -> f64 {
    Distortion::from_array(dist).monotonic_radius(limit)
}

/// Registers the geometry helpers.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rvec_to_rotation, m)?)?;
    m.add_function(wrap_pyfunction!(monotonic_radius, m)?)?;
    Ok(())
}
