//! What the refinement says about its uncertainty: the covariance of the estimate (the inverse
//! of J^T W J by blocks, [`covariance`]) and the one-step jackknife over views
//! ([`leave_one_out`]).

use nalgebra::{Matrix6, SMatrix, Vector6};

use super::dense::Cholesky;
use super::normal::{apply_intrinsics, assemble, eliminate, System};
use super::system::{Mat9, Vec9};
use super::types::{Pose, Problem};
use crate::camera::Camera;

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
    /// The intrinsics, in [`crate::camera::INTRINSIC_NAMES`] order; zero rows and columns for fixed ones.
    pub intrinsics: SMatrix<f64, 9, 9>,
    /// Each view's pose, in [`super::POSE_NAMES`] order.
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

pub(super) fn covariance_of(
    system: &System,
    problem: &Problem<'_>,
    camera: &Camera,
) -> Option<Covariance> {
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
