//! The normalized direct linear transform for N >= 4 correspondences (paper eq. 8 over all
//! points): through the block structure of its normal equations, with the orthogonal (Givens)
//! reduction where those are ill-conditioned; optionally weighted.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::diagnosis::{diagnose, is_collinear};
use super::normalization::{denormalize, hartley, unit_frobenius, COLLINEAR_TOL};
use crate::error::{Error, Result};

/// Quality figures of a DLT fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DltFit {
    /// The homography, unit Frobenius norm.
    pub h: Matrix3<f64>,
    /// Smallest singular value of the normalized design matrix over its scale (the largest
    /// singular value, or the root of the sum of all squared ones, which is within a factor 3
    /// of it): 0 for exact data, grows with noise.
    pub residual_ratio: f64,
    /// Second-smallest singular value over the same scale (or a lower bound of it): near 0
    /// when H is not unique.
    pub uniqueness_ratio: f64,
}

/// Applies the Givens rotations that fold one row into the upper triangle `r`.
pub(crate) fn givens_fold(r: &mut SMatrix<f64, 9, 9>, mut row: [f64; 9]) {
    for k in 0..9 {
        if row[k] == 0.0 {
            continue;
        }
        let (a, b) = (r[(k, k)], row[k]);
        let rho = a.hypot(b);
        let (c, s) = (a / rho, b / rho);
        for j in k..9 {
            let (x, y) = (r[(k, j)], row[j]);
            r[(k, j)] = c * x + s * y;
            row[j] = -s * x + c * y;
        }
    }
}

/// Normalized direct linear transform for N >= 4 correspondences (no length checks here:
/// the caller validates the input).
pub fn homography_dlt(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<DltFit> {
    homography_dlt_about(object, image, &Vector2::zeros())
}

/// [`homography_dlt`] with the pixels taken relative to `image_origin` (see
/// [`crate::solvers::homography_4pt::homography_4pt_about`]).
pub fn homography_dlt_about(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    image_origin: &Vector2<f64>,
) -> Result<DltFit> {
    homography_dlt_weighted_about(object, image, None, image_origin)
}

/// The weighted DLT: point i's two equations are scaled by sqrt(`weights[i]`) (weights >= 0,
/// finite; `None` for all ones). Used by the robust estimator's local optimization
/// ([`crate::robust`]) as an iteratively reweighted least-squares step.
pub fn homography_dlt_weighted_about(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    weights: Option<&[f64]>,
    image_origin: &Vector2<f64>,
) -> Result<DltFit> {
    let fail = || Error::Degenerate(diagnose(object, image));
    let (co, so) = hartley(object).ok_or_else(fail)?;
    let (ci, si) = hartley(image).ok_or_else(fail)?;
    let fit = match reduced_dlt(object, image, weights, (&co, so), (&ci, si)) {
        Some(fit) => fit,
        // Ill-conditioned normal equations: the orthogonal (Givens) path keeps the digits.
        None => givens_dlt(object, image, weights, (&co, so), (&ci, si)).ok_or_else(fail)?,
    };
    // Collinear images of non-collinear points: the plane passes through the camera centre.
    // H is then singular; refuse it rather than decompose it.
    if is_collinear(image) {
        return Err(fail());
    }
    let h =
        unit_frobenius(denormalize(&fit.h, &co, so, &(ci - image_origin), si)).ok_or_else(fail)?;
    Ok(DltFit { h, ..fit })
}

/// Largest ratio sigma_max / sigma_2 of the normalized design matrix for which the normal
/// equations are used: their rounding error grows like eps (sigma_max / sigma_2)^2 against
/// eps sigma_max / sigma_2 for the orthogonal reduction, so up to 1e3 they lose at most
/// 1e-10 relative, and one step of iterative refinement (below) brings it back.
const NORMAL_EQUATIONS_MAX_RATIO: f64 = 1e3;

/// The DLT through the block structure of its normal equations (no 2N x 9 matrix, no 9 x 9
/// eigenproblem).
///
/// With X = (x, y, 1) and the normalized pixels (u, v), the two rows of a point are
/// (-X, 0, u X) and (0, -X, v X), so A^T A = [[M, 0, -Mu], [0, M, -Mv], [-Mu, -Mv, Mr]] with
/// M = sum w X X^T, Mu = sum w u X X^T, Mv = sum w v X X^T, Mr = sum w (u^2 + v^2) X X^T:
/// 24 sums of monomials. For the smallest eigenpair A^T A h = lambda h, the first two blocks
/// give h1 = (M - lambda)^-1 Mu h3 and h2 = (M - lambda)^-1 Mv h3, and the last one the 3 x 3
/// symmetric problem S(lambda) h3 = lambda h3, S(l) = Mr - Mu (M - l)^-1 Mu - Mv (M - l)^-1 Mv
/// (the Schur complement). lambda is 0 on exact data and small against the eigenvalues of M
/// otherwise, so we solve S(0) (the exact answer on exact data) and then take one Newton step
/// for the eigenpair of the full 9 x 9 matrix (a bordered system, so h stays of unit norm),
/// with the residuals evaluated from the points rather than from the sums: that is iterative
/// refinement in the manner of the corrected semi-normal equations (A. Björck, "Stability
/// analysis of the method of seminormal equations for linear least squares problems", Linear
/// Algebra Appl. 88/89, 1987), which restores the accuracy of an orthogonal method when
/// sigma_max / sigma_2 is moderate, and the Newton step the |h| = 1 eigenvector on noisy data.
///
/// `None` when M or S are too ill-conditioned (then [`givens_dlt`] is used).
fn reduced_dlt(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    weights: Option<&[f64]>,
    (co, so): (&Vector2<f64>, f64),
    (ci, si): (&Vector2<f64>, f64),
) -> Option<DltFit> {
    // sums[k][m]: k = weight class (1, u, v, u^2 + v^2), m = monomial (xx, xy, x, yy, y, 1).
    let mut sums = [[0.0f64; 6]; 4];
    for (i, (p, q)) in object.iter().zip(image).enumerate() {
        let (x, y) = (so * (p.x - co.x), so * (p.y - co.y));
        let (u, v) = (si * (q.x - ci.x), si * (q.y - ci.y));
        let w = weights.map_or(1.0, |w| w[i]);
        let mono = [x * x, x * y, x, y * y, y, 1.0];
        let cls = [w, w * u, w * v, w * (u * u + v * v)];
        for (row, c) in sums.iter_mut().zip(cls) {
            for (s, m) in row.iter_mut().zip(mono) {
                *s += c * m;
            }
        }
    }
    let sym = |s: &[f64; 6]| Matrix3::new(s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5]);
    let (m, mu, mv, mr) = (sym(&sums[0]), sym(&sums[1]), sym(&sums[2]), sym(&sums[3]));
    if !(m.iter().chain(mr.iter()).all(|v| v.is_finite())) {
        return None;
    }
    let scale = 2.0 * m.trace() + mr.trace(); // trace of A^T A = sum of sigma^2
    if !(scale > 0.0) {
        return None;
    }
    let max_ratio2 = NORMAL_EQUATIONS_MAX_RATIO * NORMAL_EQUATIONS_MAX_RATIO;
    // The smallest eigenvector of S(0), with h1, h2 from h3.
    let chol = m.cholesky()?;
    let lmin = chol.l().diagonal().min();
    if !(lmin * lmin * max_ratio2 > scale) {
        return None;
    }
    let (yu, yv) = (chol.solve(&mu), chol.solve(&mv));
    let s = mr - mu * yu - mv * yv;
    let eig = ((s + s.transpose()) * 0.5).symmetric_eigen();
    let ev = eig.eigenvalues;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| ev[a].total_cmp(&ev[b]));
    let h3: Vector3<f64> = eig.eigenvectors.column(order[0]).into();
    let mu2 = ev[order[1]];
    // sigma_2^2 is at least about the second eigenvalue of S (interlacing of the Schur
    // complement); refuse to go on when it is small against the scale.
    if !(mu2 * max_ratio2 > scale) {
        return None;
    }
    let (h1, h2) = (yu * h3, yv * h3);
    let h = [h1, h2, h3];
    let mut hv = SVector::<f64, 9>::from_iterator(h.iter().flat_map(|c| c.iter().copied()));
    hv /= hv.norm();
    // One step of iterative refinement: minimise |A (h + d)| over d orthogonal to h, with the
    // gradient g = A^T A h - lambda h evaluated from the points (not from the sums).
    let mut g = SVector::<f64, 9>::zeros();
    let mut res2 = 0.0;
    for (i, (p, q)) in object.iter().zip(image).enumerate() {
        let (x, y) = (so * (p.x - co.x), so * (p.y - co.y));
        let (u, v) = (si * (q.x - ci.x), si * (q.y - ci.y));
        let w = weights.map_or(1.0, |w| w[i]);
        let d3 = hv[6] * x + hv[7] * y + hv[8];
        let r1 = w * (u * d3 - (hv[0] * x + hv[1] * y + hv[2]));
        let r2 = w * (v * d3 - (hv[3] * x + hv[4] * y + hv[5]));
        let (s1, s2) = (r1 * x, r1 * y);
        g[0] -= s1;
        g[1] -= s2;
        g[2] -= r1;
        let (t1, t2) = (r2 * x, r2 * y);
        g[3] -= t1;
        g[4] -= t2;
        g[5] -= r2;
        let c = r1 * u + r2 * v;
        g[6] += c * x;
        g[7] += c * y;
        g[8] += c;
        res2 += (r1 * (u * d3 - (hv[0] * x + hv[1] * y + hv[2])))
            + (r2 * (v * d3 - (hv[3] * x + hv[4] * y + hv[5])));
    }
    if !(g.iter().all(|v| v.is_finite())) {
        return None;
    }
    let lambda = res2.max(0.0);
    let g = g - hv * lambda;
    // (A^T A - lambda I) d = -g with d orthogonal to h: the bordered 10 x 10 system.
    let mut big = SMatrix::<f64, 10, 10>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            big[(i, j)] = m[(i, j)];
            big[(3 + i, 3 + j)] = m[(i, j)];
            big[(6 + i, 6 + j)] = mr[(i, j)];
            big[(i, 6 + j)] = -mu[(i, j)];
            big[(6 + j, i)] = -mu[(i, j)];
            big[(3 + i, 6 + j)] = -mv[(i, j)];
            big[(6 + j, 3 + i)] = -mv[(i, j)];
        }
    }
    for i in 0..9 {
        big[(i, i)] -= lambda;
        big[(i, 9)] = hv[i];
        big[(9, i)] = hv[i];
    }
    let mut rhs = SVector::<f64, 10>::zeros();
    for i in 0..9 {
        rhs[i] = -g[i];
    }
    let d = big.lu().solve(&rhs)?;
    let mut refined = hv + SVector::<f64, 9>::from_iterator(d.iter().take(9).copied());
    refined /= refined.norm();
    if !refined.iter().all(|v| v.is_finite()) {
        return None;
    }
    let hn = Matrix3::new(
        refined[0], refined[1], refined[2], refined[3], refined[4], refined[5], refined[6],
        refined[7], refined[8],
    );
    Some(DltFit {
        h: hn,
        residual_ratio: (lambda / scale).sqrt(),
        uniqueness_ratio: (mu2 / scale).sqrt(),
    })
}

/// The DLT by an orthogonal reduction: the 2N x 9 design matrix is reduced to a 9 x 9
/// triangle by Givens rotations, one row at a time (no squaring of the condition number), and
/// the null vector is the right singular vector of that triangle with the smallest singular
/// value. Returns the homography of the normalized points. Slower than [`reduced_dlt`]; used
/// where that one declines.
fn givens_dlt(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    weights: Option<&[f64]>,
    (co, so): (&Vector2<f64>, f64),
    (ci, si): (&Vector2<f64>, f64),
) -> Option<DltFit> {
    let mut r = SMatrix::<f64, 9, 9>::zeros();
    for (i, (p, q)) in object.iter().zip(image).enumerate() {
        let (x, y) = (so * (p.x - co.x), so * (p.y - co.y));
        let (u, v) = (si * (q.x - ci.x), si * (q.y - ci.y));
        let w = weights.map_or(1.0, |w| w[i].sqrt());
        // u (h3 . X) - (h1 . X) = 0 and v (h3 . X) - (h2 . X) = 0, X = (x, y, 1).
        let row1 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u].map(|a| a * w);
        let row2 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v].map(|a| a * w);
        givens_fold(&mut r, row1);
        givens_fold(&mut r, row2);
    }
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = r.svd_unordered(false, true);
    let v_t = svd.v_t?;
    let sv = svd.singular_values;
    let mut order: [usize; 9] = std::array::from_fn(|i| i);
    order.sort_by(|&a, &b| sv[a].total_cmp(&sv[b]));
    let (smin, s2, smax) = (sv[order[0]], sv[order[1]], sv[order[8]]);
    if !(smax > 0.0) || s2 <= COLLINEAR_TOL * smax {
        return None;
    }
    let hv = v_t.row(order[0]);
    let h = Matrix3::new(
        hv[0], hv[1], hv[2], hv[3], hv[4], hv[5], hv[6], hv[7], hv[8],
    );
    Some(DltFit {
        h,
        residual_ratio: smin / smax,
        uniqueness_ratio: s2 / smax,
    })
}
