//! Bindings of the maximum-likelihood estimators (`planecam::estimate`): conversion only.

use nalgebra::Matrix3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use planecam::camera::Intrinsics;
use planecam::refine::PARAM_NAMES;
use planecam::{Arg, EstimateOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::options::{detached, flag, optional_number, whole, Given};
use crate::result::{camera_result_class, CameraView, HasCamera};
use crate::{
    fmt_vec, g, principal_point, read_array, read_image_points, read_object_points, shape_error,
    solve_options, to_py_err, ObjectPoints,
};

/// The result of `estimate` / `estimate_pose`: the maximum-likelihood intrinsics and pose
/// with their uncertainty. Immutable; array attributes are fresh copies.
#[pyclass(frozen, name = "Estimate", module = "planecam")]
pub struct PyEstimate {
    inner: planecam::Estimate,
}

impl HasCamera for PyEstimate {
    fn camera(&self) -> CameraView<'_> {
        let e = &self.inner;
        CameraView {
            intrinsics: &e.intrinsics,
            rotation: &e.rotation,
            translation: &e.translation,
            reprojection_rms: e.reprojection_rms,
            plane: e.plane.as_ref(),
        }
    }
}

camera_result_class!(PyEstimate, {
    /// Standard deviations by name: f, alpha (px, ratio), rx, ry, rz (rad, about the camera
    /// axes), tx, ty, tz (object units). 0 for fixed parameters, NaN where undetermined.
    #[getter]
    fn std<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in PARAM_NAMES.iter().zip(self.inner.std()) {
            d.set_item(*name, v)?;
        }
        Ok(d)
    }
    /// Covariance (8, 8) of (f, alpha, rx, ry, rz, tx, ty, tz), the order of `std`.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = &self.inner.covariance;
        Array2::from_shape_fn((8, 8), |(i, j)| c[(i, j)]).into_pyarray(py)
    }
    /// Accepted refinement steps.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// Whether the refinement met its convergence test.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged
    }
    /// How the refinement started: "linear", "fixed_alpha", "fallback" or "homography".
    #[getter]
    fn start(&self) -> &'static str {
        self.inner.start.name()
    }
    /// Things the caller should know (fallback start used, no noise estimate, ...).
    #[getter]
    fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.inner.warnings)
    }
    fn __repr__(&self) -> String {
        let e = &self.inner;
        let sd = e.std();
        format!(
            "Estimate(f={} ± {}, alpha={} ± {}, principal_point=({}, {}), rvec={}, t={}, \
             reprojection_error={}, iterations={}, start={:?}, warnings={})",
            g(e.intrinsics.f),
            g(sd[0]),
            g(e.intrinsics.alpha),
            g(sd[1]),
            g(e.intrinsics.cx),
            g(e.intrinsics.cy),
            fmt_vec(&e.rvec()),
            fmt_vec(&e.translation),
            g(e.reprojection_rms),
            e.iterations,
            e.start.name(),
            e.warnings.len(),
        )
    }
});

/// The refinement takes microseconds even for 4 points: always without the GIL, and a panic
/// becomes `planecam.InternalError`.
fn run<T: Send>(py: Python<'_>, _n: usize, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    detached(py, "estimate", f)
}

/// `max_iterations` as given (its upper bound: the core's `MAX_ITERATIONS`).
fn iterations(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let max = planecam::estimate::MAX_ITERATIONS;
    let what = format!("a whole number in [0, {max}]");
    whole(py, "max_iterations", obj, 100, (0, max as i128), &what)
}

/// Maximum-likelihood f, alpha, R, t from N >= 4 coplanar points (see planecam.estimate).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, principal_point=None, image_size=None, *, fix_alpha=None, refine=Given::ABSENT, sigma=None, max_iterations=None, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, principal_point=None, image_size=None, *, fix_alpha=None, refine=True, sigma=None, max_iterations=100, degeneracy_tol=1e-06, planarity_tol=0.0001)"
)]
fn estimate(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    refine: Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
) -> PyResult<PyEstimate> {
    let fix_alpha = optional_number(py, "fix_alpha", fix_alpha)?;
    let refine = flag(py, "refine", &refine, true)?;
    let sigma = optional_number(py, "sigma", sigma)?;
    let max_iterations = iterations(py, max_iterations)?;
    let solve = solve_options(py, &degeneracy_tol, &planarity_tol)?;
    let object = read_object_points(py, object_points)?;
    let image = read_image_points(py, image_points)?;
    let pp = self::principal_point(py, principal_point, image_size)?;
    let opts = EstimateOptions {
        fix_alpha,
        refine,
        sigma,
        max_iterations,
        solve,
    };
    let result = run(py, image.len(), || match &object {
        ObjectPoints::Plane(o) => planecam::estimate(o, &image, pp, &opts),
        ObjectPoints::Space(o) => planecam::estimate_3d(o, &image, pp, &opts),
    })?;
    result
        .map(|inner| PyEstimate { inner })
        .map_err(|e| to_py_err(py, e))
}

/// Pose with known intrinsics K from N >= 4 coplanar points (see planecam.estimate_pose).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, K, *, refine=Given::ABSENT, sigma=None, max_iterations=None, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, K, *, refine=True, sigma=None, max_iterations=100, planarity_tol=0.0001)"
)]
#[allow(non_snake_case)]
fn estimate_pose(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    refine: Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    planarity_tol: Given<'_>,
) -> PyResult<PyEstimate> {
    let refine = flag(py, "refine", &refine, true)?;
    let sigma = optional_number(py, "sigma", sigma)?;
    let max_iterations = iterations(py, max_iterations)?;
    let solve = solve_options(py, &Given::ABSENT, &planarity_tol)?;
    let object = read_object_points(py, object_points)?;
    let image = read_image_points(py, image_points)?;
    let karr = read_array(py, Arg::CameraMatrix, K, "a (3, 3) calibration matrix")?;
    let a = karr.as_array();
    if a.shape() != [3, 3] {
        return Err(to_py_err(
            py,
            shape_error(Arg::CameraMatrix, "a (3, 3) calibration matrix", a.shape()),
        ));
    }
    let km = Matrix3::from_fn(|i, j| a[[i, j]]);
    let intrinsics = Intrinsics::from_k(&km).map_err(|e| to_py_err(py, e))?;
    let opts = EstimateOptions {
        fix_alpha: None,
        refine,
        sigma,
        max_iterations,
        solve,
    };
    let result = run(py, image.len(), || match &object {
        ObjectPoints::Plane(o) => planecam::estimate_pose(o, &image, &intrinsics, &opts),
        ObjectPoints::Space(o) => planecam::estimate_pose_3d(o, &image, &intrinsics, &opts),
    })?;
    result
        .map(|inner| PyEstimate { inner })
        .map_err(|e| to_py_err(py, e))
}

/// Registers the estimator classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimate>()?;
    m.add_function(wrap_pyfunction!(estimate, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_pose, m)?)?;
    Ok(())
}
