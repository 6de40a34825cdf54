//! `_estimate_batch`: `estimate` over many frames (`planecam::batch::estimate_batch`; the
//! threads, the rounds and the per-frame errors live in the core). Conversion only: the
//! options are read once as `estimate` reads them, each frame's dict as `estimate` reads its
//! observations, and the results are written as columns. `planecam.estimate_batch`
//! (python/planecam/_batch.py) wraps the object returned here. The frames' reading, the
//! solving without the GIL and the columns are shared with `_estimate_robust_batch`
//! (`robust_frames.rs`).
//!
//! Which problems raise and which stay in a frame's row: the list itself (not a list, empty),
//! the options and a frame that is not a dict or has an unknown key raise (naming the frame);
//! everything inside a frame's arrays (shapes, counts, NaN, degenerate or unsolvable
//! configurations) is that frame's status and message.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use planecam::batch::{Frame, Status, MAX_THREADS};
use planecam::estimate::PARAM_NAMES;
use planecam::{Arg, Error, Estimate};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyString, PyType};

use crate::errors::to_py_err;
use crate::estimate::{estimate_options, read_frame, PyEstimate};
use crate::options::{finish, guard, read_threads, Given, Signals};
use crate::overlap::{read_and_solve, Solve};

static PLANECAM_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The keys a frame's dict may have: `estimate`'s observation arguments.
const FRAME_KEYS: [&str; 5] = [
    "object_points",
    "image_points",
    "lines",
    "circles",
    "off_plane",
];

/// One frame's outcome: its result, or its status and the error the single call raises.
pub(crate) type Outcome<T> = Result<T, (Status, PyErr)>;

/// The results of `_estimate_batch`: per frame the estimate or the error (`frame(i)`), and
/// all of them as columns (`columns()`).
#[pyclass(frozen, name = "_EstimateBatch", module = "planecam._planecam")]
pub struct PyEstimateBatch {
    outcomes: Vec<Outcome<Estimate>>,
}

/// Frame `index` is not a dict of the frame keys.
fn invalid_frame(py: Python<'_>, index: usize, problem: String) -> PyErr {
    to_py_err(
        py,
        Error::InvalidElement {
            arg: Arg::Frames,
            index,
            problem,
        },
    )
}

fn invalid_frames(py: Python<'_>, problem: String) -> PyErr {
    to_py_err(
        py,
        Error::InvalidValue {
            arg: Arg::Frames,
            problem,
        },
    )
}

fn repr(obj: &Bound<'_, PyAny>) -> String {
    obj.repr().map_or_else(|_| "?".into(), |r| r.to_string())
}

/// Which batch reads the frames: its name and the single call's (for the messages), and
/// whether a frame may carry `image_size` (then equal to the batch's, this one).
pub(crate) struct FrameReader {
    pub batch: &'static str,
    pub single: &'static str,
    pub image_size: Option<Option<(f64, f64)>>,
}

impl FrameReader {
    /// A frame's `image_size`: None, or the batch's own (the options are shared).
    fn check_image_size(
        &self,
        py: Python<'_>,
        index: usize,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let Some(shared) = self.image_size else {
            return Ok(());
        };
        if value.is_none() {
            return Ok(());
        }
        let given = crate::convert::read_pair(py, Arg::ImageSize, value, "a pair (width, height)")
            .ok()
            .map(|p| (p.x, p.y));
        if given.is_some() && given == shared {
            return Ok(());
        }
        let batch = shared.map_or_else(|| "None".to_string(), |(w, h)| format!("({w}, {h})"));
        Err(invalid_frame(
            py,
            index,
            format!(
                "has image_size {}, not the batch's image_size {batch}: every frame is solved with the batch's principal point and options; pass image_size=(width, height) to {} for frames of that size (one call per image size)",
                repr(value),
                self.batch
            ),
        ))
    }

    /// The frames' dicts, to be read one after the other ([`Frames::next_frame`]) as the
    /// single call reads its observations; an error now if `frames` is not a list.
    pub(crate) fn open<'r, 'py>(
        &'r self,
        py: Python<'py>,
        frames: &Bound<'py, PyAny>,
    ) -> PyResult<Frames<'r, 'py>> {
        let keys = if self.image_size.is_some() {
            format!("{}, image_size", FRAME_KEYS.join(", "))
        } else {
            FRAME_KEYS.join(", ")
        };
        let not_a_list = || {
            invalid_frames(
                py,
                format!(
                    "must be a list of frames, each a dict of what {} takes ({keys})",
                    self.single
                ),
            )
        };
        if frames.is_instance_of::<PyString>() || frames.is_instance_of::<PyDict>() {
            return Err(not_a_list());
        }
        let items = frames.try_iter().map_err(|_| not_a_list())?;
        let planecam_error = PLANECAM_ERROR
            .import(py, "planecam._errors", "PlanecamError")?
            .clone();
        Ok(Frames {
            reader: self,
            py,
            items,
            planecam_error,
            keys,
            index: 0,
        })
    }
}

/// A batch's frames being read (see [`FrameReader::open`]).
pub(crate) struct Frames<'r, 'py> {
    reader: &'r FrameReader,
    py: Python<'py>,
    items: Bound<'py, pyo3::types::PyIterator>,
    planecam_error: Bound<'py, PyType>,
    keys: String,
    index: usize,
}

impl Frames<'_, '_> {
    /// The next frame (`None` after the last): a frame's own problem is its outcome (Err), a
    /// frame that is not a dict of known keys raises.
    fn next_frame(&mut self) -> PyResult<Option<PyResult<Frame>>> {
        let (py, keys) = (self.py, &self.keys);
        let Some(item) = self.items.next() else {
            return Ok(None);
        };
        let item = item?;
        let i = self.index;
        self.index += 1;
        let dict = item.cast::<PyDict>().map_err(|_| {
            invalid_frame(
                py,
                i,
                format!(
                    "must be a dict of what {} takes ({keys}); got {}",
                    self.reader.single,
                    item.get_type()
                        .name()
                        .map_or_else(|_| "?".into(), |n| n.to_string())
                ),
            )
        })?;
        let mut given: [Option<Bound<'_, PyAny>>; 5] = Default::default();
        for (key, value) in dict.iter() {
            let name = key.cast::<PyString>().ok().and_then(|k| k.to_cow().ok());
            if self.reader.image_size.is_some() && name.as_deref() == Some("image_size") {
                self.reader.check_image_size(py, i, &value)?;
                continue;
            }
            match name.and_then(|k| FRAME_KEYS.iter().position(|n| *n == k)) {
                Some(s) => given[s] = Some(value),
                None => {
                    return Err(invalid_frame(
                        py,
                        i,
                        format!(
                            "has the key {}, which {} does not take per frame: a frame's keys are {keys} (the options are shared by all frames)",
                            repr(&key),
                            self.reader.batch,
                        ),
                    ))
                }
            }
        }
        let [object_points, image_points, lines, circles, off_plane] = &given;
        let frame = read_frame(
            py,
            object_points.as_ref(),
            image_points.as_ref(),
            lines.as_ref(),
            circles.as_ref(),
            off_plane.as_ref(),
        );
        match frame {
            Err(e) if !e.is_instance(py, &self.planecam_error) => Err(e),
            other => Ok(Some(other)),
        }
    }
}

/// The frames (a frame's own problem an Err, status `invalid_input`; `check` may make it one)
/// solved by `solve` without the GIL: read in chunks with the GIL while the chunks already read
/// are solved ([`read_and_solve`]), Ctrl-C asked between rounds; a frame's error as `error`
/// raises it. An empty list is the core's error for an empty batch (`solve` on no frames).
pub(crate) fn solve_frames<T: Send>(
    py: Python<'_>,
    mut frames: Frames<'_, '_>,
    check: &dyn Fn(Frame) -> PyResult<Frame>,
    solve: &Solve<'_, Frame, planecam::Result<T>>,
    error: impl Fn(Error) -> PyErr,
) -> PyResult<Vec<Outcome<T>>> {
    let mut slots: Vec<Option<PyErr>> = Vec::new();
    let mut read = |k: usize| -> PyResult<Option<Vec<Frame>>> {
        let mut good = Vec::new();
        for _ in 0..k {
            match frames.next_frame()? {
                None if good.is_empty() => return Ok(None),
                None => break,
                Some(frame) => match frame.and_then(check) {
                    Ok(frame) => {
                        slots.push(None);
                        good.push(frame);
                    }
                    Err(e) => slots.push(Some(e)),
                },
            }
        }
        Ok(Some(good))
    };
    // Ctrl-C is honoured between rounds of frames (planecam::interrupt).
    let signals = Signals::default();
    let result = read_and_solve(py, &signals, &mut read, solve)?;
    let solved = finish(py, &signals, result)?;
    if slots.is_empty() {
        let e = solve(&[], &planecam::interrupt::Never);
        return Err(to_py_err(py, e.err().unwrap_or(Error::Interrupted)));
    }
    let mut solved = solved.into_iter().flatten();
    Ok(slots
        .into_iter()
        .map(|slot| match slot {
            Some(e) => Err((Status::InvalidInput, e)),
            None => match solved
                .next()
                .expect("the core returns one outcome per frame")
            {
                Ok(r) => Ok(r),
                Err(e) => Err((Status::from(e.kind()), error(e))),
            },
        })
        .collect())
}

/// Frame `i`'s outcome: its result, the error it raises, or an `IndexError`.
pub(crate) fn frame_of<'a, T>(
    py: Python<'_>,
    outcomes: &'a [Outcome<T>],
    i: usize,
) -> PyResult<&'a T> {
    match outcomes.get(i) {
        Some(Ok(r)) => Ok(r),
        Some(Err((_, err))) => Err(err.clone_ref(py)),
        None => Err(PyIndexError::new_err(format!(
            "frame {i} is out of range: the batch has {} frames",
            outcomes.len()
        ))),
    }
}

/// `estimate` on every frame of `frames` (a list of dicts of its observation arguments) with
/// the same options, on `threads` threads (None: all cores); see planecam.estimate_batch.
#[pyfunction]
#[pyo3(signature = (frames, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None, distortion_sigma=None, fix_alpha=None, refine=Given::ABSENT, sigma=None, max_iterations=None, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT, threads=None))]
#[pyo3(
    text_signature = "(frames, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, principal_point_sigma=None, distortion=None, distortion_sigma=None, fix_alpha=None, refine=True, sigma=None, max_iterations=100, degeneracy_tol=1e-06, planarity_tol=0.0001, threads=None)"
)]
fn _estimate_batch(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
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
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyEstimateBatch> {
    guard(py, "estimate_batch", || {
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
        let threads = read_threads(py, threads)?;
        let reader = FrameReader {
            batch: "estimate_batch",
            single: "estimate",
            image_size: None,
        };
        let outcomes = solve_frames(
            py,
            reader.open(py, frames)?,
            &Ok,
            &|good, interrupt| planecam::estimate_batch(good, pp, &opts, threads, interrupt),
            |e| to_py_err(py, e),
        )?;
        Ok(PyEstimateBatch { outcomes })
    })
}

#[pymethods]
impl PyEstimateBatch {
    fn __len__(&self) -> usize {
        self.outcomes.len()
    }

    /// Frame `i`'s result: the `Estimate` the single `estimate` call returns, or the error it
    /// raises.
    fn frame(&self, py: Python<'_>, i: usize) -> PyResult<PyEstimate> {
        frame_of(py, &self.outcomes, i).map(|e| PyEstimate { inner: e.clone() })
    }

    /// The results as columns: f, alpha, pixel_sigma, rms (T,), K, R (T, 3, 3), t, rvecs
    /// (T, 3), dist (T, 5), principal_point (T, 2), converged (T,) bool, iterations (T,),
    /// std {name: (T,)}, status and message (lists of T strings); NaN rows for failed frames.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        estimate_columns(py, self.outcomes.iter().map(|o| o.as_ref()))
    }
}

/// The columns of `estimate_batch` (see `PyEstimateBatch::columns`) from each frame's estimate
/// or status and error.
pub(crate) fn estimate_columns<'py, 'a>(
    py: Python<'py>,
    outcomes: impl ExactSizeIterator<Item = Result<&'a Estimate, &'a (Status, PyErr)>>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = outcomes.len();
    let nan = f64::NAN;
    let mut f = Array1::from_elem(n, nan);
    let mut alpha = Array1::from_elem(n, nan);
    let mut rms = Array1::from_elem(n, nan);
    let mut pixel_sigma = Array1::from_elem(n, nan);
    let mut k = Array3::from_elem((n, 3, 3), nan);
    let mut r = Array3::from_elem((n, 3, 3), nan);
    let mut t = Array2::from_elem((n, 3), nan);
    let mut rvecs = Array2::from_elem((n, 3), nan);
    let mut dist = Array2::from_elem((n, 5), nan);
    let mut pp = Array2::from_elem((n, 2), nan);
    let mut std = Array2::from_elem((PARAM_NAMES.len(), n), nan);
    let mut converged = Array1::from_elem(n, false);
    let mut iterations = Array1::<i64>::from_elem(n, -1);
    let status = PyList::empty(py);
    let message = PyList::empty(py);
    for (i, outcome) in outcomes.enumerate() {
        match outcome {
            Ok(e) => {
                f[i] = e.intrinsics.f;
                alpha[i] = e.intrinsics.alpha;
                rms[i] = e.reprojection_rms;
                pixel_sigma[i] = e.pixel_sigma;
                let km = e.intrinsics.k();
                let rv = e.rvec();
                for a in 0..3 {
                    for b in 0..3 {
                        k[(i, a, b)] = km[(a, b)];
                        r[(i, a, b)] = e.rotation[(a, b)];
                    }
                    t[(i, a)] = e.translation[a];
                    rvecs[(i, a)] = rv[a];
                }
                for (j, d) in e.distortion.to_array().into_iter().enumerate() {
                    dist[(i, j)] = d;
                }
                pp[(i, 0)] = e.intrinsics.cx;
                pp[(i, 1)] = e.intrinsics.cy;
                for (j, s) in e.std().into_iter().enumerate() {
                    std[(j, i)] = s;
                }
                converged[i] = e.converged;
                iterations[i] = e.iterations as i64;
                status.append(Status::Ok.name())?;
                message.append("")?;
            }
            Err((s, err)) => {
                status.append(s.name())?;
                message.append(err.value(py).str()?)?;
            }
        }
    }
    let d = PyDict::new(py);
    d.set_item("f", f.into_pyarray(py))?;
    d.set_item("alpha", alpha.into_pyarray(py))?;
    d.set_item("K", k.into_pyarray(py))?;
    d.set_item("R", r.into_pyarray(py))?;
    d.set_item("t", t.into_pyarray(py))?;
    d.set_item("rvecs", rvecs.into_pyarray(py))?;
    d.set_item("dist", dist.into_pyarray(py))?;
    d.set_item("principal_point", pp.into_pyarray(py))?;
    d.set_item("rms", rms.into_pyarray(py))?;
    d.set_item("pixel_sigma", pixel_sigma.into_pyarray(py))?;
    d.set_item("converged", converged.into_pyarray(py))?;
    d.set_item("iterations", iterations.into_pyarray(py))?;
    let stds = PyDict::new(py);
    for (j, name) in PARAM_NAMES.iter().enumerate() {
        stds.set_item(*name, std.row(j).to_owned().into_pyarray(py))?;
    }
    d.set_item("std", stds)?;
    d.set_item("status", status)?;
    d.set_item("message", message)?;
    Ok(d)
}

/// Registers `_estimate_batch` and its result class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimateBatch>()?;
    m.add_function(wrap_pyfunction!(_estimate_batch, m)?)?;
    m.add("MAX_THREADS", MAX_THREADS)
}
