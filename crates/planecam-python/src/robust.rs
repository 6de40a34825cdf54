//! Binding of the robust estimator (`planecam::robust`): conversion only.

use nalgebra::Vector2;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use planecam::batch::Frame;
use planecam::robust::{
    DEFAULT_ALPHA_RANGE, DEFAULT_CONFIDENCE, DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_INLIERS,
    DEFAULT_THRESHOLD,
};
use planecam::{Arg, Error, EstimateOptions, RobustOptions};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::convert::{fmt_vec, g, read_array, read_pair};
use crate::errors::{shape_error, to_py_err};
use crate::estimate::read_frame;
use crate::options::solve_options;
use crate::options::{detached, finish, flag, optional_number, whole, Given, Signals};
use crate::result::{estimate_result_class, estimate_view, CameraView, HasCamera, HasEstimate};

/// The most samples `estimate_robust` may draw (`max_iterations`): about 10 s of sampling.
pub const MAX_SAMPLES: usize = 10_000_000;

static NO_MODEL: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The core error as a Python exception; "no model found" becomes `NoModelError` (a subclass
/// of `InvalidInputError`) carrying the counts.
pub(crate) fn robust_err(py: Python<'_>, e: Error) -> PyErr {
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
    pub(crate) inner: planecam::RobustEstimate,
}

impl HasEstimate for PyRobustEstimate {
    fn estimate(&self) -> &planecam::Estimate {
        &self.inner.estimate
    }
}

impl HasCamera for PyRobustEstimate {
    fn camera(&self) -> CameraView<'_> {
        estimate_view(&self.inner.estimate)
    }
}

estimate_result_class!(PyRobustEstimate, {
    /// Per input point (with lines or circles: per plane point): True for the inliers the
    /// final estimate used.
    #[getter]
    fn inliers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_vec(self.inner.inliers.clone()).into_pyarray(py)
    }
    /// Per line given (empty without lines): True for the lines the final estimate used.
    #[getter]
    fn inlier_lines<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_vec(self.inner.inlier_lines.clone()).into_pyarray(py)
    }
    /// Per circle given (empty without circles): True for the circles the final estimate used.
    #[getter]
    fn inlier_circles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_vec(self.inner.inlier_circles.clone()).into_pyarray(py)
    }
    /// Per point off the plane given (empty without off_plane): True for the points the final
    /// estimate used.
    #[getter]
    fn inlier_off_plane<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        Array1::from_vec(self.inner.inlier_off_plane.clone()).into_pyarray(py)
    }
    /// The number of inliers (with lines or circles: inlier elements of every kind).
    #[getter]
    fn n_inliers(&self) -> usize {
        self.inner.n_inliers
    }
    /// Samples drawn.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    /// Deprecated alias of `samples` (it counts samples, not iterations): emits a
    /// `DeprecationWarning`.
    #[getter]
    fn iterations(&self, py: Python<'_>) -> PyResult<usize> {
        let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
        PyErr::warn(
            py,
            &category,
            c"RobustEstimate.iterations is deprecated: use RobustEstimate.samples (it counts \
              samples drawn)",
            1,
        )?;
        Ok(self.inner.samples)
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
    fn __repr__(&self) -> String {
        let r = &self.inner;
        let e = &r.estimate;
        let sd = e.std();
        format!(
            "RobustEstimate(f={} ± {}, alpha={} ± {}, principal_point=({}, {}), rvec={}, t={}, \
             reprojection_error={}, n_inliers={} of {}, samples={})",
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
            r.inliers.len()
                + r.inlier_lines.len()
                + r.inlier_circles.len()
                + r.inlier_off_plane.len(),
            r.samples,
        )
    }
});

fn read_scores(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arr = read_array(py, Arg::Scores, obj, "an (N,) array of per-point scores")?;
    let a = arr.as_array();
    match a.shape() {
        [_] => Ok(a.iter().copied().collect()),
        shape => Err(to_py_err(
            py,
            shape_error(Arg::Scores, "an (N,) array of per-point scores", shape),
        )),
    }
}

/// A pair option (lo, hi) as given, or `default`.
fn range(
    py: Python<'_>,
    arg: Arg,
    obj: Option<&Bound<'_, PyAny>>,
    default: Option<(f64, f64)>,
) -> PyResult<Option<(f64, f64)>> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(default),
        Some(o) => read_pair(py, arg, o, "a pair (lo, hi)").map(|p| Some((p.x, p.y))),
    }
}

/// The options with their principal point, the principal point and the image size if given.
type RobustSetup = (RobustOptions, Vector2<f64>, Option<(f64, f64)>);

/// `estimate_robust`'s options as read before the observations: the options (the principal
/// point's part still to come) and whether `min_inliers` was given (then a frame with fewer
/// elements is an error, not a lower bar).
pub(crate) struct RobustArgs {
    opts: RobustOptions,
    min_inliers_given: bool,
}

impl RobustArgs {
    /// The error `estimate_robust` raises when `min_inliers` was given larger than the frame's
    /// correspondences (with lines, circles or off_plane: its elements).
    pub(crate) fn check_support(&self, frame: &Frame) -> Result<(), Error> {
        let e = &frame.elements;
        let n = frame.image.len() + e.lines.len() + e.circles.len() + e.off_plane.len();
        let min_inliers = self.opts.min_inliers;
        if self.min_inliers_given && min_inliers > n {
            // A support larger than the data can never be reached: say so rather than lower it.
            return Err(Error::InvalidOption {
                option: "min_inliers",
                problem: format!(
                    "must be at most the number of correspondences (with lines, circles or \
                     off_plane: of elements) ({n}); got {min_inliers}"
                ),
            });
        }
        Ok(())
    }

    /// The options with the principal point as in `estimate` (known if given, else under a
    /// prior at the image centre), and the principal point; the image size if given.
    pub(crate) fn with_principal_point(
        &self,
        py: Python<'_>,
        principal_point: Option<&Bound<'_, PyAny>>,
        image_size: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<RobustSetup> {
        let (pp, pp_sigma, size) =
            crate::estimate::principal_point_setup(py, principal_point, image_size, None)?;
        let mut opts = self.opts;
        opts.estimate = EstimateOptions {
            principal_point_sigma: pp_sigma,
            ..opts.estimate
        }
        .with_image_size(size);
        Ok((opts, pp, size))
    }
}

/// `estimate_robust`'s options as given, but for the observations, the scores and the
/// principal point (read after the observations, whose errors come first): shared with
/// `estimate_robust_batch` (crate::robust_frames), so that a batch frame is the single call.
pub(crate) fn robust_options(
    py: Python<'_>,
    principal_point: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    threshold: &Given<'_>,
    confidence: &Given<'_>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    f_range: Option<&Bound<'_, PyAny>>,
    alpha_range: Option<&Bound<'_, PyAny>>,
    min_inliers: Option<&Bound<'_, PyAny>>,
    local_optimization: &Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    refine_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: &Given<'_>,
    planarity_tol: &Given<'_>,
) -> PyResult<RobustArgs> {
    let threshold = threshold.number(py, "threshold", DEFAULT_THRESHOLD)?;
    let confidence = confidence.number(py, "confidence", DEFAULT_CONFIDENCE)?;
    let what = format!("a whole number in [1, {MAX_SAMPLES}]");
    // 0 is let through to the core, which says "at least 1".
    let max_iterations = whole(
        py,
        "max_iterations",
        max_iterations,
        DEFAULT_MAX_ITERATIONS,
        (0, MAX_SAMPLES as i128),
        &what,
    )?;
    let any = (i128::MIN, i128::MAX);
    let seed: u64 = whole(py, "seed", seed, 0, any, "an integer from 0 to 2**64 - 1")?;
    let known_pp = principal_point.is_some_and(|p| !p.is_none());
    let alpha = crate::estimate::read_alpha(py, alpha, fix_alpha, alpha_sigma, known_pp)?;
    let f_range = range(py, Arg::FRange, f_range, None)?;
    let alpha_range =
        range(py, Arg::AlphaRange, alpha_range, Some(DEFAULT_ALPHA_RANGE))?.unwrap_or_default();
    let min_inliers_given = min_inliers.is_some_and(|o| !o.is_none());
    let min_inliers = whole(
        py,
        "min_inliers",
        min_inliers,
        DEFAULT_MIN_INLIERS,
        any,
        "a whole number >= 4",
    )?;
    let local_optimization = flag(py, "local_optimization", local_optimization, true)?;
    let sigma = optional_number(py, "sigma", sigma)?;
    let limit = planecam::estimate::MAX_ITERATIONS_LIMIT;
    let what = format!("a whole number in [0, {limit}]");
    let refine_iterations = whole(
        py,
        "refine_iterations",
        refine_iterations,
        100,
        (0, limit as i128),
        &what,
    )?;
    let solve = solve_options(py, degeneracy_tol, planarity_tol)?;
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
            alpha,
            refine: true,
            sigma,
            max_iterations: refine_iterations,
            solve,
            distortion: planecam::estimate::DEFAULT_DISTORTION_MODEL,
            ..EstimateOptions::default()
        },
    };
    Ok(RobustArgs {
        opts,
        min_inliers_given,
    })
}

/// f, alpha, R, t from N >= 4 coplanar correspondences, or lines, circles and points off the
/// plane, with outliers (see planecam.estimate_robust).
#[pyfunction]
#[pyo3(signature = (object_points=None, image_points=None, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, threshold=Given::ABSENT, confidence=Given::ABSENT, max_iterations=None, seed=None, scores=None, fix_alpha=None, f_range=None, alpha_range=None, min_inliers=None, local_optimization=Given::ABSENT, sigma=None, refine_iterations=None, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT, lines=None, circles=None, off_plane=None))]
#[pyo3(
    text_signature = "(object_points=None, image_points=None, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, threshold=3.0, confidence=0.9999, max_iterations=100000, seed=None, scores=None, fix_alpha=None, f_range=None, alpha_range=(0.5, 2.0), min_inliers=8, local_optimization=True, sigma=None, refine_iterations=100, degeneracy_tol=1e-06, planarity_tol=0.0001, lines=None, circles=None, off_plane=None)"
)]
fn estimate_robust(
    py: Python<'_>,
    object_points: Option<&Bound<'_, PyAny>>,
    image_points: Option<&Bound<'_, PyAny>>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    threshold: Given<'_>,
    confidence: Given<'_>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    scores: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    f_range: Option<&Bound<'_, PyAny>>,
    alpha_range: Option<&Bound<'_, PyAny>>,
    min_inliers: Option<&Bound<'_, PyAny>>,
    local_optimization: Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    refine_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
    lines: Option<&Bound<'_, PyAny>>,
    circles: Option<&Bound<'_, PyAny>>,
    off_plane: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRobustEstimate> {
    let args = robust_options(
        py,
        principal_point,
        alpha,
        alpha_sigma,
        &threshold,
        &confidence,
        max_iterations,
        seed,
        fix_alpha,
        f_range,
        alpha_range,
        min_inliers,
        &local_optimization,
        sigma,
        refine_iterations,
        &degeneracy_tol,
        &planarity_tol,
    )?;
    let frame = read_frame(py, object_points, image_points, lines, circles, off_plane)?;
    args.check_support(&frame).map_err(|e| to_py_err(py, e))?;
    let (opts, pp, _) = args.with_principal_point(py, principal_point, image_size)?;
    let scores = scores.map(|s| read_scores(py, s)).transpose()?;
    let scores = scores.as_deref();
    // Ctrl-C is honoured during the sampling and the final refinement (planecam::interrupt).
    let signals = Signals::default();
    let result = detached(py, "estimate_robust", || {
        planecam::estimate_robust(
            frame.observations(),
            &frame.image,
            pp,
            scores,
            &opts,
            &signals,
        )
    })?;
    match result {
        Err(Error::Interrupted) => {
            finish(py, &signals, result).map(|inner| PyRobustEstimate { inner })
        }
        other => other
            .map(|inner| PyRobustEstimate { inner })
            .map_err(|e| robust_err(py, e)),
    }
}

/// Registers the robust estimator.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobustEstimate>()?;
    m.add_function(wrap_pyfunction!(estimate_robust, m)?)?;
    // The defaults the signature shows, from the core (tests/test_signature_defaults.py).
    let defaults = RobustOptions::default();
    m.add("DEFAULT_ROBUST_THRESHOLD", defaults.threshold)?;
    m.add("DEFAULT_ROBUST_CONFIDENCE", defaults.confidence)?;
    m.add("DEFAULT_ROBUST_MAX_ITERATIONS", defaults.max_iterations)?;
    m.add("DEFAULT_ROBUST_ALPHA_RANGE", defaults.alpha_range)?;
    m.add("DEFAULT_ROBUST_MIN_INLIERS", defaults.min_inliers)?;
    m.add(
        "DEFAULT_ROBUST_LOCAL_OPTIMIZATION",
        defaults.local_optimization,
    )?;
    m.add(
        "DEFAULT_ROBUST_REFINE_ITERATIONS",
        defaults.estimate.max_iterations,
    )?;
    Ok(())
}
