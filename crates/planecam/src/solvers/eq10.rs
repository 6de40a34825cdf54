//! The linear system of the paper's eq. (10) in (u, w) = (1/f^2, 1/(alpha f)^2), formed from a
//! homography relative to the principal point, and its fixed-alpha solve. The one place these
//! coefficients are formed: the paper's solver ([`super::planar_p4pfa`]), the conditioning of
//! eq. (11) ([`crate::degeneracy`]), the single-view estimator's fixed-alpha start, the robust
//! model and the multi-view closed form ([`crate::calibrate`]) all start here.

use nalgebra::{Matrix2, Matrix3, Vector2};

/// The linear system of eq. (10) in (u, w) = (1/f^2, 1/(alpha f)^2), `a (u, w)^T = b`:
///
///   [h11 h12,          h21 h22         ] (u)   [-h31 h32       ]
///   [h11^2 - h12^2,    h21^2 - h22^2   ] (w) = [h32^2 - h31^2  ]
///
/// for a homography relative to the principal point. The one place these coefficients are
/// formed: the solver, its fixed-alpha variant and the conditioning all start here.
pub(crate) fn eq10_system(hc: &Matrix3<f64>) -> (Matrix2<f64>, Vector2<f64>) {
    let (h11, h12, h21, h22) = (hc[(0, 0)], hc[(0, 1)], hc[(1, 0)], hc[(1, 1)]);
    let (h31, h32) = (hc[(2, 0)], hc[(2, 1)]);
    (
        Matrix2::new(
            h11 * h12,
            h21 * h22,
            h11 * h11 - h12 * h12,
            h21 * h21 - h22 * h22,
        ),
        Vector2::new(-h31 * h32, h32 * h32 - h31 * h31),
    )
}

/// u = 1/f^2 for a fixed alpha from eq. (10) (the paper's reference [10], Abidi & Chandra
/// 1995): with w = u / alpha^2 each equation reads (a_i0 + a_i1 / alpha^2) u = b_i; least
/// squares over the two, each normalised by the size of its terms (for the second,
/// h11^2 + h12^2 etc., as its coefficients are differences that may cancel), so the answer is
/// scale-free. Returns (u, size), size the larger normalised coefficient: near 0 the system
/// does not determine u.
pub(crate) fn fixed_alpha_u(hc: &Matrix3<f64>, alpha: f64) -> (f64, f64) {
    let (a, b) = eq10_system(hc);
    let ia2 = 1.0 / (alpha * alpha);
    let (h11, h12, h21, h22) = (hc[(0, 0)], hc[(0, 1)], hc[(1, 0)], hc[(1, 1)]);
    let sizes = [
        a[(0, 0)].abs() + a[(0, 1)].abs() * ia2,
        (h11 * h11 + h12 * h12) + (h21 * h21 + h22 * h22) * ia2,
    ];
    let (mut num, mut den, mut size) = (0.0, 0.0, 0.0f64);
    for (i, s) in sizes.iter().enumerate() {
        let c = a[(i, 0)] + a[(i, 1)] * ia2;
        let w = 1.0 / (s * s).max(1e-300);
        num += w * c * b[i];
        den += w * c * c;
        size = size.max(c.abs() / s.max(1e-300));
    }
    (num / den, size)
}
