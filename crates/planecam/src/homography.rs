//! The plane-to-image homography H of paper eq. (8): s_i (u_i, v_i, 1)^T = H (x_i, y_i, 1)^T.
//!
//! Two estimators, both on Hartley-normalized coordinates (centroid at the origin, RMS distance
//! sqrt 2), so their accuracy does not depend on the units of either point set:
//! - [`homography_4pt`]: the exact closed form for four points (projective bases, no
//!   iteration, no allocation);
//! - [`homography_dlt`]: the direct linear transform for N >= 4 points. The 2N x 9 design
//!   matrix is reduced to a 9 x 9 triangle by Givens rotations, one row at a time (no heap
//!   allocation, and no squaring of the condition number as A^T A would do), and the null
//!   vector is the right singular vector of that triangle with the smallest singular value.
//!
//! The returned H is scaled to unit Frobenius norm; its sign is not fixed here.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use crate::checks::check_counts;
use crate::error::{Arg, Degeneracy, Error, Result};

/// Relative tolerance below which a triangle of normalized points counts as degenerate
/// (twice its area, in units where the points have RMS distance sqrt 2 from their centroid).
pub const COLLINEAR_TOL: f64 = 1e-10;

/// Hartley normalization of a point set: the centroid and the scale that brings the RMS
/// distance from the centroid to sqrt 2. `None` if all points coincide.
fn hartley(points: &[Vector2<f64>]) -> Option<(Vector2<f64>, f64)> {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    // The RMS distance (one square root) rather than Hartley's mean distance: either brings the
    // points to unit scale, and this one costs one sqrt instead of N.
    let rms = (points.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / n).sqrt();
    let s = std::f64::consts::SQRT_2 / rms;
    (rms > 0.0 && s.is_finite()).then_some((c, s))
}

fn normalized(p: &Vector2<f64>, c: &Vector2<f64>, s: f64) -> Vector3<f64> {
    Vector3::new(s * (p.x - c.x), s * (p.y - c.y), 1.0)
}

fn unit_frobenius(h: Matrix3<f64>) -> Option<Matrix3<f64>> {
    let n = h.norm();
    (n > 0.0 && n.is_finite()).then(|| h * (1.0 / n))
}

/// The homography of the original points from the one `hn` of the normalized points:
/// Ti^-1 hn To with the similarities To: p -> so (p - co) and Ti: q -> si (q - ci), that is
/// To = [[so, 0, -so cox], [0, so, -so coy], [0, 0, 1]] and
/// Ti^-1 = [[1/si, 0, cix], [0, 1/si, ciy], [0, 0, 1]], multiplied out using their zeros.
fn denormalize(
    hn: &Matrix3<f64>,
    co: &Vector2<f64>,
    so: f64,
    ci: &Vector2<f64>,
    si: f64,
) -> Matrix3<f64> {
    let (c0, c1) = (hn.column(0) * so, hn.column(1) * so);
    let c2 = hn.column(2) - c0 * co.x - c1 * co.y;
    let mut h = Matrix3::from_columns(&[c0, c1, c2]);
    let inv = 1.0 / si;
    for j in 0..3 {
        let z = h[(2, j)];
        h[(0, j)] = h[(0, j)] * inv + ci.x * z;
        h[(1, j)] = h[(1, j)] * inv + ci.y * z;
    }
    h
}

/// Explains why a point set cannot fix a homography: a repeated point, a collinear triple
/// (four points) or collinearity of the whole set. Slow path, only called on failure.
pub(crate) fn diagnose_point_set(arg: Arg, points: &[Vector2<f64>]) -> Option<Degeneracy> {
    let Some((c, s)) = hartley(points) else {
        return Some(if points.len() > 1 {
            Degeneracy::RepeatedPoints {
                arg,
                first: 0,
                second: 1,
            }
        } else {
            Degeneracy::AllCollinear { arg }
        });
    };
    let q: Vec<Vector2<f64>> = points.iter().map(|p| (p - c) * s).collect();
    if let Some((first, second)) = first_repeat(&q, REPEAT_TOL) {
        return Some(Degeneracy::RepeatedPoints { arg, first, second });
    }
    if is_collinear(&q) {
        return Some(Degeneracy::AllCollinear { arg });
    }
    if q.len() == 4 {
        for omit in (0..4).rev() {
            let idx: Vec<usize> = (0..4).filter(|&k| k != omit).collect();
            let (a, b, c) = (q[idx[0]], q[idx[1]], q[idx[2]]);
            let area2 = (b - a).perp(&(c - a));
            if area2.abs() <= COLLINEAR_TOL {
                return Some(Degeneracy::CollinearTriple {
                    arg,
                    indices: [idx[0], idx[1], idx[2]],
                });
            }
        }
    }
    None
}

/// Distance (in Hartley-normalized units) below which two points count as the same point.
const REPEAT_TOL: f64 = 1e-12;

/// The first repeated point: the smallest `second` such that an earlier point lies within
/// `tol` of it, and the smallest such `first`. Expected O(N): the points are hashed into a grid
/// of cells `tol` wide, and each is compared with the points of its cell and the 8 around it (a
/// cell holds at most 4 points more than `tol` apart). Finite coordinates of moderate size (as
/// normalized points have) are assumed.
fn first_repeat(q: &[Vector2<f64>], tol: f64) -> Option<(usize, usize)> {
    use std::collections::HashMap;
    let cell = |p: &Vector2<f64>| ((p.x / tol).floor() as i64, (p.y / tol).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::with_capacity(q.len());
    for (j, p) in q.iter().enumerate() {
        let (cx, cy) = cell(p);
        let mut first: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(members) = grid.get(&(cx.saturating_add(dx), cy.saturating_add(dy)))
                else {
                    continue;
                };
                for &i in members {
                    if (q[i] - p).norm() <= tol && first.is_none_or(|f| i < f) {
                        first = Some(i);
                    }
                }
            }
        }
        if let Some(i) = first {
            return Some((i, j));
        }
        grid.entry((cx, cy)).or_default().push(j);
    }
    None
}

/// The variances of a point set along its two principal axes, (thinner, thicker) (O(N), no
/// allocation).
pub fn principal_spread(points: &[Vector2<f64>]) -> (f64, f64) {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let half_tr = 0.5 * (sxx + syy);
    let disc = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    ((half_tr - disc).max(0.0), half_tr + disc)
}

/// Whether a point set lies on one line: its thinner principal axis is below
/// sqrt([`COLLINEAR_TOL`]) of the thicker one.
pub(crate) fn is_collinear(points: &[Vector2<f64>]) -> bool {
    let (lmin, lmax) = principal_spread(points);
    !(lmin > COLLINEAR_TOL * lmax)
}

/// Why the correspondences fix no unique homography, for the error message.
fn diagnose(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Degeneracy {
    if let Some(d) = diagnose_point_set(Arg::ObjectPoints, object) {
        return d;
    }
    match diagnose_point_set(Arg::ImagePoints, image) {
        Some(Degeneracy::AllCollinear { .. }) => Degeneracy::PlaneThroughCentre,
        Some(d) => d,
        None => Degeneracy::AllCollinear {
            arg: Arg::ObjectPoints,
        },
    }
}

/// The determinants of the four triples of four homogeneous points, D[k] omitting point k.
/// The points have third coordinate 1, so det [a b c] = (b - a) x (c - a) (twice the area).
fn triple_dets(p: &[Vector3<f64>; 4]) -> [f64; 4] {
    let det = |a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>| {
        (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
    };
    [
        det(&p[1], &p[2], &p[3]),
        det(&p[0], &p[2], &p[3]),
        det(&p[0], &p[1], &p[3]),
        det(&p[0], &p[1], &p[2]),
    ]
}

/// The matrix taking the canonical projective basis e1, e2, e3, (1, 1, 1) to the four points,
/// up to scale: [D0 p0, -D1 p1, D2 p2] (Cramer's rule for [p0 p1 p2] l = p3).
fn basis_matrix(p: &[Vector3<f64>; 4], d: &[f64; 4]) -> Matrix3<f64> {
    Matrix3::from_columns(&[p[0] * d[0], p[1] * (-d[1]), p[2] * d[2]])
}

/// Exact homography from four correspondences, no three points collinear in either set.
///
/// Both point sets are normalized, each is mapped from the canonical projective basis, and
/// H = B_image B_object^-1 (with the adjugate in place of the inverse: H is defined up to scale).
pub fn homography_4pt(
    object: &[Vector2<f64>; 4],
    image: &[Vector2<f64>; 4],
) -> Result<Matrix3<f64>> {
    homography_4pt_about(object, image, &Vector2::zeros())
}

/// [`homography_4pt`] with the pixels taken relative to `image_origin` (H maps to q - origin).
///
/// Use it to get H relative to the principal point: the offset is applied to the
/// normalization, so no precision is lost to cancellation between H's rows as happens when
/// T(-pp) is applied to a pixel homography afterwards.
pub fn homography_4pt_about(
    object: &[Vector2<f64>; 4],
    image: &[Vector2<f64>; 4],
    image_origin: &Vector2<f64>,
) -> Result<Matrix3<f64>> {
    let fail = || Error::Degenerate(diagnose(object, image));
    let (co, so) = hartley(object).ok_or_else(fail)?;
    let (ci, si) = hartley(image).ok_or_else(fail)?;
    let po = object.map(|p| normalized(&p, &co, so));
    let pi = image.map(|p| normalized(&p, &ci, si));
    let (dobj, dimg) = (triple_dets(&po), triple_dets(&pi));
    if dobj
        .iter()
        .chain(dimg.iter())
        .any(|d| d.abs() <= COLLINEAR_TOL)
    {
        return Err(fail());
    }
    let bo = basis_matrix(&po, &dobj);
    let bi = basis_matrix(&pi, &dimg);
    // adj(B) = det(B) B^-1; for a 3x3 matrix adj(B)^T has the cross products of columns as rows.
    let (b0, b1, b2) = (bo.column(0), bo.column(1), bo.column(2));
    let adj = Matrix3::from_rows(&[
        b1.cross(&b2).transpose(),
        b2.cross(&b0).transpose(),
        b0.cross(&b1).transpose(),
    ]);
    let hn = bi * adj;
    unit_frobenius(denormalize(&hn, &co, so, &(ci - image_origin), si)).ok_or_else(fail)
}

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
/// [`homography_4pt_about`]).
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

/// The homography from N >= 4 correspondences: the exact closed form for N = 4, the
/// normalized DLT otherwise.
pub fn homography(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<Matrix3<f64>> {
    homography_about(object, image, &Vector2::zeros())
}

/// [`homography`] with the pixels taken relative to `image_origin` (see
/// [`homography_4pt_about`]).
pub fn homography_about(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    image_origin: &Vector2<f64>,
) -> Result<Matrix3<f64>> {
    if let (Ok(o), Ok(i)) = (
        <&[Vector2<f64>; 4]>::try_from(object),
        <&[Vector2<f64>; 4]>::try_from(image),
    ) {
        homography_4pt_about(o, i, image_origin)
    } else {
        homography_dlt_about(object, image, image_origin).map(|fit| fit.h)
    }
}

/// The plane-to-image homography of N >= 4 correspondences, with the same input checks as
/// [`crate::solve::solve_p4p`]: exact for N = 4, normalized DLT otherwise (see the module docs).
pub fn find_homography(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<Matrix3<f64>> {
    check_counts(object, image)?;
    homography(object, image)
}

/// Applies a homography to a plane point; `None` for points mapped to infinity.
pub fn apply(h: &Matrix3<f64>, p: &Vector2<f64>) -> Option<Vector2<f64>> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    (q.z != 0.0).then(|| Vector2::new(q.x / q.z, q.y / q.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_up_to_sign(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        (a - b).norm().min((a + b).norm())
    }

    fn example() -> (Matrix3<f64>, Vec<Vector2<f64>>) {
        let h = Matrix3::new(800.0, 40.0, 300.0, -20.0, 700.0, 250.0, 0.05, -0.02, 1.0);
        let pts = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.1),
            Vector2::new(0.9, 1.2),
            Vector2::new(-0.2, 0.8),
            Vector2::new(0.5, 0.4),
            Vector2::new(0.3, -0.3),
        ];
        (h / h.norm(), pts)
    }

    #[test]
    fn four_point_and_dlt_recover_a_known_homography() {
        let (h, pts) = example();
        let img: Vec<_> = pts.iter().map(|p| apply(&h, p).unwrap()).collect();
        let o4: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
        let i4: [Vector2<f64>; 4] = img[..4].try_into().unwrap();
        let h4 = homography_4pt(&o4, &i4).unwrap();
        let hd4 = homography_dlt(&pts[..4], &img[..4]).unwrap();
        let hd6 = homography_dlt(&pts, &img).unwrap();
        assert!(
            same_up_to_sign(&h4, &h) < 1e-13,
            "{}",
            same_up_to_sign(&h4, &h)
        );
        assert!(same_up_to_sign(&hd4.h, &h) < 1e-13);
        assert!(same_up_to_sign(&hd6.h, &h) < 1e-13);
        assert!(hd6.residual_ratio < 1e-13);
        assert!(hd6.uniqueness_ratio > 1e-3);
    }

    #[test]
    fn collinear_and_repeated_points_are_reported() {
        let (h, pts) = example();
        let mut o: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
        o[3] = (o[0] + o[1]) * 0.5;
        let i = o.map(|p| apply(&h, &p).unwrap());
        match homography_4pt(&o, &i) {
            Err(Error::Degenerate(Degeneracy::CollinearTriple {
                arg: Arg::ObjectPoints,
                indices,
            })) => {
                assert_eq!(indices, [0, 1, 3])
            }
            other => panic!("{other:?}"),
        }
        o[3] = o[1];
        let i = o.map(|p| apply(&h, &p).unwrap());
        assert!(matches!(
            homography_4pt(&o, &i),
            Err(Error::Degenerate(Degeneracy::RepeatedPoints {
                arg: Arg::ObjectPoints,
                first: 1,
                second: 3
            }))
        ));
        let line: Vec<_> = (0..6)
            .map(|k| Vector2::new(k as f64, 2.0 * k as f64))
            .collect();
        let img: Vec<_> = line.iter().map(|p| apply(&h, p).unwrap()).collect();
        assert!(matches!(
            homography_dlt(&line, &img),
            Err(Error::Degenerate(Degeneracy::AllCollinear {
                arg: Arg::ObjectPoints
            }))
        ));
    }

    #[test]
    fn the_first_repeat_is_found_in_linear_time_as_the_pairwise_search_would() {
        let pairwise = |q: &[Vector2<f64>], tol: f64| {
            (1..q.len()).find_map(|j| {
                (0..j)
                    .find(|&i| (q[i] - q[j]).norm() <= tol)
                    .map(|i| (i, j))
            })
        };
        let mut rng = 12345u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..200 {
            let n = 2 + trial % 40;
            // Points on a coarse lattice of spacing 0.6 tol: neighbours at 0.6, 0.85 and 1.2 tol.
            let tol = 1e-12;
            let q: Vec<_> = (0..n)
                .map(|_| {
                    Vector2::new(
                        (next() * 12.0).floor() * 0.6 * tol,
                        (next() * 12.0).floor() * 0.6 * tol,
                    )
                })
                .collect();
            assert_eq!(first_repeat(&q, tol), pairwise(&q, tol), "{q:?}");
        }
        let line: Vec<_> = (0..100_000)
            .map(|k| Vector2::new(k as f64 * 1e-5, 0.0))
            .collect();
        assert_eq!(first_repeat(&line, 1e-12), None);
    }

    #[test]
    fn collinear_images_of_a_general_quad_mean_the_plane_passes_through_the_centre() {
        let (_, pts) = example();
        let o: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
        let i = o.map(|p| Vector2::new(10.0 + 3.0 * p.x + p.y, 20.0 + 6.0 * p.x + 2.0 * p.y));
        assert!(matches!(
            homography_4pt(&o, &i),
            Err(Error::Degenerate(Degeneracy::PlaneThroughCentre))
        ));
    }
}
