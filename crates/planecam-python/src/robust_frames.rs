//! `_estimate_robust_batch`: `estimate_robust` over many frames
//! (`planecam::batch::estimate_robust_batch`), as `_estimate_batch` (`frames.rs`) does for
//! `estimate`. Conversion only: the options are read once by `estimate_robust`'s own reader
//! (`robust::robust_options`), each frame's dict as `estimate_robust` reads its observations
//! (`min_inliers` beyond a frame's elements is that frame's error, as the single call's), and
//! the results are written as `estimate_batch`'s columns with `n_inliers`.
//! `planecam.estimate_robust_batch` (python/planecam/_batch.py) wraps the object returned here.
//! No `scores`: they are per point, and the core's batch samples without them.

use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use planecam::batch::Frame;
use planecam::RobustEstimate;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_py_err;
use crate::frames::{estimate_columns, frame_of, solve_frames, FrameReader, Outcome};
use crate::options::{guard, read_threads, Given};
use crate::robust::{robust_err, robust_options, PyRobustEstimate};

/// The results of `_estimate_robust_batch`: per frame the robust estimate or the error
/// (`frame(i)`), and all of them as columns (`columns()`).
#[pyclass(frozen, name = "_EstimateRobustBatch", module = "planecam._planecam")]
pub struct PyEstimateRobustBatch {
    outcomes: Vec<Outcome<RobustEstimate>>,
}

/// `estimate_robust` on every frame of `frames` (a list of dicts of its observation
/// arguments) with the same options, on `threads` threads (None: all cores); see
/// planecam.estimate_robust_batch.
#[pyfunction]
#[pyo3(signature = (frames, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, threshold=Given::ABSENT, confidence=Given::ABSENT, max_iterations=None, seed=None, fix_alpha=None, f_range=None, alpha_range=None, min_inliers=None, local_optimization=Given::ABSENT, sigma=None, refine_iterations=None, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT, threads=None))]
#[pyo3(
    text_signature = "(frames, principal_point=None, image_size=None, *, alpha=None, alpha_sigma=None, threshold=3.0, confidence=0.9999, max_iterations=100000, seed=None, fix_alpha=None, f_range=None, alpha_range=(0.5, 2.0), min_inliers=8, local_optimization=True, sigma=None, refine_iterations=100, degeneracy_tol=1e-06, planarity_tol=0.0001, threads=None)"
)]
fn _estimate_robust_batch(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    alpha: Option<&Bound<'_, PyAny>>,
    alpha_sigma: Option<&Bound<'_, PyAny>>,
    threshold: Given<'_>,
    confidence: Given<'_>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    fix_alpha: Option<&Bound<'_, PyAny>>,
    f_range: Option<&Bound<'_, PyAny>>,
    alpha_range: Option<&Bound<'_, PyAny>>,
    min_inliers: Option<&Bound<'_, PyAny>>,
    local_optimization: Given<'_>,
    sigma: Option<&Bound<'_, PyAny>>,
    refine_iterations: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyEstimateRobustBatch> {
    guard(py, "estimate_robust_batch", || {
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
        let (opts, pp, size) = args.with_principal_point(py, principal_point, image_size)?;
        let threads = read_threads(py, threads)?;
        let reader = FrameReader {
            batch: "estimate_robust_batch",
            single: "estimate_robust",
            image_size: Some(size),
        };
        let check = |frame: Frame| -> PyResult<Frame> {
            args.check_support(&frame).map_err(|e| to_py_err(py, e))?;
            Ok(frame)
        };
        let outcomes = solve_frames(
            py,
            reader.open(py, frames)?,
            &check,
            &|good, interrupt| {
                planecam::batch::estimate_robust_batch(good, pp, &opts, threads, interrupt)
            },
            |e| robust_err(py, e),
        )?;
        Ok(PyEstimateRobustBatch { outcomes })
    })
}

#[pymethods]
impl PyEstimateRobustBatch {
    fn __len__(&self) -> usize {
        self.outcomes.len()
    }

    /// Frame `i`'s result: the `RobustEstimate` the single `estimate_robust` call returns, or
    /// the error it raises.
    fn frame(&self, py: Python<'_>, i: usize) -> PyResult<PyRobustEstimate> {
        frame_of(py, &self.outcomes, i).map(|r| PyRobustEstimate { inner: r.clone() })
    }

    /// The columns of `_EstimateBatch.columns`, and n_inliers (T,) (-1 for failed frames).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = estimate_columns(
            py,
            self.outcomes
                .iter()
                .map(|o| o.as_ref().map(|r| &r.estimate)),
        )?;
        let n_inliers: Array1<i64> = self
            .outcomes
            .iter()
            .map(|o| o.as_ref().map_or(-1, |r| r.n_inliers as i64))
            .collect();
        d.set_item("n_inliers", n_inliers.into_pyarray(py))?;
        Ok(d)
    }
}

/// Registers `_estimate_robust_batch` and its result class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimateRobustBatch>()?;
    m.add_function(wrap_pyfunction!(_estimate_robust_batch, m)?)
}
