//! The end of every single-view estimate: the fit from a start ([`super::fit`]), its
//! validity, covariance ([`super::covariance`]) and warnings, as one [`Estimate`]; over plane
//! points and, for a field, lines, circles and points off the plane.

use nalgebra::Vector2;

use super::covariance::covariance_matrix;
use super::fit::{fit, keep_valid};
use super::options::EstimateOptions;
use super::result::{Estimate, Start};
use super::warnings::determination;
use crate::camera::Camera;
use crate::error::Result;
use crate::interrupt::Interrupt;
use crate::observations::Elements;
use crate::refine::{Modes, Pose, ViewData};

/// Refines from a start and computes the covariance, estimating the pixel noise where it is not
/// given (see the module docs of [`super`]).
pub(crate) fn finish(
    (camera, pose, start): (Camera, Pose, Start),
    (modes, covariance_modes): (Modes, Modes),
    (object, image, elements): (&[Vector2<f64>], &[Vector2<f64>], &[Elements]),
    opts: &EstimateOptions,
    mut warnings: Vec<String>,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    let views = [ViewData { object, image }];
    // The observations: points (on the plane or off it) and curve pixels; the RMS error is
    // over them (a point's error its distance to its projection, a curve pixel's its distance
    // to the projected curve).
    let n = (object.len()
        + elements
            .iter()
            .map(|e| e.residuals() - e.off_plane.len())
            .sum::<usize>()) as f64;
    let mut fitted = fit(&views, elements, (camera, pose), modes, opts, interrupt)?;
    let fell_back = keep_valid(
        &mut fitted,
        (camera, pose),
        &views,
        elements,
        modes,
        &mut warnings,
    )?;
    if opts.refine && !fitted.converged && !fell_back {
        warnings.push(format!(
            "the refinement did not converge in {} iterations",
            opts.max_iterations
        ));
    }
    let covariance = covariance_matrix(
        &views,
        elements,
        &fitted,
        (modes, covariance_modes),
        &mut warnings,
    );
    determination(&fitted.camera, &covariance, &modes, opts, &mut warnings);
    let (camera, pose) = (fitted.camera, fitted.pose);
    Ok(Estimate {
        intrinsics: camera.intrinsics,
        distortion: camera.distortion,
        rotation: pose.rotation,
        translation: pose.translation,
        covariance,
        modes: covariance_modes,
        pixel_sigma: fitted.sigma.unwrap_or(f64::NAN),
        reprojection_rms: (fitted.cost / n).sqrt(),
        iterations: fitted.iterations,
        converged: fitted.converged,
        start,
        warnings,
        plane: None,
        element_residuals: Vec::new(),
    })
}
