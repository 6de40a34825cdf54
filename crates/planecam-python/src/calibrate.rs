//! Bindings of the multi-view calibration (`planecam::calibrate`): conversion only.

use nalgebra::{Matrix3, Vector2, Vector3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use planecam::calibrate::{calibration_start, prepare_views, ObjectPoints, StartOptions, View};
use planecam::{Arg, Error};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{read_image_points, read_object_points, read_pair};
use crate::errors::to_py_err;
use crate::options::solve_options;
use crate::options::{choice, finish, flag, guard, optional_number, whole, Given, Signals};

/// The core's views, borrowing the points read from Python.
fn borrow_views<'a>(
    objs: &'a [crate::convert::ObjectArray],
    imgs: &'a [Vec<nalgebra::Vector2<f64>>],
) -> Vec<View<'a>> {
    objs.iter()
        .zip(imgs)
        .map(|(o, q)| View {
            object: match o {
                crate::convert::ObjectArray::Plane(p) => ObjectPoints::Plane(p),
                crate::convert::ObjectArray::Space(p) => ObjectPoints::Space(p),
            },
            image: q,
        })
        .collect()
}
/// Per view its object points and pixels.
type Views = (Vec<crate::convert::ObjectArray>, Vec<Vec<Vector2<f64>>>);

/// Reads the per-view arrays; an unreadable array is an error naming its view.
fn read_views(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
) -> PyResult<Views> {
    let objs: Vec<Bound<'_, PyAny>> = object_points.extract()?;
    let imgs: Vec<Bound<'_, PyAny>> = image_points.extract()?;
    if objs.len() != imgs.len() {
        return Err(to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::Views,
                problem: format!(
                    "have {} object point arrays but {} image point arrays: give one of each \
                     per view",
                    objs.len(),
                    imgs.len()
                ),
            },
        ));
    }
    let tag = |i: usize, err: PyErr| -> PyErr {
        let msg = err.value(py).to_string();
        to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::Views,
                problem: format!("[{i}]: {msg}"),
            },
        )
    };
    let mut o = Vec::with_capacity(objs.len());
    let mut q = Vec::with_capacity(objs.len());
    for (i, (a, b)) in objs.iter().zip(&imgs).enumerate() {
        o.push(read_object_points(py, a).map_err(|e| tag(i, e))?);
        q.push(read_image_points(py, b).map_err(|e| tag(i, e))?);
    }
    Ok((o, q))
}

fn stack3(ms: &[Option<Matrix3<f64>>]) -> Array3<f64> {
    Array3::from_shape_fn((ms.len(), 3, 3), |(v, i, j)| {
        ms[v].map_or(f64::NAN, |m| m[(i, j)])
    })
}

/// The closed-form start of a calibration (see `planecam.calibrate_start`).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, image_size, *, principal_point=None, fix_alpha=None, planarity_tol=Given::ABSENT, degeneracy_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, image_size, *, principal_point=None, fix_alpha=None, planarity_tol=0.0001, degeneracy_tol=1e-06)"
)]
fn _calibration_start<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    image_size: &Bound<'py, PyAny>,
    principal_point: Option<&Bound<'py, PyAny>>,
    fix_alpha: Option<&Bound<'py, PyAny>>,
    planarity_tol: Given<'py>,
    degeneracy_tol: Given<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, "calibrate_start", || {
        let fix_alpha = optional_number(py, "fix_alpha", fix_alpha)?;
        let tols = solve_options(py, &degeneracy_tol, &planarity_tol)?;
        start(
            py,
            object_points,
            image_points,
            image_size,
            principal_point,
            fix_alpha,
            tols,
        )
    })
}

fn start<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    image_size: &Bound<'py, PyAny>,
    principal_point: Option<&Bound<'py, PyAny>>,
    fix_alpha: Option<f64>,
    tols: planecam::SolveOptions,
) -> PyResult<Bound<'py, PyDict>> {
    let (planarity_tol, degeneracy_tol) = (tols.planarity_tol, tols.degeneracy_tol);
    let (objs, imgs) = read_views(py, object_points, image_points)?;
    let size = read_pair(py, Arg::ImageSize, image_size, "a pair (width, height)")?;
    let pp = principal_point
        .map(|p| read_pair(py, Arg::PrincipalPoint, p, "a pair (cx, cy)"))
        .transpose()?;
    let views = borrow_views(&objs, &imgs);
    let opts = StartOptions {
        principal_point: pp,
        fix_alpha,
        degeneracy_tol,
    };
    let run = || {
        let pv = prepare_views(&views, planarity_tol)?;
        let s = calibration_start(&pv, size, &opts)?;
        let user: Vec<ViewPose> = s
            .poses
            .iter()
            .zip(&pv)
            .map(|(p, v)| p.map(|(r, t)| v.pose_to_user(&r, &t)))
            .collect();
        Ok::<_, Error>((s, user))
    };
    let (s, user) = py.detach(run).map_err(|e| to_py_err(py, e))?;
    let d = PyDict::new(py);
    let k = &s.intrinsics;
    d.set_item("f", k.f)?;
    d.set_item("alpha", k.alpha)?;
    d.set_item("principal_point", (k.cx, k.cy))?;
    d.set_item("method", s.method.name())?;
    d.set_item("conditioning", s.conditioning)?;
    set_poses(py, &d, &user)?;
    d.set_item("H", stack3(&s.homographies).into_pyarray(py))?;
    d.set_item(
        "view_rms",
        Array1::from_vec(s.view_rms.clone()).into_pyarray(py),
    )?;
    d.set_item("failed", failed_views(py, &s.failed)?)?;
    d.set_item("warnings", s.warnings.clone())?;
    Ok(d)
}

/// A view's pose (R, t), if it has one.
type ViewPose = Option<(Matrix3<f64>, Vector3<f64>)>;
type RowOf = fn(&(Matrix3<f64>, Vector3<f64>)) -> Vector3<f64>;

/// Per view R (V, 3, 3), t (V, 3) and rvecs (V, 3) into `d`, NaN for views without a pose.
fn set_poses(py: Python<'_>, d: &Bound<'_, PyDict>, poses: &[ViewPose]) -> PyResult<()> {
    let rs: Vec<Option<Matrix3<f64>>> = poses.iter().map(|p| p.map(|p| p.0)).collect();
    d.set_item("R", stack3(&rs).into_pyarray(py))?;
    let rows = |f: RowOf| {
        Array2::from_shape_fn((poses.len(), 3), |(v, i)| {
            poses[v].map_or(f64::NAN, |p| f(&p)[i])
        })
    };
    d.set_item("t", rows(|p| p.1).into_pyarray(py))?;
    let rvecs = rows(|p| planecam::rotation::rotation_to_rvec(&p.0));
    d.set_item("rvecs", rvecs.into_pyarray(py))?;
    Ok(())
}

/// The views that could not be used, as (view index, reason) pairs.
fn failed_views<'py>(py: Python<'py>, failed: &[Error]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for e in failed {
        let view = match e {
            Error::InView { view, .. } => *view,
            _ => usize::MAX,
        };
        list.append((view, e.innermost().to_string()))?;
    }
    Ok(list)
}

fn mat9<'py>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, 9, 9>,
) -> Bound<'py, numpy::PyArray2<f64>> {
    Array2::from_shape_fn((9, 9), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// The calibration of one camera from several views (see `planecam.calibrate`).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, image_size, *, model=Given::ABSENT, principal_point=None, alpha=None, alpha_sigma=None, fix_alpha=None, uncertainty=Given::ABSENT, reject_outliers=Given::ABSENT, outlier_threshold=Given::ABSENT, view_threshold=Given::ABSENT, max_iterations=None, planarity_tol=Given::ABSENT, degeneracy_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, image_size, *, model='k1k2p1p2', principal_point=None, alpha=None, alpha_sigma=None, fix_alpha=None, uncertainty='larger', reject_outliers=False, outlier_threshold=5.0, view_threshold=2.5, max_iterations=100, planarity_tol=0.0001, degeneracy_tol=1e-06)"
)]
fn _calibrate<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    image_size: &Bound<'py, PyAny>,
    model: Given<'py>,
    principal_point: Option<&Bound<'py, PyAny>>,
    alpha: Option<&Bound<'py, PyAny>>,
    alpha_sigma: Option<&Bound<'py, PyAny>>,
    fix_alpha: Option<&Bound<'py, PyAny>>,
    uncertainty: Given<'py>,
    reject_outliers: Given<'py>,
    outlier_threshold: Given<'py>,
    view_threshold: Given<'py>,
    max_iterations: Option<&Bound<'py, PyAny>>,
    planarity_tol: Given<'py>,
    degeneracy_tol: Given<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, "calibrate", || {
        let model = match model.get() {
            Some(m) => choice(py, "model", m, "a model name such as 'k1k2p1p2'")?.into_owned(),
            None => "k1k2p1p2".into(),
        };
        let uncertainty = match uncertainty.get() {
            Some(u) => {
                choice(py, "uncertainty", u, "'larger' or another documented name")?.into_owned()
            }
            None => "larger".into(),
        };
        let args = CalibrateArgs {
            // Free unless asked (as cv2.calibrateCamera): "prior", "free" or a number.
            alpha: crate::estimate::read_alpha(py, alpha, fix_alpha, alpha_sigma, true)?,
            reject_outliers: flag(py, "reject_outliers", &reject_outliers, false)?,
            outlier_threshold: outlier_threshold.number(py, "outlier_threshold", 5.0)?,
            view_threshold: view_threshold.number(py, "view_threshold", 2.5)?,
            max_iterations: whole(
                py,
                "max_iterations",
                max_iterations,
                100,
                (0, planecam::estimate::MAX_ITERATIONS_LIMIT as i128),
                "a whole number in [0, 10000]",
            )?,
            tols: solve_options(py, &degeneracy_tol, &planarity_tol)?,
        };
        run_calibrate(
            py,
            (object_points, image_points, image_size),
            &model,
            principal_point,
            &uncertainty,
            args,
        )
    })
}

/// `_calibrate`'s options after conversion.
struct CalibrateArgs {
    alpha: planecam::AlphaModel,
    reject_outliers: bool,
    outlier_threshold: f64,
    view_threshold: f64,
    max_iterations: usize,
    tols: planecam::SolveOptions,
}

type Inputs<'a, 'py> = (
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
);

fn run_calibrate<'py>(
    py: Python<'py>,
    (object_points, image_points, image_size): Inputs<'_, 'py>,
    model: &str,
    principal_point: Option<&Bound<'py, PyAny>>,
    uncertainty: &str,
    a: CalibrateArgs,
) -> PyResult<Bound<'py, PyDict>> {
    use planecam::calibrate::{calibrate, CalibrateOptions, CalibrationModel, Uncertainty};
    let CalibrateArgs {
        alpha,
        reject_outliers,
        outlier_threshold,
        view_threshold,
        max_iterations,
        tols,
    } = a;
    let (planarity_tol, degeneracy_tol) = (tols.planarity_tol, tols.degeneracy_tol);
    let (objs, imgs) = read_views(py, object_points, image_points)?;
    let size = read_pair(py, Arg::ImageSize, image_size, "a pair (width, height)")?;
    let pp = principal_point
        .map(|p| read_pair(py, Arg::PrincipalPoint, p, "a pair (cx, cy)"))
        .transpose()?;
    let opts = CalibrateOptions {
        model: CalibrationModel::from_name(model).map_err(|e| to_py_err(py, e))?,
        principal_point: pp,
        alpha,
        uncertainty: Uncertainty::from_name(uncertainty).map_err(|e| to_py_err(py, e))?,
        reject_outliers,
        outlier_threshold,
        view_threshold,
        max_iterations,
        degeneracy_tol,
        planarity_tol,
    };
    let views = borrow_views(&objs, &imgs);
    // Ctrl-C is honoured between refinement steps (planecam::interrupt).
    let signals = Signals::default();
    let result = py.detach(|| calibrate(&views, size, &opts, &signals));
    let c = finish(py, &signals, result)?;
    let d = PyDict::new(py);
    let k = &c.camera.intrinsics;
    d.set_item("f", k.f)?;
    d.set_item("alpha", k.alpha)?;
    d.set_item("principal_point", (k.cx, k.cy))?;
    d.set_item(
        "dist",
        Array1::from_vec(c.camera.distortion.to_array().to_vec()).into_pyarray(py),
    )?;
    let poses: Vec<ViewPose> = c
        .poses
        .iter()
        .map(|p| p.map(|p| (p.rotation, p.translation)))
        .collect();
    set_poses(py, &d, &poses)?;
    let residuals = PyList::empty(py);
    for e in &c.residuals {
        let a = Array2::from_shape_fn((e.len(), 2), |(i, j)| e[i][j]);
        residuals.append(a.into_pyarray(py))?;
    }
    d.set_item("residuals", residuals)?;
    d.set_item(
        "view_rms",
        Array1::from_vec(c.view_rms.clone()).into_pyarray(py),
    )?;
    d.set_item("rms", c.rms)?;
    d.set_item("covariance", mat9(py, &c.covariance))?;
    d.set_item(
        "covariance_noise",
        c.covariance_noise.as_ref().map(|m| mat9(py, m)),
    )?;
    d.set_item(
        "covariance_jackknife",
        c.covariance_jackknife.as_ref().map(|m| mat9(py, m)),
    )?;
    d.set_item("uncertainty", c.uncertainty.name())?;
    d.set_item("sigma", c.sigma)?;
    d.set_item("dof", c.dof)?;
    d.set_item("flagged_views", c.flagged_views.clone())?;
    d.set_item("flagged_points", c.flagged_points.clone())?;
    d.set_item("rejected", c.rejected)?;
    d.set_item("failed", failed_views(py, &c.failed)?)?;
    d.set_item("warnings", c.warnings.clone())?;
    d.set_item("iterations", c.iterations)?;
    d.set_item("converged", c.converged)?;
    let s = &c.start.intrinsics;
    let start = PyDict::new(py);
    start.set_item("f", s.f)?;
    start.set_item("alpha", s.alpha)?;
    start.set_item("principal_point", (s.cx, s.cy))?;
    start.set_item("method", c.start.method.name())?;
    d.set_item("start", start)?;
    Ok(d)
}

/// Registers this module's functions (and constants) in `_planecam`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_calibration_start, m)?)?;
    m.add_function(wrap_pyfunction!(_calibrate, m)?)?;
    // The defaults the signature shows, from the core (tests/test_signature_defaults.py).
    let defaults = planecam::calibrate::CalibrateOptions::default();
    m.add("DEFAULT_CALIBRATE_MODEL", defaults.model.name())?;
    m.add("DEFAULT_CALIBRATE_UNCERTAINTY", defaults.uncertainty.name())?;
    m.add(
        "DEFAULT_CALIBRATE_REJECT_OUTLIERS",
        defaults.reject_outliers,
    )?;
    m.add(
        "DEFAULT_CALIBRATE_OUTLIER_THRESHOLD",
        defaults.outlier_threshold,
    )?;
    m.add("DEFAULT_CALIBRATE_VIEW_THRESHOLD", defaults.view_threshold)?;
    m.add("DEFAULT_CALIBRATE_MAX_ITERATIONS", defaults.max_iterations)?;
    Ok(())
}
