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

use nalgebra::{Matrix3, Vector2, Vector3};

use super::options::{check, modes, CalibrateOptions};
use super::outliers::all_residuals;
use super::refinement::Fit;
use super::refinement::{pose_left_out, refine_rejecting};
use super::result::Calibration;
use super::start::{calibration_start, StartMethod, StartOptions};
use super::uncertainty::spread;
use super::views::prepare_views;
use crate::camera::Camera;
use crate::error::Result;
use crate::interrupt::Interrupt;
use crate::observations::View;
use crate::refine::Pose;

/// The largest ratio between the f of Zhang's closed form and that of eq. (10) at the image
/// centre below which only Zhang's start is refined.
pub const SECOND_START_F_RATIO: f64 = 1.25;

/// A pose of the closed-form start.
fn pose((rotation, translation): (Matrix3<f64>, Vector3<f64>)) -> Pose {
    Pose {
        rotation,
        translation,
    }
}

/// The joint refinement (with the outlier rounds) from a start: the camera and per view its
/// pose (`None` for views without one).
#[allow(clippy::too_many_arguments)]
fn refine_from(
    camera: Camera,
    poses: Vec<Option<Pose>>,
    plane_views: &[super::views::PlaneView],
    modes: crate::refine::Modes,
    opts: &CalibrateOptions,
    interrupt: &dyn Interrupt,
    warnings: &mut Vec<String>,
) -> Result<Fit> {
    let mut camera = camera;
    if let Some(a) = opts.alpha.known() {
        camera.intrinsics.alpha = a;
    }
    refine_rejecting(plane_views, camera, poses, modes, opts, interrupt, warnings)
}

/// The mean squared residual (px^2) of a fit over the points it used.
fn mean_cost(fit: &Fit, plane_views: &[super::views::PlaneView]) -> f64 {
    let residuals = all_residuals(&fit.camera, &fit.poses, plane_views);
    let (mut sum, mut n) = (0.0, 0usize);
    for (i, idx, _, _) in &fit.active.views {
        for &j in idx {
            sum += residuals[*i][j].norm_squared();
            n += 1;
        }
    }
    if n == 0 {
        f64::INFINITY
    } else {
        sum / n as f64
    }
}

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
    let mut fit = refine_from(
        Camera::pinhole(start.intrinsics),
        start.poses.iter().map(|p| p.map(pose)).collect(),
        &plane_views,
        modes,
        opts,
        interrupt,
        &mut warnings,
    )?;
    // A closed form that depends on its worst views (the homographies of small, distant boards
    // are mostly noise and pull Zhang's conic far off) must not decide the answer: where the
    // start from eq. (10) with the principal point at the image centre disagrees with it on f
    // by more than SECOND_START_F_RATIO, both are refined and the lower cost is kept.
    let mut start = start;
    let disagree = start.centre_f.is_some_and(|f| {
        let ratio = f / start.intrinsics.f;
        !(ratio.max(1.0 / ratio) <= SECOND_START_F_RATIO)
    });
    if opts.principal_point.is_none() && start.method == StartMethod::Zhang && disagree {
        let centre = crate::camera::principal_point_from_image_size(image_size.x, image_size.y)?;
        let other = calibration_start(
            &plane_views,
            image_size,
            &StartOptions {
                principal_point: Some(centre),
                fix_alpha: opts.alpha.known(),
                degeneracy_tol: opts.degeneracy_tol,
            },
        );
        if let Ok(mut other) = other {
            // As OpenCV's initialisation: the principal point held at the centre first,
            // then free from there.
            let mut other_warnings = Vec::new();
            let mut held = modes;
            held.0[2] = crate::refine::Mode::Fixed;
            held.0[3] = crate::refine::Mode::Fixed;
            let first = refine_from(
                Camera::pinhole(other.intrinsics),
                other.poses.iter().map(|p| p.map(pose)).collect(),
                &plane_views,
                held,
                opts,
                interrupt,
                &mut Vec::new(),
            )?;
            let alt = refine_from(
                first.camera,
                first.poses.clone(),
                &plane_views,
                modes,
                opts,
                interrupt,
                &mut other_warnings,
            )?;
            let (a, b) = (mean_cost(&fit, &plane_views), mean_cost(&alt, &plane_views));
            if b < a {
                warnings = start.warnings.clone();
                warnings.extend(other_warnings);
                warnings.push(format!(
                    "Zhang's closed form started at f = {:.1} px and refined to an RMS of {:.3} px; \
                     the start from eq. (10) at the image centre (f = {:.1} px), refined with \
                     the principal point held there and then free, reached {:.3} px and is \
                     kept: some views' homographies are mostly noise (small or distant \
                     boards)",
                    start.intrinsics.f,
                    a.sqrt(),
                    other.intrinsics.f,
                    b.sqrt()
                ));
                other.method = StartMethod::Eq10Centre;
                fit = alt;
                start = other;
            }
        }
    }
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
