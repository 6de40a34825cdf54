//! Bindings of the paper's experiment (`planecam::experiment`, `planecam::sim::paper_scene`):
//! argument conversion, the trial loop run without the GIL, plain dicts out.

use nalgebra::Vector2;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use planecam::experiment::{self, ExperimentConfig, LevelStats, Method};
use planecam::sim::{NoiseModel, PaperSceneSpec};
use planecam::{Arg, Error};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{mat3, to_py_err, vec3};

fn invalid(py: Python<'_>, arg: Arg, problem: String) -> PyErr {
    to_py_err(py, Error::InvalidValue { arg, problem })
}

/// An optional whole-number argument as `T` (`default` when absent); anything that does not
/// convert is an `InvalidInputError` naming the argument.
fn read_int<'py, T: FromPyObjectOwned<'py>>(
    py: Python<'py>,
    arg: Arg,
    obj: Option<&Bound<'py, PyAny>>,
    default: T,
    what: &str,
) -> PyResult<T> {
    let Some(obj) = obj else {
        return Ok(default);
    };
    obj.extract::<T>().map_err(|_| {
        let repr = obj.repr().map_or_else(|_| "?".into(), |r| r.to_string());
        invalid(py, arg, format!("must be {what}; got {repr}"))
    })
}

struct ConfigArgs<'a, 'py> {
    trials: Option<&'a Bound<'py, PyAny>>,
    seed: Option<&'a Bound<'py, PyAny>>,
    points: Option<&'a Bound<'py, PyAny>>,
    noise: &'a str,
    method: &'a str,
}

fn config<'py>(py: Python<'py>, a: ConfigArgs<'_, 'py>) -> PyResult<ExperimentConfig> {
    let d = ExperimentConfig::default();
    let err = |e| to_py_err(py, e);
    let points = read_int(
        py,
        Arg::Points,
        a.points,
        d.scene.points,
        "a whole number >= 4",
    )?;
    Ok(ExperimentConfig {
        scene: PaperSceneSpec { points, ..d.scene },
        trials: read_int(py, Arg::Trials, a.trials, d.trials, "a whole number >= 1")?,
        seed: read_int(
            py,
            Arg::Seed,
            a.seed,
            d.seed,
            "a whole number in [0, 2**64)",
        )?,
        noise: NoiseModel::from_name(a.noise).map_err(err)?,
        method: Method::from_name(a.method).map_err(err)?,
    })
}

fn points2<'py>(py: Python<'py>, p: &[Vector2<f64>]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((p.len(), 2), |(i, j)| p[i][j]).into_pyarray(py)
}

fn stats_dict<'py>(py: Python<'py>, s: &LevelStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("noise", s.noise)?;
    for (k, v) in s.counts() {
        d.set_item(k, v)?;
    }
    for (k, v) in s.values() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// The paper's set-up (section 5) and the defaults of `experiment`, as a fresh dict.
#[pyfunction]
fn paper_setup(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let spec = PaperSceneSpec::default();
    let c = ExperimentConfig::default();
    let k = spec.intrinsics();
    let d = PyDict::new(py);
    d.set_item("f", spec.f)?;
    d.set_item("alpha", spec.alpha)?;
    d.set_item("image_size", [spec.image_size.0, spec.image_size.1])?;
    d.set_item("principal_point", [k.cx, k.cy])?;
    d.set_item("plane_points", spec.plane_points)?;
    d.set_item("points_per_trial", spec.points)?;
    d.set_item("trials", c.trials)?;
    d.set_item("noise_levels", experiment::paper_noise_levels())?;
    d.set_item("noise", c.noise.name())?;
    d.set_item("method", c.method.name())?;
    let models: Vec<&str> = NoiseModel::ALL.iter().map(|m| m.name()).collect();
    d.set_item("noise_models", models)?;
    let methods: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    d.set_item("methods", methods)?;
    Ok(d)
}

/// One trial of the paper's experiment, exactly as `experiment` generates it: the scene of
/// trial `trial` for `seed`, its pixels with noise of level `noise_level`, and the truth.
#[pyfunction]
#[pyo3(signature = (seed=None, trial=None, *, noise_level=0.0, points=None, noise="uniform"))]
fn simulate<'py>(
    py: Python<'py>,
    seed: Option<&Bound<'py, PyAny>>,
    trial: Option<&Bound<'py, PyAny>>,
    noise_level: f64,
    points: Option<&Bound<'py, PyAny>>,
    noise: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = config(
        py,
        ConfigArgs {
            trials: None,
            seed,
            points,
            noise,
            method: Method::Linear.name(),
        },
    )?;
    let k: u64 = read_int(
        py,
        Arg::Trial,
        trial,
        0,
        "a whole number >= 0 (the trial index)",
    )?;
    let t = experiment::trial(&cfg, k, noise_level).map_err(|e| to_py_err(py, e))?;
    let s = &t.scene.scene;
    let d = PyDict::new(py);
    d.set_item("object_points", points2(py, &s.object))?;
    d.set_item("image_points", points2(py, &t.image))?;
    d.set_item("image_points_exact", points2(py, &s.image))?;
    d.set_item("f", s.intrinsics.f)?;
    d.set_item("alpha", s.intrinsics.alpha)?;
    d.set_item("principal_point", (s.intrinsics.cx, s.intrinsics.cy))?;
    d.set_item("image_size", cfg.scene.image_size)?;
    d.set_item("R", mat3(py, &s.rotation))?;
    d.set_item("t", vec3(py, &s.translation))?;
    d.set_item("conditioning", s.true_conditioning())?;
    d.set_item("attempts", t.scene.attempts)?;
    Ok(d)
}

/// The paper's experiment (section 5): for each noise level, `trials` trials on the same
/// scenes, solved in Rust without the GIL; one dict of statistics per level. `progress(done,
/// total)` is called after each level.
#[pyfunction(name = "experiment")]
#[pyo3(signature = (noise_levels, *, trials=None, seed=None, points=None, noise="uniform", method="linear", progress=None))]
#[allow(clippy::too_many_arguments)]
fn run_experiment<'py>(
    py: Python<'py>,
    noise_levels: &Bound<'py, PyAny>,
    trials: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    points: Option<&Bound<'py, PyAny>>,
    noise: &str,
    method: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let levels: Vec<f64> = noise_levels.extract().map_err(|_| {
        invalid(
            py,
            Arg::NoiseLevels,
            "must be a sequence of numbers (pixels)".into(),
        )
    })?;
    let cfg = config(
        py,
        ConfigArgs {
            trials,
            seed,
            points,
            noise,
            method,
        },
    )?;
    let total = levels.len();
    let mut callback_error: Option<PyErr> = None;
    let result = py.detach(|| {
        experiment::run_with(&cfg, &levels, |i, _| match &progress {
            None => true,
            Some(cb) => Python::attach(|py| match cb.call1(py, (i + 1, total)) {
                Ok(_) => true,
                Err(e) => {
                    callback_error = Some(e);
                    false
                }
            }),
        })
    });
    if let Some(e) = callback_error {
        return Err(e);
    }
    let stats = result.map_err(|e| to_py_err(py, e))?;
    stats.iter().map(|s| stats_dict(py, s)).collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(paper_setup, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    Ok(())
}
