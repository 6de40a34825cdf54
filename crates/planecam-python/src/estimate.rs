//! Bindings of the maximum-likelihood estimators (`planecam::estimate`): conversion only.

use nalgebra::Vector2;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use planecam::batch::{Frame, FramePoints};
use planecam::estimate::principal_point_prior_sigma;
use planecam::interrupt::Never;
use planecam::{AlphaModel, Arg, DistortionModel, Error, EstimateOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use crate::convert::{
    fmt_vec, g, read_distortion, read_image_points, read_object_points, read_pair, ObjectArray,
};
use crate::elements::read_elements;
use crate::errors::to_py_err;
use crate::options::solve_options;
use crate::options::{detached, finish, flag, optional_number, whole, Given, Signals};
use crate::result::{estimate_result_class, estimate_view, CameraView, HasCamera, HasEstimate};

/// The result of `estimate` / `estimate_pose`: the maximum-likelihood intrinsics and pose
/// with their uncertainty. Immutable; array attributes are fresh copies.
#[pyclass(frozen, name = "Estimate", module = "planecam")]
pub struct PyEstimate {
    pub(crate) inner: planecam::Estimate,
}

impl HasEstimate for PyEstimate {
    fn estimate(&self) -> &planecam::Estimate {
        &self.inner
    }
}

impl HasCamera for PyEstimate {
    fn camera(&self) -> CameraView<'_> {
        estimate_view(&self.inner)
    }
}

estimate_result_class!(PyEstimate, {
    /// Accepted refinement steps.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// With lines, circles or off_plane: one dict per element, {"kind": "points" | "line" |
    /// "circle" | "off_plane", "index": its index in its list (0 for points and off_plane),
    /// "rms": RMS residual in px (points: pixel errors; lines and circles: distances of their
    /// pixels to the projected curve), "count": points or pixels}; empty otherwise.
    #[getter]
    fn element_residuals<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .element_residuals
            .iter()
            .map(|r| {
                let d = PyDict::new(py);
                d.set_item("kind", r.kind.name())?;
                d.set_item("index", r.index)?;
                d.set_item("rms", r.rms)?;
                d.set_item("count", r.count)?;
                Ok(d)
            })
            .collect()
    }
    fn __repr__(&self) -> String {
        let e = &self.inner;
        let sd = e.std();
        format!(
            "Estimate(f={} ± {}, alpha={} ± {}, principal_point=({} ± {}, {} ± {}), k1={}, \
             rvec={}, t={}, reprojection_error={}, iterations={}, start={:?}, warnings={})",
            g(e.intrinsics.f),
            g(sd[0]),
            g(e.intrinsics.alpha),
            g(sd[1]),
            g(e.intrinsics.cx),
            g(sd[2]),
            g(e.intrinsics.cy),
            g(sd[3]),
            g(e.distortion.k1),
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

/// `max_iterations` as given (its upper bound: the core's `MAX_ITERATIONS_LIMIT`).
fn iterations(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let max = planecam::estimate::MAX_ITERATIONS_LIMIT;
    let what = format!("a whole number in [0, {max}]");
    whole(py, "max_iterations", obj, 100, (0, max as i128), &what)
}

/// `distortion_sigma` as given: two real numbers (their range: the core's check).
fn read_distortion_sigma(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<[f64; 2]>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let pair = read_pair(py, Arg::DistortionSigma, obj, "a pair (sigma_k1, sigma_k2)")?;
    Ok(Some([pair.x, pair.y]))
}

/// The `distortion=` option: a model name or five fixed coefficients.
fn read_distortion_model(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<DistortionModel> {
    if let Ok(name) = obj.cast::<PyString>() {
        return DistortionModel::from_name(&name.to_cow()?).map_err(|e| to_py_err(py, e));
    }
    read_distortion(py, Arg::Distortion, obj).map(DistortionModel::Fixed)
}

/// The `alpha=` option (with its older spelling `fix_alpha=` and `alpha_sigma=`): "free",
/// "prior", a number (fixed), or None for the default of the view (the core's
/// `AlphaModel::default_for`: free when the principal point is given, else the prior).
pub(crate) fn read_alpha(
    py: Python<'_>,
    alpha: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    principal_point_known: bool,
) -> PyResult<AlphaModel> {
    fn given<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
        o.filter(|o| !o.is_none())
    }
    let invalid = |option: &'static str, problem: String| {
        to_py_err(py, Error::InvalidOption { option, problem })
    };
    let sigma = optional_number(py, "alpha_sigma", alpha_sigma)?;
    let model = match (given(alpha), given(fix_alpha)) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "alpha",
                "give alpha= or its older spelling fix_alpha=, not both".into(),
            ))
        }
        (None, Some(f)) => {
            let a = crate::options::number(py, "fix_alpha", f)?;
            planecam::estimate::check_alpha_value("fix_alpha", a).map_err(|e| to_py_err(py, e))?;
            AlphaModel::Fixed(a)
        }
        (None, None) => AlphaModel::default_for(principal_point_known),
        (Some(a), None) => match a.cast::<PyString>() {
            Ok(name) => match &*name.to_cow()? {
                "free" => AlphaModel::Free,
                "prior" => AlphaModel::Prior {
                    sigma_log: planecam::estimate::DEFAULT_ALPHA_SIGMA,
                },
                other => {
                    return Err(invalid(
                        "alpha",
                        format!("must be \"prior\" (square pixels), \"free\" (estimated from the data alone) or a number (fixed); got {other:?}"),
                    ))
                }
            },
            Err(_) => {
                let a = crate::options::number(py, "alpha", a)?;
                planecam::estimate::check_alpha_value("alpha", a).map_err(|e| to_py_err(py, e))?;
                AlphaModel::Fixed(a)
            }
        },
    };
    match (model, sigma) {
        (AlphaModel::Prior { .. }, Some(sigma_log)) => Ok(AlphaModel::Prior { sigma_log }),
        (_, Some(_)) => Err(invalid(
            "alpha_sigma",
            format!(
                "applies only with alpha=\"prior\" (here alpha is {}): drop alpha_sigma or pass alpha=\"prior\"",
                model.name()
            ),
        )),
        (m, None) => Ok(m),
    }
}

/// What `estimate`'s principal-point arguments mean: the point, its prior sigma (0 = known) and
/// the image size if given.
type PrincipalPointSetup = (Vector2<f64>, f64, Option<(f64, f64)>);

/// The principal point, its prior sigma and the image size from `estimate`'s arguments:
/// `principal_point` given means known (sigma 0 unless `principal_point_sigma`); `image_size`
/// alone means the image centre under the default prior.
pub(crate) fn principal_point_setup(
    py: Python<'_>,
    pp: Option<&Bound<'_, PyAny>>,
    size: Option<&Bound<'_, PyAny>>,
    sigma: Option<f64>,
) -> PyResult<PrincipalPointSetup> {
    let size = size
        .map(|s| read_pair(py, Arg::ImageSize, s, "a pair (width, height)"))
        .transpose()?;
    let centre = size
        .map(|wh| planecam::camera::principal_point_from_image_size(wh.x, wh.y))
        .transpose()
        .map_err(|e| to_py_err(py, e))?;
    let given = pp
        .map(|p| read_pair(py, Arg::PrincipalPoint, p, "a pair (cx, cy)"))
        .transpose()?;
    let (point, default_sigma) = match (given, centre, size) {
        (Some(p), _, _) => (p, 0.0),
        (None, Some(c), Some(wh)) => (c, principal_point_prior_sigma(wh.x, wh.y)),
        _ => {
            return Err(to_py_err(
                py,
                Error::InvalidValue {
                    arg: Arg::PrincipalPoint,
                    problem: "is needed: pass principal_point=(cx, cy) if it is known, or image_size=(width, height) to estimate it under a prior centred on the image centre".into(),
                },
            ))
        }
    };
    Ok((
        point,
        sigma.unwrap_or(default_sigma),
        size.map(|wh| (wh.x, wh.y)),
    ))
}

/// `estimate`'s options as given (everything but the observations): the options and the
/// principal point (shared with `estimate_batch`, so that a batch frame is the single call).
pub(crate) fn estimate_options(
    py: Python<'_>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    principal_point_sigma: Option<&Bound<'_, PyAny>>,
    distortion: Option<&Bound<'_, PyAny>>,
    distortion_sigma: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    refine: &Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: &Given<'_>,
    planarity_tol: &Given<'_>,
) -> PyResult<(EstimateOptions, Vector2<f64>)> {
    let principal_point_sigma =
        optional_number(py, "principal_point_sigma", principal_point_sigma)?;
    let distortion_sigma = read_distortion_sigma(py, distortion_sigma)?;
    let known_pp = principal_point.is_some_and(|p| !p.is_none());
    let alpha = read_alpha(py, alpha, fix_alpha, alpha_sigma, known_pp)?;
    let refine = flag(py, "refine", refine, true)?;
    let sigma = optional_number(py, "sigma", sigma)?;
    let max_iterations = iterations(py, max_iterations)?;
    let solve = solve_options(py, degeneracy_tol, planarity_tol)?;
    let (pp, pp_sigma, size) =
        principal_point_setup(py, principal_point, image_size, principal_point_sigma)?;
    let distortion = match distortion {
        Some(d) => read_distortion_model(py, d)?,
        None => planecam::estimate::DEFAULT_DISTORTION_MODEL,
    };
    let opts = EstimateOptions {
        alpha,
        refine,
        sigma,
        max_iterations,
        solve,
        principal_point_sigma: pp_sigma,
        distortion,
        distortion_sigma: distortion_sigma.unwrap_or(planecam::estimate::DEFAULT_DISTORTION_SIGMA),
        ..EstimateOptions::default()
    }
    .with_image_size(size);
    Ok((opts, pp))
}

/// The object and image points of `estimate` / `estimate_robust` beside their elements: both
/// given, or both absent when there are lines, circles or points off the plane; plane
/// coordinates only together with elements.
pub(crate) fn read_observed(
    py: Python<'_>,
    object_points: Option<&Bound<'_, PyAny>>,
    image_points: Option<&Bound<'_, PyAny>>,
    elements: &planecam::Elements,
) -> PyResult<(ObjectArray, Vec<Vector2<f64>>)> {
    let (object_points, image_points) = (
        object_points.filter(|o| !o.is_none()),
        image_points.filter(|o| !o.is_none()),
    );
    let (object, image) = match (object_points, image_points) {
        (Some(o), Some(i)) => (read_object_points(py, o)?, read_image_points(py, i)?),
        (None, None) if !elements.is_empty() => (ObjectArray::Plane(Vec::new()), Vec::new()),
        (o, _) => {
            let arg = if o.is_none() {
                Arg::ObjectPoints
            } else {
                Arg::ImagePoints
            };
            return Err(to_py_err(
                py,
                Error::InvalidValue {
                    arg,
                    problem: "is needed: pass object_points and image_points, or lines / circles / off_plane (or both)".into(),
                },
            ));
        }
    };
    if !elements.is_empty() {
        if let ObjectArray::Space(_) = object {
            return Err(to_py_err(
                py,
                Error::InvalidValue {
                    arg: Arg::ObjectPoints,
                    problem: "must be (N, 2) plane coordinates together with lines, circles or off_plane (3-D points off the plane go in off_plane)".into(),
                },
            ));
        }
    }
    Ok((object, image))
}

/// One view's observations as `estimate` takes them: object and image points (both or
/// neither), lines, circles and points off the plane (shared with `estimate_batch`).
pub(crate) fn read_frame(
    py: Python<'_>,
    object_points: Option<&Bound<'_, PyAny>>,
    image_points: Option<&Bound<'_, PyAny>>,
    lines: Option<&Bound<'_, PyAny>>,
    circles: Option<&Bound<'_, PyAny>>,
    off_plane: Option<&Bound<'_, PyAny>>,
) -> PyResult<Frame> {
    let elements = read_elements(py, lines, circles, off_plane)?;
    let (object, image) = read_observed(py, object_points, image_points, &elements)?;
    let points = match object {
        ObjectArray::Plane(p) => FramePoints::Plane(p),
        ObjectArray::Space(p) => FramePoints::Space(p),
    };
    Ok(Frame {
        points,
        image,
        elements,
    })
}

/// f, alpha, R, t and, under priors, the principal point and distortion from N >= 4 coplanar
/// points (see planecam.estimate).
#[pyfunction]
#[pyo3(signature = (object_points=None, image_points=None, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None, distortion_sigma=None, fix_alpha=None, refine=Given::ABSENT, sigma=None, max_iterations=None, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT, lines=None, circles=None, off_plane=None))]
#[pyo3(
    text_signature = "(object_points=None, image_points=None, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None, distortion_sigma=None, fix_alpha=None, refine=True, sigma=None, max_iterations=100, degeneracy_tol=1e-06, planarity_tol=0.0001, lines=None, circles=None, off_plane=None)"
)]
fn estimate(
    py: Python<'_>,
    object_points: Option<&Bound<'_, PyAny>>,
    image_points: Option<&Bound<'_, PyAny>>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    principal_point_sigma: Option<&Bound<'_, PyAny>>,
    distortion: Option<&Bound<'_, PyAny>>,
    distortion_sigma: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    refine: Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
    lines: Option<&Bound<'_, PyAny>>,
    circles: Option<&Bound<'_, PyAny>>,
    off_plane: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyEstimate> {
    let (opts, pp) = estimate_options(
        py,
        principal_point,
        image_size,
        alpha,
        alpha_sigma,
        principal_point_sigma,
        distortion,
        distortion_sigma,
        fix_alpha,
        &refine,
        sigma,
        max_iterations,
        &degeneracy_tol,
        &planarity_tol,
    )?;
    let frame = read_frame(py, object_points, image_points, lines, circles, off_plane)?;
    // Ctrl-C is honoured between refinement steps (planecam::interrupt).
    let signals = Signals::default();
    let result = run(py, frame.image.len(), || {
        planecam::estimate(frame.observations(), &frame.image, pp, &opts, &signals)
    })?;
    finish(py, &signals, result).map(|inner| PyEstimate { inner })
}

/// Pose of a calibrated camera (K and distortion known) from N >= 4 coplanar points (see
/// planecam.estimate_pose).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, K, dist=None, *, refine=Given::ABSENT, sigma=None, max_iterations=None, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, K, dist=None, *, refine=True, sigma=None, max_iterations=100, planarity_tol=0.0001)"
)]
#[allow(non_snake_case)]
fn estimate_pose(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    dist: Option<&Bound<'_, PyAny>>,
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
    let camera = crate::camera::read_camera(py, K, dist)?;
    let opts = EstimateOptions {
        refine,
        sigma,
        max_iterations,
        solve,
        ..EstimateOptions::default()
    };
    let result = run(py, image.len(), || {
        planecam::estimate_pose(object.points(), &image, &camera, &opts, &Never)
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
    // The defaults the signatures show, from the core (tests/test_signature_defaults.py).
    let defaults = EstimateOptions::default();
    m.add("DEFAULT_REFINE", defaults.refine)?;
    m.add("DEFAULT_MAX_ITERATIONS", defaults.max_iterations)?;
    m.add(
        "PRINCIPAL_POINT_SIGMA_FRACTION",
        planecam::estimate::DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION,
    )?;
    m.add(
        "DISTORTION_SIGMA",
        planecam::estimate::DEFAULT_DISTORTION_SIGMA.to_vec(),
    )?;
    m.add("ALPHA_SIGMA", planecam::estimate::DEFAULT_ALPHA_SIGMA)?;
    m.add(
        "DEFAULT_DISTORTION",
        planecam::estimate::DEFAULT_DISTORTION_MODEL.name(),
    )?;
    Ok(())
}
