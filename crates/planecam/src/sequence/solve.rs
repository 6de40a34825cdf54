//! The linear algebra of a sequence step: the normal equations have one 4 x 4 block per frame,
//! coupled to its neighbours by the smoothness priors (block-tridiagonal) and to the shared
//! 11-parameter block by every frame (an arrow). The shared block is reached by the Schur
//! complement on the frames (Triggs et al. 2000, section 6.1), the frames' part solved by
//! block-tridiagonal elimination (the block Thomas algorithm; block-diagonal without
//! smoothness), so each step is linear in the number of frames. The covariance takes the
//! diagonal blocks of the inverse of the block-tridiagonal part by a forward and a backward
//! sweep.

use nalgebra::{Matrix4, SMatrix, Vector4};

use super::system::{Mat4S, MatS, VecS, NS};

/// The assembled system over the active frames: diagonal blocks `a`, the coupling `e[k]` of
/// frame k with frame k + 1 (zero without smoothness), the frames' shared columns `b`, the
/// shared block `u` and the gradients.
#[derive(Debug, Clone)]
pub(crate) struct Blocks {
    pub a: Vec<Matrix4<f64>>,
    pub e: Vec<Matrix4<f64>>,
    pub b: Vec<Mat4S>,
    pub g_l: Vec<Vector4<f64>>,
    pub u: MatS,
    pub g_s: VecS,
}

type Rhs = SMatrix<f64, 4, { NS + 1 }>;

fn inv4(m: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let c = m.cholesky()?;
    let inv = c.inverse();
    inv.iter().all(|v| v.is_finite()).then_some(inv)
}

/// The forward sweep of the block Thomas algorithm: D_k = A_k - E_{k-1}^T D_{k-1}^-1 E_{k-1}
/// and their inverses.
fn forward(a: &[Matrix4<f64>], e: &[Matrix4<f64>]) -> Option<Vec<Matrix4<f64>>> {
    let mut d_inv: Vec<Matrix4<f64>> = Vec::with_capacity(a.len());
    for k in 0..a.len() {
        let d = match k {
            0 => a[0],
            _ => a[k] - e[k - 1].transpose() * d_inv[k - 1] * e[k - 1],
        };
        d_inv.push(inv4(&d)?);
    }
    Some(d_inv)
}

/// Solves the damped system (`lambda` times the diagonal added to every diagonal entry, as
/// Marquardt's): the step (per frame, shared); `None` if it is not positive definite.
pub(crate) fn solve(blocks: &Blocks, lambda: f64) -> Option<(Vec<Vector4<f64>>, VecS)> {
    let damp = |m: &Matrix4<f64>| {
        let mut m = *m;
        for k in 0..4 {
            m[(k, k)] += lambda * m[(k, k)].max(1e-12);
        }
        m
    };
    let a: Vec<Matrix4<f64>> = blocks.a.iter().map(damp).collect();
    let mut u = blocks.u;
    for k in 0..NS {
        u[(k, k)] += lambda * blocks.u[(k, k)].max(1e-12);
    }
    let (xb, xg) = frames_solve(&a, &blocks.e, &blocks.b, &blocks.g_l)?;
    // S = U - B^T A^-1 B, b = -g_s + B^T A^-1 g_l.
    let mut s = u;
    let mut rhs = -blocks.g_s;
    for k in 0..a.len() {
        s -= blocks.b[k].transpose() * xb[k];
        rhs += blocks.b[k].transpose() * xg[k];
    }
    let s = 0.5 * (s + s.transpose());
    let ds = s.cholesky()?.solve(&rhs);
    if !ds.iter().all(|v| v.is_finite()) {
        return None;
    }
    let dl = (0..a.len()).map(|k| -(xg[k] + xb[k] * ds)).collect();
    Some((dl, ds))
}

/// A^-1 [B | g] for the block-tridiagonal A: (A^-1 B per frame, A^-1 g per frame).
#[allow(clippy::type_complexity)]
fn frames_solve(
    a: &[Matrix4<f64>],
    e: &[Matrix4<f64>],
    b: &[Mat4S],
    g: &[Vector4<f64>],
) -> Option<(Vec<Mat4S>, Vec<Vector4<f64>>)> {
    let n = a.len();
    let d_inv = forward(a, e)?;
    let rhs = |k: usize| {
        let mut r = Rhs::zeros();
        r.fixed_view_mut::<4, NS>(0, 0).copy_from(&b[k]);
        r.set_column(NS, &g[k]);
        r
    };
    let mut y: Vec<Rhs> = Vec::with_capacity(n);
    for k in 0..n {
        let yk = match k {
            0 => rhs(0),
            _ => rhs(k) - e[k - 1].transpose() * d_inv[k - 1] * y[k - 1],
        };
        y.push(yk);
    }
    let mut x = vec![Rhs::zeros(); n];
    for k in (0..n).rev() {
        x[k] = if k + 1 == n {
            d_inv[k] * y[k]
        } else {
            d_inv[k] * (y[k] - e[k] * x[k + 1])
        };
    }
    Some((
        x.iter()
            .map(|m| m.fixed_view::<4, NS>(0, 0).into_owned())
            .collect(),
        x.iter().map(|m| m.column(NS).into_owned()).collect(),
    ))
}

/// The covariance blocks of the (undamped) system's inverse: the shared block, and per frame
/// its 4 x 4 block. `None` if it is singular.
pub(crate) fn covariance(blocks: &Blocks) -> Option<(MatS, Vec<Matrix4<f64>>)> {
    let n = blocks.a.len();
    let (xb, _) = frames_solve(&blocks.a, &blocks.e, &blocks.b, &blocks.g_l)?;
    let mut s = blocks.u;
    for (b, x) in blocks.b.iter().zip(&xb) {
        s -= b.transpose() * x;
    }
    let s = 0.5 * (s + s.transpose());
    // Scaled to unit diagonal for a well-conditioned inversion.
    let d = VecS::from_fn(|i, _| 1.0 / s[(i, i)].max(1e-300).sqrt());
    let scaled = MatS::from_fn(|i, j| s[(i, j)] * d[i] * d[j]);
    let inv = scaled.cholesky()?.inverse();
    let sigma_s = MatS::from_fn(|i, j| inv[(i, j)] * d[i] * d[j]);
    // Diagonal blocks of A^-1: (D_fwd_k + D_bwd_k - A_k)^-1, the two sweeps' pivots.
    let (a, e) = (&blocks.a, &blocks.e);
    let d_fwd = forward(a, e)?;
    let mut d_bwd_inv = vec![Matrix4::zeros(); n];
    for k in (0..n).rev() {
        let d = if k + 1 == n {
            a[k]
        } else {
            a[k] - e[k] * d_bwd_inv[k + 1] * e[k].transpose()
        };
        d_bwd_inv[k] = inv4(&d)?;
    }
    let mut frames = Vec::with_capacity(n);
    for k in 0..n {
        let fwd = d_fwd[k].try_inverse()?;
        let bwd = d_bwd_inv[k].try_inverse()?;
        let block = inv4(&(fwd + bwd - a[k]))?;
        let m = block + xb[k] * sigma_s * xb[k].transpose();
        frames.push(0.5 * (m + m.transpose()));
    }
    Some((sigma_s, frames))
}
