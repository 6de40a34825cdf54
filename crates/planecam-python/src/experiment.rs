//! Bindings of the paper's experiment (`planecam::experiment`, `planecam::sim::paper_scene`):
//! argument conversion, the trial loop run without the GIL, plain dicts out.

use nalgebra::Vector2;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use planecam::experiment::{self, ExperimentConfig, LevelStats, Method};
use planecam::sim::{NoiseModel, PaperSceneSpec};
use planecam::{Arg, Error};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{mat3, vec3};
use crate::errors::to_py_err;
use crate::options::{callback, choice, detached, finish, guard, number, whole, Given, Signals};

/// The noise level of `simulate` when none is given: noise-free pixels.
const DEFAULT_NOISE_LEVEL: f64 = 0.0;

fn invalid(py: Python<'_>, arg: Arg, problem: String) -> PyErr {
    to_py_err(py, Error::InvalidValue { arg, problem })
}

struct ConfigArgs<'a, 'py> {
    trials: Option<&'a Bound<'py, PyAny>>,
    seed: Option<&'a Bound<'py, PyAny>>,
    points: Option<&'a Bound<'py, PyAny>>,
    noise: &'a Bound<'py, PyAny>,
    method: Option<&'a Bound<'py, PyAny>>,
}

fn config<'py>(py: Python<'py>, a: ConfigArgs<'_, 'py>) -> PyResult<ExperimentConfig> {
    let d = ExperimentConfig::default();
    let err = |e| to_py_err(py, e);
    let names = |all: &[&str]| {
        all.iter()
            .map(|n| format!("'{n}'"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let any = (i128::MIN, i128::MAX);
    let points = whole(
        py,
        "points",
        a.points,
        d.scene.points,
        any,
        "a whole number >= 4",
    )?;
    let noise_names = names(&NoiseModel::ALL.map(NoiseModel::name));
    let noise = choice(py, "noise", a.noise, &noise_names)?;
    let method = match a.method {
        Some(m) => Method::from_name(&choice(
            py,
            "method",
            m,
            &names(&Method::ALL.map(Method::name)),
        )?)
        .map_err(err)?,
        None => d.method,
    };
    let config = ExperimentConfig {
        scene: PaperSceneSpec { points, ..d.scene },
        trials: whole(py, "trials", a.trials, d.trials, any, "a whole number >= 1")?,
        seed: whole(
            py,
            "seed",
            a.seed,
            d.seed,
            any,
            "a whole number in [0, 2**64)",
        )?,
        noise: NoiseModel::from_name(&noise).map_err(err)?,
        method,
    };
    Ok(config)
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
#[pyo3(signature = (seed=None, trial=None, *, noise_level=Given::ABSENT, points=None, noise=Given::ABSENT))]
#[pyo3(
    text_signature = "(seed=None, trial=None, *, noise_level=0.0, points=None, noise='uniform')"
)]
fn simulate<'py>(
    py: Python<'py>,
    seed: Option<&Bound<'py, PyAny>>,
    trial: Option<&Bound<'py, PyAny>>,
    noise_level: Given<'py>,
    points: Option<&Bound<'py, PyAny>>,
    noise: Given<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, "simulate", || {
        let uniform = PyString::new(py, NoiseModel::Uniform.name()).into_any();
        let cfg = config(
            py,
            ConfigArgs {
                trials: None,
                seed,
                points,
                noise: noise.get().unwrap_or(&uniform),
                method: None,
            },
        )?;
        let level = noise_level.number(py, "noise_level", DEFAULT_NOISE_LEVEL)?;
        let k: u64 = whole(
            py,
            "trial",
            trial,
            0,
            (i128::MIN, i128::MAX),
            "a whole number >= 0 (the trial index)",
        )?;
        let t = detached(py, "simulate", || experiment::trial(&cfg, k, level))?.map_err(|e| {
            // The core names the levels of a run; one trial has one level.
            match e {
                Error::InvalidValue {
                    arg: Arg::NoiseLevels,
                    problem,
                } => to_py_err(
                    py,
                    Error::InvalidOption {
                        option: "noise_level",
                        problem,
                    },
                ),
                e => to_py_err(py, e),
            }
        })?;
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
    })
}

/// The paper's experiment (section 5): for each noise level, `trials` trials on the same
/// scenes, solved in Rust without the GIL; one dict of statistics per level.
/// `progress(done, total)` is told the trials done and in all, at most every 50 ms and after
/// each level; Ctrl-C stops the run within about 50 ms (`KeyboardInterrupt`).
#[pyfunction(name = "experiment")]
#[pyo3(signature = (noise_levels, *, trials=None, seed=None, points=None, noise=Given::ABSENT, method=Given::ABSENT, progress=None))]
#[pyo3(
    text_signature = "(noise_levels, *, trials=None, seed=None, points=None, noise='uniform', method='linear', progress=None)"
)]
#[allow(clippy::too_many_arguments)]
fn run_experiment<'py>(
    py: Python<'py>,
    noise_levels: &Bound<'py, PyAny>,
    trials: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    points: Option<&Bound<'py, PyAny>>,
    noise: Given<'py>,
    method: Given<'py>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guard(py, "experiment", || {
        let levels = read_levels(py, noise_levels)?;
        let uniform = PyString::new(py, NoiseModel::Uniform.name()).into_any();
        let linear = PyString::new(py, Method::Linear.name()).into_any();
        let cfg = config(
            py,
            ConfigArgs {
                trials,
                seed,
                points,
                noise: noise.get().unwrap_or(&uniform),
                method: Some(method.get().unwrap_or(&linear)),
            },
        )?;
        let progress = callback(py, "progress", progress)?;
        let signals = Signals::default();
        let result = py.detach(|| {
            experiment::run_with(&cfg, &levels, &signals, |done, total| match &progress {
                None => true,
                Some(cb) => Python::attach(|py| match cb.call1(py, (done, total)) {
                    Ok(_) => true,
                    Err(e) => {
                        signals.keep(e);
                        false
                    }
                }),
            })
        });
        let stats = finish(py, &signals, result)?;
        stats.iter().map(|s| stats_dict(py, s)).collect()
    })
}

/// The noise levels: a sized sequence (not a string) of real numbers.
fn read_levels(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let bad = || {
        invalid(
            py,
            Arg::NoiseLevels,
            "must be a sequence of numbers (pixels)".into(),
        )
    };
    if obj.is_instance_of::<PyString>() || obj.len().is_err() {
        return Err(bad());
    }
    let mut levels = Vec::new();
    for (i, item) in obj.try_iter().map_err(|_| bad())?.enumerate() {
        let item = item?;
        levels.push(number(py, "noise_levels", &item).map_err(|_| {
            invalid(
                py,
                Arg::NoiseLevels,
                format!(
                    "must be a sequence of numbers (pixels); noise_levels[{i}] is {}",
                    item
                ),
            )
        })?);
    }
    Ok(levels)
}

/// Registers this module's functions (and constants) in `_planecam`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(paper_setup, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    // The defaults the signatures show (tests/test_signature_defaults.py).
    let defaults = ExperimentConfig::default();
    m.add("DEFAULT_NOISE_LEVEL", DEFAULT_NOISE_LEVEL)?;
    m.add("DEFAULT_NOISE", defaults.noise.name())?;
    m.add("DEFAULT_METHOD", defaults.method.name())?;
    Ok(())
}
