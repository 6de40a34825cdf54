//! The covariance of a single-view estimate: the inverse of J^T W J at the solution, W = 1 / s^2
//! on the pixel residuals and the priors' information on the parameters under a prior (see
//! [`super`]); NaN, with a warning saying why, where it is undetermined.

use super::fit::Fitted;
use super::noise::NOISE_FLOOR;
use super::result::Mat15;
use crate::observations::Elements;
use crate::refine::{covariance, Covariance, Mode, Modes, Problem, ViewData};

/// The 15 x 15 covariance (intrinsics, then pose) of a one-view refinement covariance.
fn full(c: &Covariance) -> Mat15 {
    let mut m = Mat15::zeros();
    m.fixed_view_mut::<9, 9>(0, 0).copy_from(&c.intrinsics);
    m.fixed_view_mut::<6, 6>(9, 9).copy_from(&c.poses[0]);
    m.fixed_view_mut::<9, 6>(0, 9).copy_from(&c.cross[0]);
    m.fixed_view_mut::<6, 9>(9, 0)
        .copy_from(&c.cross[0].transpose());
    m
}

/// The covariance at the fit's solution with `covariance_modes` (those of the fit, `modes`,
/// or with undetermined distortion under its prior), scaled by the fit's pixel noise.
pub(crate) fn covariance_matrix(
    views: &[ViewData<'_>],
    elements: &[Elements],
    fitted: &Fitted,
    (modes, covariance_modes): (Modes, Modes),
    warnings: &mut Vec<String>,
) -> Mat15 {
    let n = views[0].object.len();
    let has_prior = modes.0.iter().any(Mode::has_prior);
    let (camera, pose) = (&fitted.camera, &fitted.pose);
    let floor = NOISE_FLOOR;
    match fitted.sigma {
        Some(s) => match fitted
            .last
            .as_ref()
            .filter(|r| {
                !has_prior
                    && covariance_modes == modes
                    && r.camera == *camera
                    && r.poses[0] == *pose
            })
            .map(|r| {
                r.covariance(&Problem::new(views, fitted.held, 1.0).with_elements(elements))
                    .map(|c| c.scaled(s.max(floor).powi(2)))
            })
            .unwrap_or_else(|| {
                covariance(
                    &Problem::new(views, covariance_modes, s.max(floor)).with_elements(elements),
                    camera,
                    &[*pose],
                )
            }) {
            Some(c) => full(&c),
            None => {
                warnings.push("J^T J is singular at the solution: the parameters are not all determined; std is NaN".into());
                Mat15::from_element(f64::NAN)
            }
        },
        None => {
            let mut message = format!(
                "{n} points leave no degrees of freedom to estimate the pixel noise: std and covariance are NaN; pass sigma (pixels) to get them"
            );
            // What the priors alone imply: the covariance with a negligible pixel noise
            // (1e-3 px; smaller ones make the information matrix too ill-conditioned to invert).
            if has_prior {
                if let Some(c) = covariance(
                    &Problem::new(views, covariance_modes, 1e-3).with_elements(elements),
                    camera,
                    &[*pose],
                ) {
                    message.push_str(&format!(
                        "; the priors alone (without pixel noise) give std(f) = {:.1} px, std(alpha) = {:.4}",
                        c.intrinsics[(0, 0)].sqrt(),
                        c.intrinsics[(1, 1)].sqrt()
                    ));
                }
            }
            warnings.push(message);
            Mat15::from_element(f64::NAN)
        }
    }
}
