//! The pixel noise of a single-view fit: the degrees of freedom left for its estimate (2N
//! minus the pose, the free intrinsics and, for parameters under a prior, the data's share of
//! their information, the trace of the hat matrix) and the estimate itself.

use crate::camera::Camera;
use crate::refine::{Covariance, Mode, Problem};

/// The smallest pixel noise used to weigh the data against the priors, px.
pub(crate) const NOISE_FLOOR: f64 = 1e-6;

/// The degrees of freedom left for the noise estimate: 2N minus the pose, the free intrinsics
/// and, for parameters under a prior, the data's share of their information.
pub(crate) fn degrees_of_freedom(
    problem: &Problem<'_>,
    camera: &Camera,
    cov: Option<&Covariance>,
) -> f64 {
    let mut p = 6.0;
    for (i, mode) in problem.modes.0.iter().enumerate() {
        p += match *mode {
            Mode::Fixed => 0.0,
            Mode::Free => 1.0,
            Mode::Prior { sigma, .. } => match cov {
                Some(c) => (1.0 - c.intrinsics[(i, i)] / (sigma * sigma)).clamp(0.0, 1.0),
                None => 1.0,
            },
            Mode::LogPrior { sigma_log, .. } => match cov {
                // Var(ln x) ~ Var(x) / x^2 at the estimate.
                Some(c) => {
                    let x = camera.params()[i];
                    (1.0 - c.intrinsics[(i, i)] / (x * x * sigma_log * sigma_log)).clamp(0.0, 1.0)
                }
                None => 1.0,
            },
        };
    }
    problem.residuals() as f64 - p
}

/// The pixel noise estimate sqrt(cost / dof), if a degree of freedom is left.
pub(crate) fn noise(
    problem: &Problem<'_>,
    camera: &Camera,
    cost: f64,
    cov: Option<&Covariance>,
) -> Option<f64> {
    let dof = degrees_of_freedom(problem, camera, cov);
    (dof > 0.5).then(|| (cost / dof).sqrt())
}
