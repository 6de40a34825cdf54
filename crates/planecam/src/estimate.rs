//! The estimator users call (beyond the paper): a start from the paper's linear solver (or a
//! feasible fallback when eq. 10 has no real solution), Levenberg-Marquardt refinement to the
//! maximum-likelihood estimate under Gaussian pixel noise, and its covariance.
//!
//! - [`estimate`] / [`estimate_3d`]: f, alpha (or f alone with `fix_alpha`, the paper's
//!   reference [10], Abidi & Chandra 1995), R, t.
//! - [`estimate_pose`] / [`estimate_pose_3d`]: R, t with known intrinsics; both poses of the
//!   planar two-fold ambiguity are refined and the better one is returned.
//!
//! Uncertainty: covariance = s^2 (J^T J)^-1 at the solution, J the Jacobian of the 2N residuals
//! with respect to the free parameters among (f, alpha, rx, ry, rz, tx, ty, tz) (rx, ry, rz are
//! small rotation angles about the camera axes: R_true ~ exp([r]x) R). s^2 is the given
//! `sigma`^2 if there is one, else the residual variance with 2N - p degrees of freedom (p free
//! parameters). With no degrees of freedom left (N = 4 with f and alpha free) and no `sigma`,
//! the standard deviations are NaN and a warning says so.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::Intrinsics;
use crate::degeneracy::{classify, eq10_system};
use crate::error::{Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::plane::PlaneFrame;
use crate::pose::{flipped_pose, in_front, pose_from_homography};
use crate::refine::{covariance, refine, Free, Mat8, Model};
use crate::solvers::solve_from_homography;
use crate::{check_inputs, SolveOptions};

/// Options of the estimators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateOptions {
    /// Estimate f alone, with alpha fixed to this value.
    pub fix_alpha: Option<f64>,
    /// Run the maximum-likelihood refinement (otherwise return the start).
    pub refine: bool,
    /// Known pixel noise (standard deviation per coordinate) for the covariance.
    pub sigma: Option<f64>,
    /// Iteration limit of the refinement.
    pub max_iterations: usize,
    /// Tolerances shared with the linear solver.
    pub solve: SolveOptions,
}

impl Default for EstimateOptions {
    fn default() -> Self {
        EstimateOptions {
            fix_alpha: None,
            refine: true,
            sigma: None,
            max_iterations: 100,
            solve: SolveOptions::default(),
        }
    }
}

/// The largest `max_iterations` accepted: far beyond what a converging refinement needs (it
/// takes 3 to 30 iterations), and a bound on the work of one call.
pub const MAX_ITERATIONS: usize = 10_000;

/// The range of `fix_alpha` (alpha = fy / fx): beyond it no real camera, and fy = alpha f
/// would lose the precision of f.
pub const FIX_ALPHA_RANGE: (f64, f64) = (1e-3, 1e3);

/// The range of `sigma` (pixels): its square must stay finite and non-zero in the covariance.
pub const SIGMA_RANGE: (f64, f64) = (1e-12, 1e6);

impl EstimateOptions {
    fn check(&self) -> Result<()> {
        let ((alo, ahi), (slo, shi)) = (FIX_ALPHA_RANGE, SIGMA_RANGE);
        for (option, v, lo, hi, what) in [
            (
                "fix_alpha",
                self.fix_alpha,
                alo,
                ahi,
                "a positive number in [0.001, 1000]",
            ),
            (
                "sigma",
                self.sigma,
                slo,
                shi,
                "a positive finite number in [1e-12, 1e6] (pixels)",
            ),
        ] {
            if let Some(x) = v {
                if !(x > 0.0 && x >= lo && x <= hi) {
                    return Err(Error::InvalidOption {
                        option,
                        problem: format!("must be {what}; got {}", crate::fmt_num(x)),
                    });
                }
            }
        }
        if self.max_iterations > MAX_ITERATIONS {
            return Err(Error::InvalidOption {
                option: "max_iterations",
                problem: format!(
                    "must be at most {MAX_ITERATIONS}; got {}",
                    self.max_iterations
                ),
            });
        }
        Ok(())
    }
}

/// How the refinement was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// The paper's linear solver (eq. 10).
    Linear,
    /// The linear solver for f with alpha fixed (both equations of eq. 10, least squares).
    FixedAlpha,
    /// Eq. (10) had no real solution: the best f on a search (alpha = 1 or the fixed alpha).
    Fallback,
    /// Known intrinsics: the pose from the homography (eq. 9).
    Homography,
}

impl Start {
    pub fn name(self) -> &'static str {
        match self {
            Start::Linear => "linear",
            Start::FixedAlpha => "fixed_alpha",
            Start::Fallback => "fallback",
            Start::Homography => "homography",
        }
    }
}

/// The result of the estimators.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub intrinsics: Intrinsics,
    /// World to camera rotation.
    pub rotation: Matrix3<f64>,
    /// World to camera translation.
    pub translation: Vector3<f64>,
    /// Covariance of (f, alpha, rx, ry, rz, tx, ty, tz); NaN where undetermined, zero rows
    /// for fixed parameters.
    pub covariance: Mat8,
    /// RMS reprojection error, px.
    pub reprojection_rms: f64,
    /// Accepted refinement steps.
    pub iterations: usize,
    /// Whether the refinement met its convergence test (true when not refining).
    pub converged: bool,
    pub start: Start,
    pub warnings: Vec<String>,
    /// For 3-D input: the fitted plane frame.
    pub plane: Option<PlaneFrame>,
}

impl Estimate {
    /// Standard deviations, in the order of [`crate::refine::PARAM_NAMES`].
    pub fn std(&self) -> [f64; 8] {
        std::array::from_fn(|i| self.covariance[(i, i)].sqrt())
    }

    /// The rotation as an axis-angle vector.
    pub fn rvec(&self) -> Vector3<f64> {
        crate::rotation::rotation_to_rvec(&self.rotation)
    }
}

/// f for fixed alpha from eq. (10): with w = u / alpha^2 both equations constrain u; least
/// squares over the two. `Err` for a degenerate system, `Ok(None)` when u <= 0.
fn fixed_alpha_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    object: &[Vector2<f64>],
    tol: f64,
) -> Result<Option<f64>> {
    let (a, b) = eq10_system(hc);
    let ia2 = 1.0 / (alpha * alpha);
    let (h11, h12, h21, h22) = (hc[(0, 0)], hc[(0, 1)], hc[(1, 0)], hc[(1, 1)]);
    // With w = u / alpha^2 each equation reads (a_i0 + a_i1 / alpha^2) u = b_i. Scale-free:
    // each is normalised by the size of its terms (for the second, h11^2 + h12^2 etc., as its
    // coefficients are differences that may cancel).
    let sizes = [
        a[(0, 0)].abs() + a[(0, 1)].abs() * ia2,
        (h11 * h11 + h12 * h12) + (h21 * h21 + h22 * h22) * ia2,
    ];
    let rows = [0, 1].map(|i| (a[(i, 0)] + a[(i, 1)] * ia2, b[i], sizes[i]));
    let (mut num, mut den, mut size) = (0.0, 0.0, 0.0f64);
    for (c, b, s) in rows {
        let w = 1.0 / (s * s).max(1e-300);
        num += w * c * b;
        den += w * c * c;
        size = size.max(c.abs() / s.max(1e-300));
    }
    if !(size > tol) {
        return Err(Error::Degenerate(classify(hc, object, size)));
    }
    let u = num / den;
    Ok((u > 0.0 && u.is_finite()).then(|| 1.0 / u.sqrt()))
}

/// The best f on a logarithmic search, for a fixed alpha, poses from the homography.
fn search_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    pp: &Vector2<f64>,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    hint: Option<f64>,
) -> Option<Model> {
    let n = image.len() as f64;
    let radius = (image.iter().map(|q| (q - pp).norm_squared()).sum::<f64>() / n)
        .sqrt()
        .max(1.0);
    let grid = (0..=90).map(|k| radius * 10f64.powf(-1.0 + k as f64 / 30.0)); // 0.1 to 1000 radii
    let mut best: Option<(f64, Model)> = None;
    for f in grid.chain(hint) {
        let Some((r, t)) = pose_from_homography(hc, f, alpha, object) else {
            continue;
        };
        let m = Model {
            intrinsics: Intrinsics {
                f,
                alpha,
                cx: pp.x,
                cy: pp.y,
            },
            rotation: r,
            translation: t,
        };
        let c = crate::refine::cost(&m, object, image);
        if c.is_finite() && best.as_ref().is_none_or(|(bc, _)| c < *bc) {
            best = Some((c, m));
        }
    }
    best.map(|(_, m)| m)
}

fn finish(
    start_model: Model,
    start: Start,
    free: Free,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    opts: &EstimateOptions,
    mut warnings: Vec<String>,
) -> Estimate {
    let (model, iterations, converged) = if opts.refine {
        let r = refine(&start_model, free, object, image, opts.max_iterations);
        if !r.converged {
            warnings.push(format!(
                "the refinement did not converge in {} iterations",
                opts.max_iterations
            ));
        }
        (r.model, r.iterations, r.converged)
    } else {
        (start_model, 0, true)
    };
    let n = object.len();
    let dof = (2 * n).saturating_sub(free.count());
    let cost = crate::refine::cost(&model, object, image);
    let sigma2 = match opts.sigma {
        Some(s) => s * s,
        None if dof > 0 => cost / dof as f64,
        None => {
            warnings.push(format!(
                "{n} points leave no degrees of freedom to estimate the pixel noise: std and covariance are NaN; pass sigma (pixels) to get them"
            ));
            f64::NAN
        }
    };
    let covariance = match covariance(
        &model,
        free,
        object,
        image,
        if sigma2.is_nan() { 1.0 } else { sigma2 },
    ) {
        Some(c) if !sigma2.is_nan() => c,
        Some(_) => Mat8::from_element(f64::NAN),
        None => {
            warnings.push("J^T J is singular at the solution: the parameters are not all determined; std is NaN".into());
            Mat8::from_element(f64::NAN)
        }
    };
    Estimate {
        intrinsics: model.intrinsics,
        rotation: model.rotation,
        translation: model.translation,
        covariance,
        reprojection_rms: (cost / n as f64).sqrt(),
        iterations,
        converged,
        start,
        warnings,
        plane: None,
    }
}

/// f, alpha (or f alone), R, t from N >= 4 plane points: linear start, then maximum
/// likelihood (see the module docs).
pub fn estimate(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    check_inputs(object, image, &pp, &opts.solve)?;
    opts.check()?;
    let hc = homography_about(object, image, &pp)?;
    let mut warnings = Vec::new();
    let k = |f: f64, alpha: f64| Intrinsics {
        f,
        alpha,
        cx: pp.x,
        cy: pp.y,
    };
    let (model, start) = match opts.fix_alpha {
        Some(alpha) => {
            let f = fixed_alpha_focal(&hc, alpha, object, opts.solve.degeneracy_tol)?;
            let linear =
                f.and_then(|f| pose_from_homography(&hc, f, alpha, object).map(|(r, t)| (f, r, t)));
            match linear {
                Some((f, r, t)) => (
                    Model {
                        intrinsics: k(f, alpha),
                        rotation: r,
                        translation: t,
                    },
                    Start::FixedAlpha,
                ),
                None => {
                    warnings.push(format!("eq. (10) with alpha = {alpha} has no positive 1/f^2; started from a search over f"));
                    let m = search_focal(&hc, alpha, &pp, object, image, None).ok_or(
                        Error::Degenerate(Degeneracy::PointsBehindCamera {
                            count: object.len(),
                        }),
                    )?;
                    (m, Start::Fallback)
                }
            }
        }
        None => match solve_from_homography(&hc, &pp, object, opts.solve.degeneracy_tol) {
            Ok(s) => (
                Model {
                    intrinsics: s.intrinsics,
                    rotation: s.rotation,
                    translation: s.translation,
                },
                Start::Linear,
            ),
            Err(Error::NoRealSolution { u, w }) => {
                warnings.push(format!(
                    "the linear solver had no real solution (u = {u:.3e}, w = {w:.3e}); started from the best alpha = 1 solution of eq. (10) and a search over f"
                ));
                let hint = fixed_alpha_focal(&hc, 1.0, object, 0.0).ok().flatten();
                let m = search_focal(&hc, 1.0, &pp, object, image, hint).ok_or(
                    Error::Degenerate(Degeneracy::PointsBehindCamera {
                        count: object.len(),
                    }),
                )?;
                (m, Start::Fallback)
            }
            Err(e) => return Err(e),
        },
    };
    let free = Free {
        f: true,
        alpha: opts.fix_alpha.is_none(),
    };
    Ok(finish(model, start, free, object, image, opts, warnings))
}

/// Pose with known intrinsics from N >= 4 plane points: the pose from the homography and its
/// planar-ambiguity twin are both refined; the one with the lower reprojection error wins.
pub fn estimate_pose(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    intrinsics: &Intrinsics,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    let pp = intrinsics.principal_point();
    check_inputs(object, image, &pp, &opts.solve)?;
    opts.check()?;
    let hc = homography_about(object, image, &pp)?;
    let (r, t) = pose_from_homography(&hc, intrinsics.f, intrinsics.alpha, object).ok_or(
        Error::Degenerate(Degeneracy::PointsBehindCamera {
            count: object.len(),
        }),
    )?;
    let free = Free {
        f: false,
        alpha: false,
    };
    let mut candidates = vec![(r, t)];
    let (r2, t2) = flipped_pose(&r, &t, object);
    if in_front(&r2, &t2, object) {
        candidates.push((r2, t2));
    }
    let best = candidates
        .into_iter()
        .map(|(r, t)| {
            finish(
                Model {
                    intrinsics: *intrinsics,
                    rotation: r,
                    translation: t,
                },
                Start::Homography,
                free,
                object,
                image,
                opts,
                Vec::new(),
            )
        })
        .min_by(|a, b| a.reprojection_rms.total_cmp(&b.reprojection_rms))
        .expect("at least one candidate");
    Ok(best)
}

/// Runs a plane-point estimator on 3-D coplanar points and expresses the result in their frame
/// (pose and covariance).
fn lift_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &EstimateOptions,
    run: impl FnOnce(&[Vector2<f64>]) -> Result<Estimate>,
) -> Result<Estimate> {
    check_inputs(object, image, pp, &opts.solve)?;
    let frame = PlaneFrame::fit(object, opts.solve.planarity_tol)?;
    let plane_points: Vec<Vector2<f64>> = object.iter().map(|p| frame.to_plane(p)).collect();
    let mut e = run(&plane_points)?;
    let (r, t) = frame.pose_to_world(&e.rotation, &e.translation);
    // t_w = t_p - R_w o: a rotation error d moves it by (R_w o) x d.
    let s = (r * frame.origin).cross_matrix();
    let mut a = Mat8::identity();
    a.fixed_view_mut::<3, 3>(5, 2).copy_from(&s);
    e.covariance = a * e.covariance * a.transpose();
    e.rotation = r;
    e.translation = t;
    e.plane = Some(frame);
    Ok(e)
}

/// [`estimate`] for coplanar 3-D points in any frame.
pub fn estimate_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    lift_3d(object, image, &pp, opts, |plane| {
        estimate(plane, image, pp, opts)
    })
}

/// [`estimate_pose`] for coplanar 3-D points in any frame.
pub fn estimate_pose_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    intrinsics: &Intrinsics,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    lift_3d(
        object,
        image,
        &intrinsics.principal_point(),
        opts,
        |plane| estimate_pose(plane, image, intrinsics, opts),
    )
}
