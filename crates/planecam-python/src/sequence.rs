//! `_calibrate_sequence` and `_split_shots`: the frames (a list of dicts of `estimate`'s
//! observations) and the options converted for `planecam::sequence`, the result as a dict of
//! arrays (wrapped in `planecam.SequenceResult` by python/planecam/_sequence.py). Conversion
//! only; every error reading a frame names it (`frames[3]: ...`).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector2;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use planecam::estimate::AlphaModel;
use planecam::interrupt::Interrupt;
use planecam::sequence::{CentreModel, SequenceOptions, Smoothness, DEFAULT_MIN_SHOT_FRAMES};
use planecam::{Arg, Elements, Error, ObjectPoints, View};

use crate::convert::{read_pair, ObjectArray};
use crate::elements::read_elements;
use crate::errors::to_py_err;
use crate::estimate::{read_alpha, read_observed};
use crate::options::{choice, finish, guard, optional_number, read_threads, whole, Signals};

/// The distortion model of the Python API's `calibrate_sequence` when none is given: k1
/// shared under its prior.
const DEFAULT_SEQUENCE_DISTORTION: &str = "auto";

/// The keys a frame's dict may have.
const FRAME_KEYS: [&str; 6] = [
    "object_points",
    "image_points",
    "lines",
    "circles",
    "off_plane",
    "image_size",
];

/// One frame's observations, owned.
struct FrameData {
    points: Vec<Vector2<f64>>,
    image: Vec<Vector2<f64>>,
    elements: Elements,
}

/// An error in frame `i`: the message prefixed with `frames[i]: `, an `InvalidInputError`
/// (or the same class as the original for type errors) whose argument is "frames".
fn in_frame(py: Python<'_>, i: usize, e: PyErr) -> PyErr {
    let message = format!("frames[{i}]: {}", e.value(py));
    let class = e.get_type(py);
    let kwargs = PyDict::new(py);
    let built = kwargs
        .set_item("argument", "frames")
        .and_then(|_| class.call((message.clone(),), Some(&kwargs)));
    match built {
        Ok(v) => PyErr::from_value(v),
        Err(_) => e,
    }
}

fn invalid(py: Python<'_>, problem: String) -> PyErr {
    to_py_err(
        py,
        Error::InvalidValue {
            arg: Arg::Frames,
            problem,
        },
    )
}

/// One frame's dict as its observations; `size` the sequence's image size, which a frame's
/// own `image_size` must equal.
fn read_frame(py: Python<'_>, obj: &Bound<'_, PyAny>, size: (f64, f64)) -> PyResult<FrameData> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        invalid(
            py,
            "must hold dicts of estimate's observations (object_points / image_points, lines, circles, off_plane)".into(),
        )
    })?;
    for key in d.keys() {
        let name = key
            .cast::<PyString>()
            .map(|s| s.to_string())
            .unwrap_or_default();
        if !FRAME_KEYS.contains(&name.as_str()) {
            return Err(invalid(
                py,
                format!(
                    "has the key {}: a frame's keys are {}",
                    key.repr()?,
                    FRAME_KEYS.join(", ")
                ),
            ));
        }
    }
    let get = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        Ok(d.get_item(k)?.filter(|v| !v.is_none()))
    };
    if let Some(s) = get("image_size")? {
        let wh = read_pair(py, Arg::ImageSize, &s, "a pair (width, height)")?;
        if (wh.x, wh.y) != size {
            return Err(to_py_err(
                py,
                Error::InvalidValue {
                    arg: Arg::ImageSize,
                    problem: format!(
                        "is ({}, {}) but the sequence's image_size is ({}, {}): every frame of a sequence comes from one camera; split the frames by image size",
                        wh.x, wh.y, size.0, size.1
                    ),
                },
            ));
        }
    }
    let elements = read_elements(
        py,
        get("lines")?.as_ref(),
        get("circles")?.as_ref(),
        get("off_plane")?.as_ref(),
    )?;
    let (object, image) = (get("object_points")?, get("image_points")?);
    let (points, image) = match (object, image) {
        // Nothing observed: not an error in a sequence (the frame is flagged).
        (None, None) if elements.is_empty() => (Vec::new(), Vec::new()),
        (o, i) => match read_observed(py, o.as_ref(), i.as_ref(), &elements)? {
            (ObjectArray::Plane(p), image) => (p, image),
            (ObjectArray::Space(_), _) => {
                return Err(to_py_err(
                    py,
                    Error::InvalidValue {
                        arg: Arg::ObjectPoints,
                        problem: "must be (N, 2) plane coordinates in a sequence (points off the plane go in off_plane)".into(),
                    },
                ))
            }
        },
    };
    Ok(FrameData {
        points,
        image,
        elements,
    })
}

fn read_frames(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
    size: (f64, f64),
) -> PyResult<Vec<FrameData>> {
    if frames.is_instance_of::<PyString>() || frames.is_instance_of::<PyDict>() {
        return Err(invalid(
            py,
            "must be a list of dicts (one per frame)".into(),
        ));
    }
    let items = frames
        .try_iter()
        .map_err(|_| invalid(py, "must be a list of dicts (one per frame)".into()))?;
    items
        .enumerate()
        .map(|(i, item)| read_frame(py, &item?, size).map_err(|e| in_frame(py, i, e)))
        .collect()
}

fn views(frames: &[FrameData]) -> Vec<View<'_>> {
    frames
        .iter()
        .map(|f| View {
            object: ObjectPoints::Field {
                points: &f.points,
                elements: &f.elements,
            },
            image: &f.image,
        })
        .collect()
}

/// `smoothness=`: None or a dict {"log_f": std of ln(f_{i+1} / f_i), "rotation": degrees}.
fn read_smoothness(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Smoothness> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Smoothness::default());
    };
    let fail = |problem: String| {
        to_py_err(
            py,
            Error::InvalidOption {
                option: "smoothness",
                problem,
            },
        )
    };
    let d = obj.cast::<PyDict>().map_err(|_| {
        fail(format!(
            "must be None or a dict {{\"log_f\": std of ln(f_(i+1) / f_i), \"rotation\": degrees per frame}}; got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let mut s = Smoothness::default();
    for (k, v) in d.iter() {
        let key = k
            .cast::<PyString>()
            .map(|s| s.to_string())
            .unwrap_or_default();
        match key.as_str() {
            "log_f" => s.log_f = optional_number(py, "smoothness[\"log_f\"]", Some(&v))?,
            "rotation" => {
                s.rotation_deg = optional_number(py, "smoothness[\"rotation\"]", Some(&v))?
            }
            _ => {
                return Err(fail(format!(
                    "has the key {}: its keys are \"log_f\" and \"rotation\"",
                    k.repr()?
                )))
            }
        }
    }
    Ok(s)
}

/// The options shared by both functions.
#[allow(clippy::too_many_arguments)]
fn read_options(
    py: Python<'_>,
    center: Option<&Bound<'_, PyAny>>,
    smoothness: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    principal_point_sigma: Option<&Bound<'_, PyAny>>,
    distortion: Option<&Bound<'_, PyAny>>,
    sigma: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
) -> PyResult<SequenceOptions> {
    let centre = match center.filter(|c| !c.is_none()) {
        Some(c) => CentreModel::from_name(&choice(py, "center", c, "\"shared\"")?)
            .map_err(|e| to_py_err(py, e))?,
        None => CentreModel::Shared,
    };
    let alpha: AlphaModel = read_alpha(py, alpha, None, alpha_sigma, false)?;
    let distortion = match distortion.filter(|d| !d.is_none()) {
        Some(d) => choice(py, "distortion", d, "\"auto\", \"k1\" or \"none\"")?.into_owned(),
        None => DEFAULT_SEQUENCE_DISTORTION.to_string(),
    };
    let distortion = match distortion.as_str() {
        "auto" | "k1" => true,
        "none" => false,
        other => {
            return Err(to_py_err(
                py,
                Error::InvalidOption {
                    option: "distortion",
                    problem: format!("must be \"auto\" (k1 shared, under its prior), \"k1\" (the same) or \"none\" (the pinhole); got {other:?}"),
                },
            ))
        }
    };
    let max = planecam::estimate::MAX_ITERATIONS_LIMIT;
    let opts = SequenceOptions {
        centre,
        smoothness: read_smoothness(py, smoothness)?,
        alpha,
        principal_point_sigma: optional_number(py, "principal_point_sigma", principal_point_sigma)?,
        distortion,
        sigma: optional_number(py, "sigma", sigma)?,
        max_iterations: whole(
            py,
            "max_iterations",
            max_iterations,
            SequenceOptions::default().max_iterations,
            (1, max as i128),
            &format!("a whole number in [1, {max}]"),
        )?,
        ..SequenceOptions::default()
    };
    Ok(opts)
}

/// Stops when Python's signal handlers raise or the progress callback failed.
struct Stop<'a> {
    signals: &'a Signals,
    failed: &'a AtomicBool,
}

impl Interrupt for Stop<'_> {
    fn should_stop(&self) -> bool {
        self.failed.load(Ordering::Relaxed) || self.signals.should_stop()
    }
}

fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

fn rows3<'py>(py: Python<'py>, v: &[nalgebra::Vector3<f64>]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = v.iter().flat_map(|x| x.iter().copied()).collect();
    PyArray1::from_vec(py, flat)
        .reshape([v.len(), 3])
        .map(|a: Bound<'py, PyArray2<f64>>| a.into_any())
        .expect("3 per row")
}

/// A camera over a sequence of frames (see planecam.calibrate_sequence): a dict of arrays.
#[pyfunction]
#[pyo3(signature = (frames, image_size, *, center=None, smoothness=None, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None, sigma=None, max_iterations=None, threads=None, progress=None))]
fn _calibrate_sequence<'py>(
    py: Python<'py>,
    frames: &Bound<'py, PyAny>,
    image_size: &Bound<'py, PyAny>,
    center: Option<&Bound<'py, PyAny>>,
    smoothness: Option<&Bound<'py, PyAny>>,
    alpha: Option<&Bound<'py, PyAny>>,
    alpha_sigma: Option<&Bound<'py, PyAny>>,
    principal_point_sigma: Option<&Bound<'py, PyAny>>,
    distortion: Option<&Bound<'py, PyAny>>,
    sigma: Option<&Bound<'py, PyAny>>,
    max_iterations: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let wh = read_pair(py, Arg::ImageSize, image_size, "a pair (width, height)")?;
    let size = (wh.x, wh.y);
    let opts = read_options(
        py,
        center,
        smoothness,
        alpha,
        alpha_sigma,
        principal_point_sigma,
        distortion,
        sigma,
        max_iterations,
    )?;
    let opts = SequenceOptions {
        threads: read_threads(py, threads)?,
        ..opts
    };
    let data = read_frames(py, frames, size)?;
    let progress: Option<Py<PyAny>> = progress.filter(|p| !p.is_none()).map(Bound::unbind);
    let signals = Signals::default();
    let failed = AtomicBool::new(false);
    let stop = Stop {
        signals: &signals,
        failed: &failed,
    };
    let result = guard(py, "calibrate_sequence", || {
        Ok(py.detach(|| {
            let views = views(&data);
            let mut report = |iteration: usize, cost: f64| {
                if let Some(cb) = &progress {
                    Python::attach(|py| {
                        if let Err(e) = cb.call1(py, (iteration, cost)) {
                            signals.keep(e);
                            failed.store(true, Ordering::Relaxed);
                        }
                    });
                }
            };
            planecam::calibrate_sequence(&views, size, &opts, &mut report, &stop)
        }))
    })?;
    let s = finish(py, &signals, result)?;
    let n = s.f.len();
    let d = PyDict::new(py);
    d.set_item("f", array1(py, &s.f))?;
    let r: Vec<f64> = s
        .rotations
        .iter()
        .flat_map(|m| (0..3).flat_map(move |i| (0..3).map(move |j| m[(i, j)])))
        .collect();
    let r: Bound<'py, PyArray3<f64>> = PyArray1::from_vec(py, r).reshape([n, 3, 3])?;
    d.set_item("R", r)?;
    d.set_item("t", rows3(py, &s.translations))?;
    let rvecs: Vec<nalgebra::Vector3<f64>> = s
        .rotations
        .iter()
        .map(|m| {
            if m.iter().all(|v| v.is_finite()) {
                planecam::rotation::rotation_to_rvec(m)
            } else {
                nalgebra::Vector3::from_element(f64::NAN)
            }
        })
        .collect();
    d.set_item("rvecs", rows3(py, &rvecs))?;
    d.set_item("center", array1(py, s.centre.as_slice()))?;
    d.set_item(
        "principal_point",
        (s.principal_point.x, s.principal_point.y),
    )?;
    d.set_item("alpha", s.alpha)?;
    d.set_item("dist", array1(py, &s.distortion.to_array()))?;
    let std = PyDict::new(py);
    std.set_item("f", array1(py, &s.std_f))?;
    std.set_item("rotation", rows3(py, &s.std_rotation))?;
    std.set_item("center", array1(py, s.std_centre.as_slice()))?;
    std.set_item(
        "principal_point",
        array1(py, s.std_principal_point.as_slice()),
    )?;
    std.set_item("alpha", s.std_alpha)?;
    std.set_item("dist", array1(py, &s.std_distortion))?;
    d.set_item("std", std)?;
    d.set_item("frame_rms", array1(py, &s.frame_rms))?;
    let flagged = PyList::empty(py);
    for f in &s.flagged {
        flagged.append((f.frame, f.reason.clone()))?;
    }
    d.set_item("flagged", flagged)?;
    d.set_item("in_fit", PyArray1::from_vec(py, s.in_fit.clone()))?;
    d.set_item(
        "solved_alone",
        PyArray1::from_vec(py, s.solved_alone.clone()),
    )?;
    d.set_item("pixel_sigma", s.pixel_sigma)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("converged", s.converged)?;
    d.set_item("warnings", s.warnings.clone())?;
    Ok(d)
}

/// The shots of a sequence (see planecam.split_shots): a list of (start, stop).
#[pyfunction]
#[pyo3(signature = (frames, image_size, *, min_frames=None, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None))]
fn _split_shots(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
    image_size: &Bound<'_, PyAny>,
    min_frames: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    principal_point_sigma: Option<&Bound<'_, PyAny>>,
    distortion: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<(usize, usize)>> {
    let wh = read_pair(py, Arg::ImageSize, image_size, "a pair (width, height)")?;
    let size = (wh.x, wh.y);
    let opts = read_options(
        py,
        None,
        None,
        alpha,
        alpha_sigma,
        principal_point_sigma,
        distortion,
        None,
        None,
    )?;
    let min_frames: usize = whole(
        py,
        "min_frames",
        min_frames,
        DEFAULT_MIN_SHOT_FRAMES,
        (1, 1 << 40),
        "a whole number >= 1",
    )?;
    let data = read_frames(py, frames, size)?;
    let signals = Signals::default();
    let result = guard(py, "split_shots", || {
        Ok(py.detach(|| planecam::split_shots(&views(&data), size, &opts, min_frames, &signals)))
    })?;
    let shots = finish(py, &signals, result)?;
    Ok(shots.into_iter().map(|r| (r.start, r.end)).collect())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_calibrate_sequence, m)?)?;
    m.add_function(wrap_pyfunction!(_split_shots, m)?)?;
    m.add("DEFAULT_MIN_SHOT_FRAMES", DEFAULT_MIN_SHOT_FRAMES)?;
    m.add("DEFAULT_SEQUENCE_CENTER", CentreModel::Shared.name())?;
    m.add("DEFAULT_SEQUENCE_DISTORTION", DEFAULT_SEQUENCE_DISTORTION)?;
    m.add(
        "DEFAULT_SEQUENCE_MAX_ITERATIONS",
        SequenceOptions::default().max_iterations,
    )?;
    m.add(
        "DEFAULT_CENTRE_GATE",
        planecam::sequence::DEFAULT_CENTRE_GATE,
    )?;
    m.add(
        "DEFAULT_RESIDUAL_GATE",
        planecam::sequence::DEFAULT_RESIDUAL_GATE,
    )?;
    Ok(())
}
