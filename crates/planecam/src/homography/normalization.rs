//! Hartley normalization of point sets (centroid at the origin, RMS distance sqrt 2), shared by
//! the homography estimators ([`super::dlt`], [`crate::solvers::homography_4pt`]).

use nalgebra::{Matrix3, Vector2, Vector3};

/// Relative tolerance below which a triangle of normalized points counts as degenerate
/// (twice its area, in units where the points have RMS distance sqrt 2 from their centroid).
pub const COLLINEAR_TOL: f64 = 1e-10;

/// Hartley normalization of a point set: the centroid and the scale that brings the RMS
/// distance from the centroid to sqrt 2. `None` if all points coincide.
pub(crate) fn hartley(points: &[Vector2<f64>]) -> Option<(Vector2<f64>, f64)> {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    // The RMS distance (one square root) rather than Hartley's mean distance: either brings the
    // points to unit scale, and this one costs one sqrt instead of N.
    let rms = (points.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / n).sqrt();
    let s = std::f64::consts::SQRT_2 / rms;
    (rms > 0.0 && s.is_finite()).then_some((c, s))
}

/// A point in Hartley-normalized homogeneous coordinates, s (p - c) with third coordinate 1.
pub(crate) fn normalized(p: &Vector2<f64>, c: &Vector2<f64>, s: f64) -> Vector3<f64> {
    Vector3::new(s * (p.x - c.x), s * (p.y - c.y), 1.0)
}

/// `h` scaled to unit Frobenius norm; `None` for a zero or non-finite `h`.
pub(crate) fn unit_frobenius(h: Matrix3<f64>) -> Option<Matrix3<f64>> {
    let n = h.norm();
    (n > 0.0 && n.is_finite()).then(|| h * (1.0 / n))
}

/// The homography of the original points from the one `hn` of the normalized points:
/// Ti^-1 hn To with the similarities To: p -> so (p - co) and Ti: q -> si (q - ci), that is
/// To = [[so, 0, -so cox], [0, so, -so coy], [0, 0, 1]] and
/// Ti^-1 = [[1/si, 0, cix], [0, 1/si, ciy], [0, 0, 1]], multiplied out using their zeros.
pub(crate) fn denormalize(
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
