//! Maximum-likelihood refinement: Levenberg-Marquardt on the reprojection error (beyond the
//! paper, which stops at the linear solution).
//!
//! Parameters, in the order used for the covariance and its names [`PARAM_NAMES`]:
//! f, alpha, rx, ry, rz, tx, ty, tz. During the iterations f and alpha are optimised as
//! log f and log alpha (so they stay positive) and the rotation by a minimal left update
//! R <- exp([d]x) R, d = (rx, ry, rz) small angles about the **camera** axes. The Jacobian is
//! analytic (checked against finite differences in the tests); the normal equations are
//! accumulated point by point (no 2N x 8 matrix is formed).

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use crate::camera::Intrinsics;
use crate::rotation::rvec_to_rotation;

/// Names of the parameters, in covariance order.
pub const PARAM_NAMES: [&str; 8] = ["f", "alpha", "rx", "ry", "rz", "tx", "ty", "tz"];

pub type Mat8 = SMatrix<f64, 8, 8>;
pub type Vec8 = SVector<f64, 8>;

/// A camera with a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub intrinsics: Intrinsics,
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// Which intrinsics are free (the pose always is).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Free {
    pub f: bool,
    pub alpha: bool,
}

impl Free {
    fn mask(&self) -> [bool; 8] {
        [self.f, self.alpha, true, true, true, true, true, true]
    }

    /// The number of free parameters.
    pub fn count(&self) -> usize {
        self.mask().iter().filter(|&&m| m).count()
    }
}

/// The Jacobian rows of one point's two residuals with respect to
/// (log f, log alpha, rx, ry, rz, tx, ty, tz), and the residuals; `None` if the point is not in
/// front of the camera.
pub fn point_jacobian(
    m: &Model,
    p: &Vector2<f64>,
    q: &Vector2<f64>,
) -> Option<([Vec8; 2], Vector2<f64>)> {
    let k = &m.intrinsics;
    let xr = m.rotation * Vector3::new(p.x, p.y, 0.0);
    let xc = xr + m.translation;
    if !(xc.z > 0.0) {
        return None;
    }
    let iz = 1.0 / xc.z;
    let (x, y) = (xc.x * iz, xc.y * iz);
    let (f, fy) = (k.f, k.fy());
    let res = Vector2::new(k.cx + f * x - q.x, k.cy + fy * y - q.y);
    // d(u, v) / d X_cam.
    let du = Vector3::new(f * iz, 0.0, -f * x * iz);
    let dv = Vector3::new(0.0, fy * iz, -fy * y * iz);
    // d X_cam / d d = -[xr]x, so d u / d d = du^T (-[xr]x) = xr x du (as a row).
    let du_rot = xr.cross(&du);
    let dv_rot = xr.cross(&dv);
    let ju = Vec8::from_column_slice(&[f * x, 0.0, du_rot.x, du_rot.y, du_rot.z, du.x, du.y, du.z]);
    let jv = Vec8::from_column_slice(&[
        fy * y,
        fy * y,
        dv_rot.x,
        dv_rot.y,
        dv_rot.z,
        dv.x,
        dv.y,
        dv.z,
    ]);
    Some(([ju, jv], res))
}

/// J^T J, J^T r and the cost sum |r|^2 in the log parametrisation; `None` if a point is not in
/// front of the camera.
pub fn normal_equations(
    m: &Model,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> Option<(Mat8, Vec8, f64)> {
    let mut jtj = Mat8::zeros();
    let mut jtr = Vec8::zeros();
    let mut cost = 0.0;
    for (p, q) in object.iter().zip(image) {
        let ([ju, jv], r) = point_jacobian(m, p, q)?;
        jtj += ju * ju.transpose() + jv * jv.transpose();
        jtr += ju * r.x + jv * r.y;
        cost += r.norm_squared();
    }
    Some((jtj, jtr, cost))
}

/// The sum of squared reprojection errors (infinite if a point is behind the camera).
pub fn cost(m: &Model, object: &[Vector2<f64>], image: &[Vector2<f64>]) -> f64 {
    crate::pose::reprojection_cost(&m.intrinsics, &m.rotation, &m.translation, object, image)
}

/// The model moved by a step in the log parametrisation.
pub fn apply_step(m: &Model, step: &Vec8) -> Model {
    let mut k = m.intrinsics;
    k.f *= step[0].exp();
    k.alpha *= step[1].exp();
    let d = Vector3::new(step[2], step[3], step[4]);
    Model {
        intrinsics: k,
        rotation: rvec_to_rotation(&d) * m.rotation,
        translation: m.translation + Vector3::new(step[5], step[6], step[7]),
    }
}

/// Keeps the free rows and columns of a system; fixed ones become identity rows with zero
/// right-hand side.
fn restrict(a: &mut Mat8, b: &mut Vec8, mask: &[bool; 8]) {
    for i in 0..8 {
        if !mask[i] {
            for j in 0..8 {
                a[(i, j)] = 0.0;
                a[(j, i)] = 0.0;
            }
            a[(i, i)] = 1.0;
            b[i] = 0.0;
        }
    }
}

/// The outcome of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    pub model: Model,
    /// Final sum of squared reprojection errors, px^2.
    pub cost: f64,
    /// Accepted steps.
    pub iterations: usize,
    /// Whether a convergence criterion was met before `max_iterations`.
    pub converged: bool,
}

/// Levenberg-Marquardt (Marquardt's diagonal damping) from `start`.
pub fn refine(
    start: &Model,
    free: Free,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    max_iterations: usize,
) -> Refined {
    let mask = free.mask();
    let mut model = *start;
    let Some((mut jtj, mut jtr, mut current)) = normal_equations(&model, object, image) else {
        return Refined {
            model,
            cost: f64::INFINITY,
            iterations: 0,
            converged: false,
        };
    };
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    let mut attempts = 0;
    while iterations < max_iterations && attempts < 10 * max_iterations + 50 {
        attempts += 1;
        let grad = jtr
            .iter()
            .zip(mask)
            .filter(|(_, m)| *m)
            .fold(0.0f64, |a, (g, _)| a.max(g.abs()));
        if current == 0.0 || grad <= 1e-15 * (1.0 + current) {
            converged = true;
            break;
        }
        let mut a = jtj;
        for i in 0..8 {
            a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
        }
        let mut b = -jtr;
        restrict(&mut a, &mut b, &mask);
        let Some(chol) = a.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let step = chol.solve(&b);
        let candidate = apply_step(&model, &step);
        let next = cost(&candidate, object, image);
        if next.is_finite() && next <= current {
            let decrease = current - next;
            let tnorm = model.translation.norm().max(1e-300);
            let small = step
                .iter()
                .take(5)
                .fold(0.0f64, |a, s| a.max(s.abs()))
                .max(step.fixed_rows::<3>(5).norm() / tnorm);
            model = candidate;
            iterations += 1;
            lambda = (lambda / 3.0).max(1e-15);
            match normal_equations(&model, object, image) {
                Some((a2, b2, c2)) => {
                    jtj = a2;
                    jtr = b2;
                    current = c2;
                }
                None => break,
            }
            if small <= 1e-14 || decrease <= 1e-16 * next {
                converged = true;
                break;
            }
        } else {
            lambda *= 4.0;
            if lambda > 1e16 {
                // No descent direction left: at a minimum to rounding.
                converged = true;
                break;
            }
        }
    }
    Refined {
        model,
        cost: current,
        iterations,
        converged,
    }
}

/// The covariance of (f, alpha, rx, ry, rz, tx, ty, tz) at `m`: sigma2 (J^T J)^-1 over the free
/// parameters, in the physical parametrisation (f and alpha, not their logs); rows and columns
/// of fixed parameters are zero. `None` if J^T J is singular over the free parameters.
pub fn covariance(
    m: &Model,
    free: Free,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    sigma2: f64,
) -> Option<Mat8> {
    let (jtj_log, _, _) = normal_equations(m, object, image)?;
    // d r / d f = (d r / d log f) / f.
    let mut d = Vec8::repeat(1.0);
    d[0] = 1.0 / m.intrinsics.f;
    d[1] = 1.0 / m.intrinsics.alpha;
    let mut a = Mat8::from_fn(|i, j| jtj_log[(i, j)] * d[i] * d[j]);
    let mut b = Vec8::zeros();
    let mask = free.mask();
    restrict(&mut a, &mut b, &mask);
    // Scale to unit diagonal for a well-conditioned inversion.
    let s = Vec8::from_fn(|i, _| 1.0 / a[(i, i)].max(1e-300).sqrt());
    let scaled = Mat8::from_fn(|i, j| a[(i, j)] * s[i] * s[j]);
    let inv = scaled.cholesky()?.inverse();
    // Fixed parameters have no variance (their identity rows only kept the inverse regular).
    let cov = Mat8::from_fn(|i, j| {
        if mask[i] && mask[j] {
            inv[(i, j)] * s[i] * s[j] * sigma2
        } else {
            0.0
        }
    });
    cov.iter().all(|v| v.is_finite()).then_some(cov)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{general_scene, GeneralSceneSpec, Rng};

    fn model_and_points() -> (Model, Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
        let k = Intrinsics {
            f: 900.0,
            alpha: 1.2,
            cx: 300.0,
            cy: 200.0,
        };
        let s = general_scene(
            &mut Rng::new(5),
            &GeneralSceneSpec {
                intrinsics: k,
                points: 7,
                tilt: (0.3, 1.0),
            },
        );
        let mut rng = Rng::new(9);
        let noisy: Vec<_> = s
            .image
            .iter()
            .map(|q| q + Vector2::new(rng.normal(), rng.normal()))
            .collect();
        (
            Model {
                intrinsics: k,
                rotation: s.rotation,
                translation: s.translation,
            },
            s.object,
            noisy,
        )
    }

    #[test]
    fn analytic_jacobian_matches_central_differences() {
        let (m, obj, img) = model_and_points();
        for (p, q) in obj.iter().zip(&img) {
            let ([ju, jv], _) = point_jacobian(&m, p, q).unwrap();
            for k in 0..8 {
                let h = 1e-6;
                let mut e = Vec8::zeros();
                e[k] = h;
                let (_, rp) = point_jacobian(&apply_step(&m, &e), p, q).unwrap();
                let (_, rm) = point_jacobian(&apply_step(&m, &(-e)), p, q).unwrap();
                let num = (rp - rm) / (2.0 * h);
                let scale = 1.0 + ju[k].abs().max(jv[k].abs());
                assert!(
                    (num.x - ju[k]).abs() < 1e-5 * scale,
                    "u param {k}: {} vs {}",
                    num.x,
                    ju[k]
                );
                assert!(
                    (num.y - jv[k]).abs() < 1e-5 * scale,
                    "v param {k}: {} vs {}",
                    num.y,
                    jv[k]
                );
            }
        }
    }

    #[test]
    fn refinement_lowers_the_cost_to_a_stationary_point() {
        let (m, obj, img) = model_and_points();
        let start = apply_step(
            &m,
            &Vec8::from_column_slice(&[0.05, -0.03, 0.01, -0.02, 0.01, 0.05, -0.04, 0.2]),
        );
        let out = refine(
            &start,
            Free {
                f: true,
                alpha: true,
            },
            &obj,
            &img,
            100,
        );
        assert!(out.converged);
        assert!(out.cost < cost(&start, &obj, &img));
        let (_, g, _) = normal_equations(&out.model, &obj, &img).unwrap();
        assert!(g.norm() < 1e-6, "gradient {}", g.norm());
        // Fixing alpha keeps it.
        let fixed = refine(
            &start,
            Free {
                f: true,
                alpha: false,
            },
            &obj,
            &img,
            100,
        );
        assert_eq!(fixed.model.intrinsics.alpha, start.intrinsics.alpha);
        let cov = covariance(
            &out.model,
            Free {
                f: true,
                alpha: false,
            },
            &obj,
            &img,
            1.0,
        )
        .unwrap();
        assert_eq!(cov[(1, 1)], 0.0);
        assert!(cov[(0, 0)] > 0.0);
    }
}
