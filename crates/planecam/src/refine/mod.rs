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

mod curves;
mod dense;
mod scalar;
mod system;
mod types;

use nalgebra::{Matrix6, SMatrix, Vector2, Vector3, Vector6};

use crate::camera::Camera;
pub use crate::camera::INTRINSIC_NAMES;
use crate::error::Result;
use crate::interrupt::{Interrupt, Never, Throttle};
pub use crate::observations::{Circle, Elements, Line};
use crate::rotation::rvec_to_rotation;
pub use curves::curve_residuals;
use curves::{add_elements, elements_cost};
use dense::Cholesky;
use system::{prior_terms, view_cost, view_system, Mat9, Mat96, Vec9};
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
        covariance_of(self.system.as_ref()?, problem, &self.camera)
    }
}

/// The normal equations summed over views, with the prior terms: the reduced (Schur) system
/// needs them all.
#[derive(Debug, Clone, PartialEq)]
struct System {
    u: Mat9,
    g_c: Vec9,
    views: Vec<system::ViewSystem>,
    cost: f64,
}

fn assemble(problem: &Problem<'_>, camera: &Camera, poses: &[Pose]) -> Option<System> {
    let mut u = Mat9::zeros();
    let mut g_c = Vec9::zeros();
    let mut views = Vec::with_capacity(poses.len());
    let mut pixel_cost = 0.0;
    for (i, pose) in poses.iter().enumerate() {
        let s = view_block(problem, camera, pose, i)?;
        u += s.u;
        g_c += s.g_c;
        pixel_cost += s.pixel_cost;
        views.push(s);
    }
    let (diag, grad, prior_cost) = prior_terms(problem, camera);
    for k in 0..problem.free.len() {
        u[(k, k)] += diag[k];
    }
    g_c += grad;
    Some(System {
        u,
        g_c,
        views,
        cost: pixel_cost * problem.weight() + prior_cost,
    })
}

/// One view's normal equations: its points by the vectorised path, then its other elements
/// (lines, circles, points off the plane) by the scalar one, into the same blocks.
fn view_block(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<system::ViewSystem> {
    let mut s = view_system(problem, camera, pose, view)?;
    if let Some(el) = problem.elements.get(view).filter(|el| !el.is_empty()) {
        add_elements(
            &mut s,
            camera,
            pose,
            el,
            problem.free.indices(),
            problem.weight(),
        )?;
    }
    Some(s)
}

/// Eliminates one view's pose block V (positive definite, else `None`) from the reduced
/// system over the first `nc` rows (the rows of fixed intrinsics are zero: skipping them saves
/// most of the work when few intrinsics are free). With V = L L^T, y = L^-1 W^T (one column
/// per free intrinsic) and z = L^-1 g_p: S -= y^T y (= W V^-1 W^T) and b += y^T z
/// (= W V^-1 g_p). Returns (L, y, z).
fn eliminate(
    s: &mut Mat9,
    b: &mut Vec9,
    v: &Matrix6<f64>,
    w: &Mat96,
    g_p: &Vector6<f64>,
    nc: usize,
) -> Option<(Cholesky<6>, [Vector6<f64>; 9], Vector6<f64>)> {
    let c = Cholesky::<6>::new(v, 6)?;
    let z = c.forward(g_p);
    let mut y = [Vector6::zeros(); 9];
    for (a, ya) in y.iter_mut().enumerate().take(nc) {
        *ya = c.forward(&Vector6::from_fn(|l, _| w[(a, l)]));
    }
    for a in 0..nc {
        for cc in 0..=a {
            let d = y[a].dot(&y[cc]);
            s[(a, cc)] -= d;
            if cc != a {
                s[(cc, a)] -= d;
            }
        }
        b[a] += y[a].dot(&z);
    }
    Some((c, y, z))
}

/// One damped step: (intrinsics step in the compact order, pose steps); `None` if the damped
/// system is not positive definite.
fn step(system: &System, nc: usize, lambda: f64) -> Option<(Vec9, Vec<Vector6<f64>>)> {
    let damp = |d: f64| lambda * d.max(1e-12);
    let mut s = system.u;
    for k in 0..nc {
        s[(k, k)] += damp(system.u[(k, k)]);
    }
    let mut b = -system.g_c;
    // Each view's damped pose block eliminated; its pose step is then -L^-T (z + y dc).
    let mut parts = Vec::with_capacity(system.views.len());
    for v in &system.views {
        let mut vd = v.v;
        for k in 0..6 {
            vd[(k, k)] += damp(v.v[(k, k)]);
        }
        parts.push(eliminate(&mut s, &mut b, &vd, &v.w, &v.g_p, nc)?);
    }
    let dc = Cholesky::<9>::new(&s, nc)?.solve(&b);
    let dp = parts
        .iter()
        .map(|(c, y, z)| -c.backward(&(0..nc).fold(*z, |acc, a| acc + y[a] * dc[a])))
        .collect();
    Some((dc, dp))
}

/// The camera moved by an intrinsics step (compact order).
fn apply_intrinsics(problem: &Problem<'_>, camera: &Camera, dc: &Vec9) -> Camera {
    let mut params = camera.params();
    for (k, &index) in problem.free.indices().iter().enumerate() {
        if index < 2 {
            params[index] *= dc[k].exp();
        } else {
            params[index] += dc[k];
        }
    }
    Camera::from_params(&params)
}

/// The camera and poses moved by a step (compact intrinsics order).
fn apply(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    dc: &Vec9,
    dp: &[Vector6<f64>],
) -> (Camera, Vec<Pose>) {
    let poses = poses
        .iter()
        .zip(dp)
        .map(|(pose, d)| Pose {
            rotation: rvec_to_rotation(&Vector3::new(d[0], d[1], d[2])) * pose.rotation,
            translation: pose.translation + Vector3::new(d[3], d[4], d[5]),
        })
        .collect();
    (apply_intrinsics(problem, camera, dc), poses)
}

/// The largest step component, relative where the parameter has a scale: log f and log alpha
/// as they are, cx, cy relative to f, distortion as it is, rotation in radians, t relative to
/// |t|.
fn step_size(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    dc: &Vec9,
    dp: &[Vector6<f64>],
) -> f64 {
    let f = camera.intrinsics.f;
    let mut size = 0.0f64;
    for (k, &index) in problem.free.indices().iter().enumerate() {
        let s = if index == 2 || index == 3 {
            dc[k] / f
        } else {
            dc[k]
        };
        size = size.max(s.abs());
    }
    for (pose, d) in poses.iter().zip(dp) {
        let tnorm = pose.translation.norm().max(1e-300);
        size = size
            .max(d[0].abs().max(d[1].abs()).max(d[2].abs()))
            .max(d.fixed_rows::<3>(3).norm() / tnorm);
    }
    size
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
    // The starts (the linear solution, or the previous pass) are close: begin almost as
    // Gauss-Newton, since damping slows the steps along the long valleys of strongly
    // correlated parameters (f against the distance) by orders of magnitude.
    let mut lambda = 1e-9;
    let mut nu = 2.0;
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
        let Some((dc, dp)) = step(&system, nc, lambda) else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e16 {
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
                // Nielsen's update (Madsen, Nielsen & Tingleff 2004, eq. 3.16): by the gain
                // ratio, so that a run of small accepted steps (a curved valley) does not
                // alternate between a damping that is refused and one that is accepted.
                let damping: f64 = (0..nc)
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
                let predicted = -g_dx + lambda * damping;
                let rho = if predicted > 0.0 {
                    decrease / predicted
                } else {
                    1.0
                };
                lambda = (lambda * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3))).max(1e-15);
                nu = 2.0;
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
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e16 {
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

/// The intrinsics with each view left out in turn, by one Gauss-Newton step from the solution
/// of all views (the one-step jackknife): leaving view j out takes its share
/// S_j = U_j - W_j V_j^-1 W_j^T out of the reduced system S and its reduced gradient
/// r_j = g_j - W_j V_j^-1 g_pj out of the (zero) total, so the intrinsics move by
/// (S - S_j)^-1 r_j. One assembly of the normal equations instead of one refinement per view.
/// `None` if a reduced system is singular or a point is not in front of the camera.
pub fn leave_one_out(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
) -> Option<Vec<[f64; 9]>> {
    let system = assemble(problem, camera, poses)?;
    let nc = problem.free.len();
    let mut shares = Vec::with_capacity(poses.len());
    let mut s = system.u;
    for v in &system.views {
        // share = U_j - W_j V_j^-1 W_j^T; reduced = g_j - W_j V_j^-1 g_pj.
        let (mut share, mut b) = (v.u, -v.g_c);
        eliminate(&mut share, &mut b, &v.v, &v.w, &v.g_p, nc)?;
        s -= v.u - share;
        shares.push((share, -b));
    }
    shares
        .iter()
        .map(|(share, reduced)| {
            let dc = Cholesky::<9>::new(&(s - share), nc)?.solve(reduced);
            Some(apply_intrinsics(problem, camera, &dc).params())
        })
        .collect()
}

/// The covariance of the estimate: the inverse of J^T W J (W = 1 / pixel_sigma^2 on the pixel
/// residuals, 1 on the whitened priors) in the physical parametrisation (f and alpha, not
/// their logs), by blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariance {
    /// The intrinsics, in [`INTRINSIC_NAMES`] order; zero rows and columns for fixed ones.
    pub intrinsics: SMatrix<f64, 9, 9>,
    /// Each view's pose, in [`POSE_NAMES`] order.
    pub poses: Vec<Matrix6<f64>>,
    /// Intrinsics (rows) against each view's pose (columns).
    pub cross: Vec<SMatrix<f64, 9, 6>>,
}

impl Covariance {
    /// Every block times `factor` (a covariance for another pixel noise: factor = the ratio
    /// of the variances, when no parameter is under a prior).
    pub fn scaled(&self, factor: f64) -> Covariance {
        Covariance {
            intrinsics: self.intrinsics * factor,
            poses: self.poses.iter().map(|m| m * factor).collect(),
            cross: self.cross.iter().map(|m| m * factor).collect(),
        }
    }
}

/// The covariance at `camera`, `poses` (see [`Covariance`]); `None` if the information matrix
/// is singular (some parameter is not determined) or a point is not in front of the camera.
pub fn covariance(problem: &Problem<'_>, camera: &Camera, poses: &[Pose]) -> Option<Covariance> {
    covariance_of(&assemble(problem, camera, poses)?, problem, camera)
}

fn covariance_of(system: &System, problem: &Problem<'_>, camera: &Camera) -> Option<Covariance> {
    let nc = problem.free.len();
    let mut s = system.u;
    let mut unused = Vec9::zeros();
    let mut blocks = Vec::with_capacity(system.views.len());
    for v in &system.views {
        let (c, y, _) = eliminate(&mut s, &mut unused, &v.v, &v.w, &v.g_p, nc)?;
        // V^-1 and the rows of W V^-1 (= L^-T y, V being symmetric).
        let wvi: [Vector6<f64>; 9] = std::array::from_fn(|a| c.backward(&y[a]));
        blocks.push((c.inverse(), wvi));
    }
    // Scale to unit diagonal for a well-conditioned inversion (of the free rows only).
    let d = Vec9::from_fn(|i, _| 1.0 / s[(i, i)].max(1e-300).sqrt());
    let scaled = Mat9::from_fn(|i, j| s[(i, j)] * d[i] * d[j]);
    let inv = Cholesky::<9>::new(&scaled, nc)?.inverse();
    let s_inv = Mat9::from_fn(|i, j| {
        if i < nc && j < nc {
            inv[(i, j)] * d[i] * d[j]
        } else {
            0.0
        }
    });
    // Compact log parametrisation -> physical, full intrinsics order.
    let params = camera.params();
    let free = problem.free.indices();
    let jac = |k: usize| if free[k] < 2 { params[free[k]] } else { 1.0 };
    let mut intrinsics = SMatrix::<f64, 9, 9>::zeros();
    for a in 0..nc {
        for b in 0..nc {
            intrinsics[(free[a], free[b])] = s_inv[(a, b)] * jac(a) * jac(b);
        }
    }
    let mut pose_blocks = Vec::with_capacity(system.views.len());
    let mut cross = Vec::with_capacity(system.views.len());
    for (vi, y) in &blocks {
        // [S^-1, -S^-1 W V^-1; ., V^-1 + V^-1 W^T S^-1 W V^-1], over the free rows only:
        // y = W V^-1 and t = S^-1 y are nc x 6.
        let mut t = [[0.0f64; 6]; 9];
        for (a, row) in t.iter_mut().enumerate().take(nc) {
            for (j, out) in row.iter_mut().enumerate() {
                *out = (0..nc).map(|b| s_inv[(a, b)] * y[b][j]).sum();
            }
        }
        pose_blocks.push(Matrix6::from_fn(|i, j| {
            vi[(i, j)] + (0..nc).map(|a| y[a][i] * t[a][j]).sum::<f64>()
        }));
        let mut full = SMatrix::<f64, 9, 6>::zeros();
        for (a, &index) in free.iter().enumerate() {
            for j in 0..6 {
                full[(index, j)] = -t[a][j] * jac(a);
            }
        }
        cross.push(full);
    }
    let finite = intrinsics.iter().all(|v| v.is_finite())
        && pose_blocks.iter().all(|m| m.iter().all(|v| v.is_finite()));
    finite.then_some(Covariance {
        intrinsics,
        poses: pose_blocks,
        cross,
    })
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod curve_tests;
