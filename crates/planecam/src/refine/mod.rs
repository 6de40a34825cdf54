//! The refinement engine (beyond the paper, which stops at the linear solution): maximum
//! likelihood, or maximum a posteriori with Gaussian priors, over one camera seen in one or
//! more views of a plane. Both [`crate::estimate`] (one view) and the multi-view calibration use
//! it.
//!
//! Parameters come in blocks:
//! - the nine intrinsics of [`Camera`] ([`INTRINSIC_NAMES`]: f, alpha, cx, cy, k1, k2, p1,
//!   p2, k3), each [`Mode::Fixed`], [`Mode::Free`] or under a Gaussian [`Mode::Prior`] (or a
//!   log-normal [`Mode::LogPrior`] for f and alpha);
//! - one pose per view, six parameters: a rotation increment R <- exp([d]x) R (d = rx, ry, rz,
//!   small angles about the **camera** axes) and t (tx, ty, tz).
//!
//! The cost is sum |pixel residual|^2 / pixel_sigma^2 + sum over the priors of
//! ((x - mean) / sigma)^2. Levenberg-Marquardt (Marquardt's diagonal damping, Nielsen's update
//! of it) with analytic Jacobians (`system.rs`); f and alpha are
//! optimised as log f and log alpha so that they stay positive. Each step solves the normal equations by the Schur
//! complement on the pose blocks (Triggs et al. 2000, section 6.1), so the work per iteration is
//! linear in the number of views.

mod covariance;
mod curves;
mod damping;
mod dense;
mod normal;
mod scalar;
mod system;
mod types;

use nalgebra::Vector2;

use crate::camera::Camera;
pub use crate::camera::INTRINSIC_NAMES;
use crate::error::Result;
use crate::interrupt::{Interrupt, Never, Throttle};
pub use crate::observations::{Circle, Elements, Line};
pub use covariance::{covariance, leave_one_out, Covariance};
use curves::elements_cost;
pub use curves::{curve_residuals, curve_rms};
pub(crate) use damping::Damping;
use normal::{apply, assemble, step, step_size, System};
pub(crate) use normal::{full_view_system, Mat15};
use system::{prior_terms, view_cost};
pub use types::{Mode, Modes, Pose, Problem, ViewData, POSE_NAMES};

impl Problem<'_> {
    /// Sum of squared pixel residuals over all views (px^2); `None` if a point is not in front.
    pub fn pixel_cost(&self, camera: &Camera, poses: &[Pose]) -> Option<f64> {
        self.views
            .iter()
            .zip(poses)
            .enumerate()
            .map(|(i, (v, pose))| {
                let points = view_cost(camera, pose, v.object, v.image)?;
                match self.elements.get(i) {
                    Some(el) if !el.is_empty() => Some(points + elements_cost(camera, pose, el)?),
                    _ => Some(points),
                }
            })
            .sum()
    }

    /// The weighted cost: pixel cost / pixel_sigma^2 plus the priors' cost.
    pub fn cost(&self, camera: &Camera, poses: &[Pose]) -> Option<f64> {
        self.costs(camera, poses).map(|(_, cost)| cost)
    }

    /// (pixel cost, weighted cost).
    fn costs(&self, camera: &Camera, poses: &[Pose]) -> Option<(f64, f64)> {
        let pixel = self.pixel_cost(camera, poses)?;
        Some((pixel, pixel * self.weight() + prior_terms(self, camera).2))
    }
}

/// The sum of squared pixel residuals of one view of a pinhole camera (the linear starts'
/// cost); infinite if a point is not in front of the camera.
pub(crate) fn pinhole_cost(
    intrinsics: &crate::camera::Intrinsics,
    pose: &Pose,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> f64 {
    view_cost(&Camera::pinhole(*intrinsics), pose, object, image).unwrap_or(f64::INFINITY)
}

/// The outcome of [`refine`].
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    pub camera: Camera,
    pub poses: Vec<Pose>,
    /// Sum of squared pixel residuals at the end, px^2.
    pub pixel_cost: f64,
    /// Accepted steps.
    pub iterations: usize,
    /// Whether a convergence criterion was met before `max_iterations`.
    pub converged: bool,
    /// The normal equations at the end (kept for [`Refined::covariance`]).
    system: Option<System>,
}

impl Refined {
    /// The covariance at the result, as [`covariance`] gives it for the problem that was
    /// refined, from the normal equations the refinement already formed at its last point (no
    /// pass over the points).
    pub fn covariance(&self, problem: &Problem<'_>) -> Option<Covariance> {
        covariance::covariance_of(self.system.as_ref()?, problem, &self.camera)
    }
}

/// Levenberg-Marquardt from `camera` and `poses` (one per view of the problem). Work is bounded:
/// at most `max_iterations` accepted steps, and it stops when the damping has grown so large that
/// no step can lower the cost (a minimum to rounding).
pub fn refine(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    max_iterations: usize,
) -> Refined {
    refine_interruptible(problem, camera, poses, max_iterations, &Never).expect("never interrupted")
}

/// [`refine`], asking `interrupt` (through a [`Throttle`], at most every 50 ms) between
/// iterations: `Err(Error::Interrupted)` when it says stop.
pub fn refine_interruptible(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    max_iterations: usize,
    interrupt: &dyn Interrupt,
) -> Result<Refined> {
    let mut throttle = Throttle::new(interrupt);
    assert_eq!(poses.len(), problem.views.len(), "one pose per view");
    let nc = problem.free.len();
    let mut camera = *camera;
    let mut poses = poses.to_vec();
    let fail = |camera, poses| Refined {
        camera,
        poses,
        pixel_cost: f64::INFINITY,
        iterations: 0,
        converged: false,
        system: None,
    };
    let Some(mut system) = assemble(problem, &camera, &poses) else {
        return Ok(fail(camera, poses));
    };
    // The starts (the linear solution, or the previous pass) are close ([`Damping::START`]).
    let mut damping = Damping::START;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < max_iterations {
        throttle.check()?;
        let current = system.cost;
        let grad = (0..nc)
            .map(|k| system.g_c[k].abs())
            .chain(
                system
                    .views
                    .iter()
                    .flat_map(|v| v.g_p.iter().map(|g| g.abs())),
            )
            .fold(0.0f64, f64::max);
        if current == 0.0 || grad <= 1e-15 * (1.0 + current) {
            converged = true;
            break;
        }
        let Some((dc, dp)) = step(&system, nc, damping.lambda) else {
            if !damping.refused() {
                converged = true;
                break;
            }
            continue;
        };
        let (cand_camera, cand_poses) = apply(problem, &camera, &poses, &dc, &dp);
        // With lines or circles, a candidate's normal equations cost little more than its cost
        // (the foot points dominate both): form them at once, and reuse them if it is taken.
        let mut candidate = problem
            .elements
            .iter()
            .any(|e| !e.is_empty())
            .then(|| assemble(problem, &cand_camera, &cand_poses))
            .flatten();
        let costs = match &candidate {
            Some(s) => Some((s.views.iter().map(|v| v.pixel_cost).sum(), s.cost)),
            None => problem.costs(&cand_camera, &cand_poses),
        };
        let next = costs.map(|(_, cost)| cost);
        match costs {
            Some((next_pixel, next)) if next.is_finite() && next <= current => {
                let small = step_size(problem, &camera, &poses, &dc, &dp);
                let decrease = current - next;
                let negligible = problem.std_tolerance > 0.0 && {
                    // -g . dx = dx^T (H + lambda D) dx: the step's squared Mahalanobis
                    // length (times the noise variance in the cost's units).
                    let length2 = -(0..nc).map(|k| system.g_c[k] * dc[k]).sum::<f64>()
                        - system
                            .views
                            .iter()
                            .zip(&dp)
                            .map(|(v, d)| v.g_p.dot(d))
                            .sum::<f64>();
                    let dof = problem.residuals() as f64 - (nc + 6 * poses.len()) as f64;
                    let variance = next_pixel * problem.weight() / dof;
                    dof > 0.0
                        && length2 >= 0.0
                        && length2 <= problem.std_tolerance.powi(2) * variance
                };
                camera = cand_camera;
                poses = cand_poses;
                iterations += 1;
                // Nielsen's update (Madsen, Nielsen & Tingleff 2004, eq. 3.16; [`Damping`]): by
                // the gain ratio, so that a run of small accepted steps (a curved valley) does not
                // alternate between a damping that is refused and one that is accepted.
                let damped: f64 = (0..nc)
                    .map(|k| system.u[(k, k)].max(1e-12) * dc[k] * dc[k])
                    .chain(system.views.iter().zip(&dp).flat_map(|(v, d)| {
                        (0..6).map(move |k| v.v[(k, k)].max(1e-12) * d[k] * d[k])
                    }))
                    .sum();
                let g_dx: f64 = (0..nc).map(|k| system.g_c[k] * dc[k]).sum::<f64>()
                    + system
                        .views
                        .iter()
                        .zip(&dp)
                        .map(|(v, d)| v.g_p.dot(d))
                        .sum::<f64>();
                damping.taken(decrease, -g_dx + damping.lambda * damped);
                // Converged when the step is negligible; a decrease at the rounding level of
                // the cost alone is not enough (f is determined far more finely than the cost
                // resolves), unless the step is small too; or when the step is a negligible part of
                // the uncertainty ([`Problem::with_std_tolerance`]). The normal equations are
                // then kept from the point before this step (so close that their covariance
                // differs at that level only), which saves one pass over the points.
                if small <= 1e-8 || (decrease <= 1e-16 * next && small <= 1e-7) || negligible {
                    return Ok(Refined {
                        camera,
                        poses,
                        pixel_cost: next_pixel,
                        iterations,
                        converged: true,
                        system: Some(system),
                    });
                }
                match candidate
                    .take()
                    .or_else(|| assemble(problem, &camera, &poses))
                {
                    Some(s) => system = s,
                    None => {
                        // Not reachable in exact arithmetic (the cost was finite); stop safely.
                        let pixel_cost =
                            problem.pixel_cost(&camera, &poses).unwrap_or(f64::INFINITY);
                        return Ok(Refined {
                            camera,
                            poses,
                            pixel_cost,
                            iterations,
                            converged: false,
                            system: None,
                        });
                    }
                }
            }
            _ => {
                // At a minimum to rounding every step is refused, and growing lambda from
                // ~1e-12 to 1e16 takes many more refusals (with factors of 10 it took 40,
                // measured: 40 % of a 540-point calibration). Stop as soon as a refused step is negligible by the same test
                // as an accepted one and its cost differs from the current one by rounding
                // only.
                if let Some(next) = next.filter(|n| n.is_finite()) {
                    if (next - current).abs() <= 1e-12 * current
                        && step_size(problem, &camera, &poses, &dc, &dp) <= 1e-10
                    {
                        converged = true;
                        break;
                    }
                }
                if !damping.refused() {
                    // No descent direction left: at a minimum to rounding.
                    converged = true;
                    break;
                }
            }
        }
    }
    let pixel_cost = system.views.iter().map(|v| v.pixel_cost).sum();
    Ok(Refined {
        camera,
        poses,
        pixel_cost,
        iterations,
        converged,
        system: Some(system),
    })
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod curve_tests;
