//! Python bindings of the planecam core: array conversion (`convert`), GIL release and
//! keyword arguments (`options`), error mapping (`errors`), one module per job. No geometry
//! here: every number is computed by the `planecam` crate. This file only declares the
//! modules and registers their functions and classes in the `_planecam` module.

// Python functions take their keyword arguments one by one, as Python callers see them.
#![allow(clippy::too_many_arguments)]

mod batch;
mod calibrate;
mod camera;
mod convert;
mod elements;
mod errors;
mod estimate;
mod experiment;
mod frames;
mod geometry;
mod options;
mod overlap;
mod result;
mod robust;
mod robust_frames;
mod sequence;
mod solve;

use pyo3::prelude::*;

#[pymodule]
fn _planecam(m: &Bound<'_, PyModule>) -> PyResult<()> {
    estimate::register(m)?;
    camera::register(m)?;
    solve::register(m)?;
    experiment::register(m)?;
    geometry::register(m)?;
    batch::register(m)?;
    frames::register(m)?;
    robust::register(m)?;
    robust_frames::register(m)?;
    calibrate::register(m)?;
    sequence::register(m)?;
    m.add("DEFAULT_DEGENERACY_TOL", planecam::DEFAULT_DEGENERACY_TOL)?;
    m.add("DEFAULT_PLANARITY_TOL", planecam::DEFAULT_PLANARITY_TOL)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
