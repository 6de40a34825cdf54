//! The normal equations of the reprojection error, by blocks: one intrinsics block shared by
//! all views and one 6-parameter pose block per view (Triggs et al., "Bundle adjustment: a
//! modern synthesis", 2000, section 6.1: the Schur complement on the pose blocks).

use nalgebra::{Matrix6, SMatrix, SVector, Vector2, Vector3, Vector6};

use super::{Pose, Problem};
use crate::camera::Camera;

pub(crate) type Mat9 = SMatrix<f64, 9, 9>;
pub(crate) type Vec9 = SVector<f64, 9>;
pub(crate) type Mat96 = SMatrix<f64, 9, 6>;

/// One view's share of the normal equations, in the compact order (free intrinsics, then the
/// pose): the upper triangle of J^T J and J^T r, weighted by 1 / pixel_sigma^2.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ViewSystem {
    /// Intrinsics-intrinsics block (only the first `free.len()` rows and columns are used).
    pub u: Mat9,
    /// Intrinsics-pose block.
    pub w: Mat96,
    /// Pose-pose block.
    pub v: Matrix6<f64>,
    pub g_c: Vec9,
    pub g_p: Vector6<f64>,
    /// Sum of squared pixel residuals (unweighted), px^2.
    pub pixel_cost: f64,
}

/// The residual of one point and its two Jacobian rows in the compact order (the estimated
/// intrinsics, then rx, ry, rz, tx, ty, tz); `None` if the point is not in front of the camera.
#[inline(always)]
fn point_rows<const N: usize>(
    camera: &Camera,
    free: &[usize],
    log_scale: &[f64; 9],
    distortion_columns: bool,
    pose: &Pose,
    p: &Vector2<f64>,
    q: &Vector2<f64>,
) -> Option<([f64; N], [f64; N], Vector2<f64>)> {
    let r = &pose.rotation;
    // Plane points have z = 0: R X = x r1 + y r2.
    let xr = r.column(0) * p.x + r.column(1) * p.y;
    let xc = xr + pose.translation;
    let (uv, jx, ji) = camera.project_with_jacobians_of(&xc, distortion_columns)?;
    let nc = N - 6;
    let mut a = [0.0; N];
    let mut b = [0.0; N];
    for (k, &index) in free.iter().enumerate().take(nc) {
        // f and alpha are optimised in the log: d / d log x = x d / dx.
        a[k] = ji[(0, index)] * log_scale[index];
        b[k] = ji[(1, index)] * log_scale[index];
    }
    // d X_cam / d rotation increment = -[xr]x, so each row is xr x (its d / d X_cam).
    let (ju, jv) = (
        Vector3::new(jx[(0, 0)], jx[(0, 1)], jx[(0, 2)]),
        Vector3::new(jx[(1, 0)], jx[(1, 1)], jx[(1, 2)]),
    );
    let (ru, rv) = (xr.cross(&ju), xr.cross(&jv));
    a[nc..nc + 3].copy_from_slice(ru.as_slice());
    a[nc + 3..].copy_from_slice(ju.as_slice());
    b[nc..nc + 3].copy_from_slice(rv.as_slice());
    b[nc + 3..].copy_from_slice(jv.as_slice());
    Some((a, b, uv - q))
}

/// The normal equations of one view; `None` if a point is not in front of the camera.
pub(crate) fn view_system(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<ViewSystem> {
    // One monomorphized accumulation per block size (6 pose parameters plus the estimated
    // intrinsics), so that the rank-one updates are unrolled and vectorized.
    macro_rules! dispatch {
        ($($n:literal)*) => {
            match problem.free.len() + 6 {
                $($n => accumulate::<$n>(problem, camera, pose, view),)*
                _ => unreachable!("at most 9 intrinsics"),
            }
        };
    }
    dispatch!(6 7 8 9 10 11 12 13 14 15)
}

fn accumulate<const N: usize>(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<ViewSystem> {
    let free = problem.free.indices();
    let params = camera.params();
    let log_scale: [f64; 9] = std::array::from_fn(|i| if i < 2 { params[i] } else { 1.0 });
    let distortion_columns = free.iter().any(|&i| i >= 4);
    let data = &problem.views[view];
    // The upper triangle of J^T J, by rows; J^T r.
    let mut h = [[0.0f64; N]; N];
    let mut g = [0.0f64; N];
    let mut pixel_cost = 0.0;
    for (p, q) in data.object.iter().zip(data.image) {
        let (a, b, res) =
            point_rows::<N>(camera, free, &log_scale, distortion_columns, pose, p, q)?;
        pixel_cost += res.x * res.x + res.y * res.y;
        for i in 0..N {
            let (ai, bi) = (a[i], b[i]);
            g[i] += ai * res.x + bi * res.y;
            for j in i..N {
                h[i][j] += ai * a[j] + bi * b[j];
            }
        }
    }
    let wt = problem.weight();
    let nc = N - 6;
    let at = |i: usize, j: usize| if i <= j { h[i][j] } else { h[j][i] } * wt;
    Some(ViewSystem {
        u: Mat9::from_fn(|i, j| if i < nc && j < nc { at(i, j) } else { 0.0 }),
        w: Mat96::from_fn(|i, j| if i < nc { at(i, nc + j) } else { 0.0 }),
        v: Matrix6::from_fn(|i, j| at(nc + i, nc + j)),
        g_c: Vec9::from_fn(|i, _| if i < nc { g[i] * wt } else { 0.0 }),
        g_p: Vector6::from_fn(|i, _| g[nc + i] * wt),
        pixel_cost,
    })
}

/// The sum of squared pixel residuals of one view; `None` if a point is not in front.
pub(crate) fn view_cost(
    camera: &Camera,
    pose: &Pose,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> Option<f64> {
    let r = &pose.rotation;
    let (r1, r2) = (r.column(0), r.column(1));
    let mut cost = 0.0;
    for (p, q) in object.iter().zip(image) {
        let xc = r1 * p.x + r2 * p.y + pose.translation;
        cost += (camera.project(&xc)? - q).norm_squared();
    }
    Some(cost)
}

/// The prior terms: their contribution to the intrinsics block and gradient (compact order,
/// log parametrisation of f and alpha) and their cost sum ((x - mean) / sigma)^2.
pub(crate) fn prior_terms(problem: &Problem<'_>, camera: &Camera) -> (Vec9, Vec9, f64) {
    let params = camera.params();
    let mut diag = Vec9::zeros();
    let mut grad = Vec9::zeros();
    let mut cost = 0.0;
    for (k, &index) in problem.free.indices().iter().enumerate() {
        let (rho, j) = match problem.modes.0[index] {
            super::Mode::Prior { mean, sigma } => (
                (params[index] - mean) / sigma,
                if index < 2 { params[index] } else { 1.0 } / sigma,
            ),
            // Parameters under a log-normal prior are optimised in the log (f and alpha).
            super::Mode::LogPrior { median, sigma_log } => {
                ((params[index] / median).ln() / sigma_log, 1.0 / sigma_log)
            }
            _ => continue,
        };
        diag[k] = j * j;
        grad[k] = j * rho;
        cost += rho * rho;
    }
    (diag, grad, cost)
}
