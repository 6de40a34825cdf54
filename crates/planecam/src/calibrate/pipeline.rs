//! The calibration as a whole ([`calibrate`]): the checks, the closed-form start
//! ([`super::start`]), the joint maximum-likelihood refinement of the shared intrinsics and
//! every view's pose with the optional outlier rounds ([`super::refinement`], the engine
//! [`crate::refine::refine`], one [`crate::refine::ViewData`] per view), residuals, flagged
//! views and corners ([`super::outliers`]), and two uncertainty estimates
//! ([`super::uncertainty`]):
//!
//!
//! - **noise**: the covariance of white pixel noise propagated through the solution,
//!   s^2 (J^T J)^-1 ([`crate::refine::covariance`]), with s^2 the residual variance over
//!   2N - p degrees of freedom (N points, p = free intrinsics + 6 per view);
//! - **jackknife over views**: the calibration is repeated with each view left out in turn
//!   (warm-started from the full solution) and the spread of those V solutions gives
//!   C_J = (V - 1) / V sum_i (theta_(i) - theta_bar)(theta_(i) - theta_bar)^T (Quenouille,
//!   Tukey; Efron & Stein 1981). It sees what white noise does not: errors that are shared by
//!   the points of one view (blur, a bent board, a detector bias, model error that differs
//!   with the board's position).
//!
//! Which one the result reports is [`super::Uncertainty`]; see its documentation for the default
//! and the measurement behind it.

use nalgebra::Vector2;

use super::options::{check, modes, CalibrateOptions};
use super::outliers::all_residuals;
use super::refinement::{pose_left_out, refine_rejecting};
use super::result::Calibration;
use super::start::{calibration_start, StartOptions};
use super::uncertainty::spread;
use super::views::prepare_views;
use crate::camera::Camera;
use crate::error::Result;
use crate::interrupt::Interrupt;
use crate::observations::View;
use crate::refine::Pose;

/// Calibrates one camera from several views of a plane (see the module docs). `image_size` is
/// (width, height) in pixels. `interrupt` is asked between refinement steps
/// ([`crate::refine::refine_interruptible`]; pass [`crate::interrupt::Never`] when there is no
/// way to stop): `Err(Error::Interrupted)` when it says stop.
pub fn calibrate(
    views: &[View<'_>],
    image_size: Vector2<f64>,
    opts: &CalibrateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Calibration> {
    check(opts)?;
    let plane_views = prepare_views(views, opts.planarity_tol)?;
    let start = calibration_start(
        &plane_views,
        image_size,
        &StartOptions {
            principal_point: opts.principal_point,
            fix_alpha: opts.alpha.known(),
            degeneracy_tol: opts.degeneracy_tol,
        },
    )?;
    let modes = modes(opts);
    let mut warnings = start.warnings.clone();
    let mut camera = Camera::pinhole(start.intrinsics);
    if let Some(a) = opts.alpha.known() {
        camera.intrinsics.alpha = a;
    }
    let poses: Vec<Option<Pose>> = start
        .poses
        .iter()
        .map(|p| {
            p.map(|(rotation, translation)| Pose {
                rotation,
                translation,
            })
        })
        .collect();
    let mut fit = refine_rejecting(
        &plane_views,
        camera,
        poses,
        modes,
        opts,
        interrupt,
        &mut warnings,
    )?;
    if !fit.converged {
        warnings.push(format!(
            "the refinement stopped at max_iterations = {} before converging",
            opts.max_iterations
        ));
    }
    pose_left_out(&plane_views, &mut fit, opts.max_iterations, interrupt)?;

    // Final residuals over all views (used or not), statistics over the points used.
    let camera = fit.camera;
    let residuals = all_residuals(&camera, &fit.poses, &plane_views);
    let view_rms: Vec<f64> = residuals
        .iter()
        .map(|e| (e.iter().map(|e| e.norm_squared()).sum::<f64>() / e.len() as f64).sqrt())
        .collect();
    let n = fit.active.points();
    let used_cost: f64 = fit
        .active
        .views
        .iter()
        .map(|(i, idx, _, _)| {
            idx.iter()
                .map(|&j| residuals[*i][j].norm_squared())
                .sum::<f64>()
        })
        .sum();
    let rms = (used_cost / n as f64).sqrt();
    let pose_list: Vec<Pose> = fit
        .active
        .views
        .iter()
        .map(|v| fit.poses[v.0].expect("active views have poses"))
        .collect();
    let spread = spread(
        &fit.active,
        modes,
        &camera,
        &pose_list,
        used_cost,
        opts.uncertainty,
        opts.max_iterations,
        interrupt,
        &mut warnings,
    )?;
    Ok(Calibration {
        camera,
        model: opts.model,
        poses: fit
            .poses
            .iter()
            .zip(&plane_views)
            .map(|(p, v)| {
                p.map(|p| {
                    let (rotation, translation) = v.pose_to_user(&p.rotation, &p.translation);
                    Pose {
                        rotation,
                        translation,
                    }
                })
            })
            .collect(),
        residuals,
        view_rms,
        rms,
        covariance: spread.covariance,
        covariance_noise: spread.noise,
        covariance_jackknife: spread.jackknife,
        uncertainty: opts.uncertainty,
        sigma: spread.sigma,
        dof: spread.dof,
        flagged_views: fit.flagged_views,
        flagged_points: fit.flagged_points,
        rejected: fit.rejected,
        failed: start.failed.clone(),
        start,
        iterations: fit.iterations,
        converged: fit.converged,
        warnings,
    })
}

#[cfg(test)]
mod tests;
