//! Binding of the robust estimator (`planecam::robust`): conversion only.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use planecam::estimate::{default_focal_prior, PARAM_NAMES};
use planecam::robust::{
    DEFAULT_ALPHA_RANGE, DEFAULT_CONFIDENCE, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_INLIERS,
    DEFAULT_THRESHOLD,
};
use planecam::{Arg, Error, EstimateOptions, RobustOptions, SolveOptions};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::result::{camera_result_class, CameraView, HasCamera};
use crate::{
    fmt_vec, g, read_array, read_image_points, read_object_points, shape_error, to_py_err,
    ObjectPoints,
};

static NO_MODEL: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The core error as a Python exception; "no model found" becomes `NoModelError` (a subclass
/// of `InvalidInputError`) carrying the counts.
fn robust_err(py: Python<'_>, e: Error) -> PyErr {
    let Error::NoModelFound {
        iterations,
        best_inliers,
        min_inliers,
        rejections,
        ..
    } = &e
    else {
        return to_py_err(py, e);
    };
    let build = || -> PyResult<PyErr> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("argument", Arg::ImagePoints.name())?;
        kwargs.set_item("iterations", *iterations)?;
        kwargs.set_item("best_inliers", *best_inliers)?;
        kwargs.set_item("min_inliers", *min_inliers)?;
        kwargs.set_item("rejections", rejections_dict(py, rejections)?)?;
        let class = NO_MODEL.import(py, "planecam._errors", "NoModelError")?;
        Ok(PyErr::from_value(
            class.call((e.to_string(),), Some(&kwargs))?,
        ))
    };
    build().unwrap_or_else(|err| err)
}

fn rejections_dict<'py>(py: Python<'py>, r: &planecam::Rejections) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, n) in r.named() {
        d.set_item(name, n)?;
    }
    Ok(d)
}

/// The result of `estimate_robust`: the maximum-likelihood estimate on the inliers, the
/// inliers, and what the sampling did. Immutable; array attributes are fresh copies.
#[pyclass(frozen, name = "RobustEstimate", module = "planecam")]
pub struct PyRobustEstimate {
    inner: planecam::RobustEstimate,
}

impl HasCamera for PyRobustEstimate {
    fn camera(&self) -> CameraView<'_> {
        let e = &self.inner.estimate;
        CameraView {
            intrinsics: &e.intrinsics,
            rotation: &e.rotation,
            translation: &e.translation,
            reprojection_rms: e.reprojection_rms,
            plane: e.plane.as_ref(),
        }
    }
}

camera_result_class!(PyRobustEstimate, {
    /// Distortion coefficients (k1, k2, p1, p2, k3) of the final estimate, OpenCV's order.
    #[getter]
    fn dist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.inner.estimate.distortion.to_array()).into_pyarray(py)
    }
    /// How each intrinsic was treated in the final estimate (see `Estimate.modes`).
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::estimate::modes_dict(py, &self.inner.estimate.modes)
    }
    /// The pixel noise behind the covariance (see `Estimate.pixel_sigma`).
    #[getter]
    fn pixel_sigma(&self) -> f64 {
        self.inner.estimate.pixel_sigma
    }
    /// Standard deviations by name, as `Estimate.std` (f, alpha, cx, cy, k1, k2, p1, p2, k3,
    /// rx, ry, rz, tx, ty, tz), from the inliers.
    #[getter]
    fn std<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in PARAM_NAMES.iter().zip(self.inner.estimate.std()) {
            d.set_item(*name, v)?;
        }
        Ok(d)
    }
    /// Covariance (15, 15) in the order of `std`, from the inliers.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = &self.inner.estimate.covariance;
        Array2::from_shape_fn((15, 15), |(i, j)| c[(i, j)]).into_pyarray(py)
    }
    /// Per input point: True for the inliers the final estimate used.
    #[getter]
    fn inliers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_vec(self.inner.inliers.clone()).into_pyarray(py)
    }
    /// The number of inliers.
    #[getter]
    fn n_inliers(&self) -> usize {
        self.inner.n_inliers
    }
    /// Samples drawn.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// Samples refused before scoring, by cause ("collinear", "behind_camera",
    /// "degenerate", "no_real_solution", "f_range", "alpha_range"), and "scored".
    #[getter]
    fn rejections<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        rejections_dict(py, &self.inner.rejections)
    }
    /// Local optimizations run (one per so-far-the-best hypothesis).
    #[getter]
    fn local_optimizations(&self) -> usize {
        self.inner.local_optimizations
    }
    /// The plausible focal range used by the sample tests, pixels.
    #[getter]
    fn f_range(&self) -> (f64, f64) {
        self.inner.f_range
    }
    /// Levenberg-Marquardt steps of the final estimate.
    #[getter]
    fn refine_iterations(&self) -> usize {
        self.inner.estimate.iterations
    }
    /// Whether the final refinement met its convergence test.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.estimate.converged
    }
    /// How the final refinement started ("linear", "fixed_alpha", "fallback").
    #[getter]
    fn start(&self) -> &'static str {
        self.inner.estimate.start.name()
    }
    /// Things the caller should know about the final estimate.
    #[getter]
    fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.inner.estimate.warnings)
    }
    fn __repr__(&self) -> String {
        let r = &self.inner;
        let e = &r.estimate;
        let sd = e.std();
        format!(
            "RobustEstimate(f={} ± {}, alpha={} ± {}, principal_point=({}, {}), rvec={}, t={}, \
             reprojection_error={}, n_inliers={} of {}, iterations={})",
            g(e.intrinsics.f),
            g(sd[0]),
            g(e.intrinsics.alpha),
            g(sd[1]),
            g(e.intrinsics.cx),
            g(e.intrinsics.cy),
            fmt_vec(&e.rvec()),
            fmt_vec(&e.translation),
            g(e.reprojection_rms),
            r.n_inliers,
            r.inliers.len(),
            r.iterations,
        )
    }
});

fn read_scores(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arr = read_array(py, Arg::Scores, obj)?;
    let a = arr.as_array();
    match a.shape() {
        [_] => Ok(a.iter().copied().collect()),
        shape => Err(to_py_err(
            py,
            shape_error(Arg::Scores, "an (N,) array of per-point scores", shape),
        )),
    }
}

fn read_seed(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    obj.extract::<u64>().map_err(|_| {
        to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::Seed,
                problem: format!(
                    "must be an integer from 0 to 2**64 - 1; got {}",
                    obj.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ),
            },
        )
    })
}

/// f, alpha, R, t from N >= 4 coplanar correspondences with outliers (see
/// planecam.estimate_robust).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, principal_point=None, image_size=None, *, threshold=DEFAULT_THRESHOLD, confidence=DEFAULT_CONFIDENCE, max_iterations=DEFAULT_MAX_ITERATIONS, seed=None, scores=None, fix_alpha=None, f_range=None, alpha_range=DEFAULT_ALPHA_RANGE, min_inliers=DEFAULT_MIN_INLIERS, local_optimization=true, sigma=None, refine_iterations=100, degeneracy_tol=planecam::DEFAULT_DEGENERACY_TOL, planarity_tol=planecam::DEFAULT_PLANARITY_TOL))]
fn estimate_robust(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    threshold: f64,
    confidence: f64,
    max_iterations: usize,
    seed: Option<&Bound<'_, PyAny>>,
    scores: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<f64>,
    f_range: Option<(f64, f64)>,
    alpha_range: (f64, f64),
    min_inliers: usize,
    local_optimization: bool,
    sigma: Option<f64>,
    refine_iterations: usize,
    degeneracy_tol: f64,
    planarity_tol: f64,
) -> PyResult<PyRobustEstimate> {
    let object = read_object_points(py, object_points)?;
    let image = read_image_points(py, image_points)?;
    // The principal point as in `estimate`: known if given, else under a prior at the centre.
    let (pp, pp_sigma, size) =
        crate::estimate::principal_point_setup(py, principal_point, image_size, None)?;
    let scores = scores.map(|s| read_scores(py, s)).transpose()?;
    let seed = seed.map(|s| read_seed(py, s)).transpose()?.unwrap_or(0);
    let opts = RobustOptions {
        threshold,
        confidence,
        max_iterations,
        seed,
        f_range,
        alpha_range,
        min_inliers,
        local_optimization,
        estimate: EstimateOptions {
            fix_alpha,
            refine: true,
            sigma,
            max_iterations: refine_iterations,
            solve: SolveOptions {
                degeneracy_tol,
                planarity_tol,
            },
            principal_point_sigma: pp_sigma,
            image_size: size,
            focal_prior: size.map(|(w, h)| default_focal_prior(w, h)),
            distortion: planecam::estimate::DEFAULT_DISTORTION_MODEL,
            ..EstimateOptions::default()
        },
    };
    let scores = scores.as_deref();
    let result = py.detach(|| match &object {
        ObjectPoints::Plane(o) => planecam::estimate_robust(o, &image, pp, scores, &opts),
        ObjectPoints::Space(o) => planecam::estimate_robust_3d(o, &image, pp, scores, &opts),
    });
    result
        .map(|inner| PyRobustEstimate { inner })
        .map_err(|e| robust_err(py, e))
}

/// Registers the robust estimator.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobustEstimate>()?;
    m.add_function(wrap_pyfunction!(estimate_robust, m)?)?;
    Ok(())
}
