//! Rotation helpers: the nearest rotation (paper section 6, remark 3) and the axis-angle
//! (Rodrigues) vector used by OpenCV's `rvec`.

use nalgebra::{Matrix3, Vector3};

/// Largest deviation from orthogonality, ||M^T M - I||_F, for which [`nearest_rotation`] uses
/// the Newton-Schulz iteration rather than an SVD. From 0.1 the iteration reaches rounding in
/// at most four steps (the error is squared, times 3/4, at each step).
const NEWTON_SCHULZ_MAX_DEVIATION: f64 = 0.1;

/// Deviation ||X^T X - I||_F at which the iteration stops: a few units of rounding of a
/// product of 3 x 3 matrices with entries below 1 (an SVD-based result is no closer).
const ORTHOGONAL_TOL: f64 = 8.0 * f64::EPSILON;

/// The rotation matrix nearest to `m` in the Frobenius norm (Golub & Van Loan, the paper's
/// reference [11]): with m = U S V^T, R = U diag(1, 1, det(U V^T)) V^T, so det R = +1.
///
/// This is the orthogonal factor of the polar decomposition m = R P when det m > 0. For such an
/// `m` that is already nearly orthogonal (the solver's case: its columns are orthonormal to
/// rounding) it is computed by the Newton-Schulz iteration X <- X (3 I - X^T X) / 2, which
/// converges quadratically to that polar factor, keeps det X > 0 while ||X^T X - I|| < 1, and
/// costs two 3 x 3 products per step; any other `m` takes the SVD.
///
/// Returns `None` if `m` is not finite or the decomposition fails.
#[inline]
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    // A NaN or infinite entry makes the deviation NaN, which newton_schulz refuses.
    if m.determinant() > 0.0 {
        if let Some(r) = newton_schulz(m) {
            return Some(r);
        }
    }
    nearest_rotation_svd(m)
}

/// [`nearest_rotation`] by the SVD, for any matrix.
fn nearest_rotation_svd(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = m.svd_unordered(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Some(u * d * v_t)
}

/// The polar factor of a nearly orthogonal `m` with det m > 0 (see [`nearest_rotation`]);
/// `None` if `m` is too far from orthogonal for the iteration to be used.
#[inline]
fn newton_schulz(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let mut x = *m;
    for _ in 0..6 {
        // E = X^T X - I is symmetric: its six distinct entries are the columns' dot products.
        let (c0, c1, c2) = (x.column(0), x.column(1), x.column(2));
        let (d0, d1, d2) = (c0.dot(&c0) - 1.0, c1.dot(&c1) - 1.0, c2.dot(&c2) - 1.0);
        let (o01, o02, o12) = (c0.dot(&c1), c0.dot(&c2), c1.dot(&c2));
        let deviation2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
        if deviation2 <= ORTHOGONAL_TOL * ORTHOGONAL_TOL {
            return Some(x);
        }
        if !(deviation2 < NEWTON_SCHULZ_MAX_DEVIATION * NEWTON_SCHULZ_MAX_DEVIATION) {
            return None;
        }
        // X (3 I - X^T X) / 2 = X - X E / 2.
        let e = Matrix3::new(d0, o01, o02, o01, d1, o12, o02, o12, d2);
        x -= x * e * 0.5;
    }
    None
}

/// The axis-angle vector (axis times angle in radians) of a rotation matrix, as OpenCV's
/// `Rodrigues`. Accurate near 0 and near pi.
pub fn rotation_to_rvec(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ); // = 2 sin(theta) axis
    let s = 0.5 * w.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = s.atan2(c);
    if c > -0.9 {
        // Away from pi, w / (2 sin theta) is an accurate unit axis; theta / sin theta -> 1 at 0.
        let ratio = if s > 1e-300 { theta / s } else { 1.0 };
        return w * (0.5 * ratio);
    }
    // Near pi, sin theta is small and w carries little of the axis. Use the symmetric part:
    // (R + R^T) / 2 = cos(theta) I + (1 - cos(theta)) a a^T.
    let sym = (r + r.transpose()) * 0.5;
    let aat = (sym - Matrix3::identity() * c) / (1.0 - c);
    let mut best = 0;
    for j in 1..3 {
        if aat[(j, j)] > aat[(best, best)] {
            best = j;
        }
    }
    let mut axis: Vector3<f64> = aat.column(best).normalize();
    if axis.dot(&w) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// The rotation matrix of an axis-angle vector (Rodrigues' formula).
pub fn rvec_to_rotation(rvec: &Vector3<f64>) -> Matrix3<f64> {
    let theta = rvec.norm();
    let k = rvec.cross_matrix();
    if theta < 1e-8 {
        return Matrix3::identity() + k + 0.5 * k * k;
    }
    let (s, c) = theta.sin_cos();
    Matrix3::identity() + k * (s / theta) + k * k * ((1.0 - c) / (theta * theta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rvec_round_trip_including_small_and_near_pi_angles() {
        for &(ax, ang) in &[
            ([1.0, 2.0, 3.0], 0.7),
            ([0.0, 0.0, 1.0], 1e-10),
            ([1.0, -1.0, 0.5], std::f64::consts::PI - 1e-9),
            ([0.3, 0.1, -0.9], 3.0),
        ] {
            let a = Vector3::from(ax).normalize() * ang;
            let r = rvec_to_rotation(&a);
            let back = rotation_to_rvec(&r);
            assert_relative_eq!(rvec_to_rotation(&back), r, epsilon = 1e-12);
            assert!(
                (back.norm() - ang).abs() < 1e-8,
                "{} vs {}",
                back.norm(),
                ang
            );
        }
    }

    #[test]
    fn nearest_rotation_fixes_a_perturbed_rotation_and_reflections() {
        let r = rvec_to_rotation(&Vector3::new(0.2, -0.4, 1.1));
        let noisy = r + Matrix3::from_fn(|i, j| 1e-3 * ((i * 3 + j) as f64).sin());
        let q = nearest_rotation(&noisy).unwrap();
        assert_relative_eq!(q.transpose() * q, Matrix3::identity(), epsilon = 1e-12);
        assert_relative_eq!(q.determinant(), 1.0, epsilon = 1e-12);
        assert!((q - r).norm() < 5e-3);
        let reflected = -r;
        let q = nearest_rotation(&reflected).unwrap();
        assert_relative_eq!(q.determinant(), 1.0, epsilon = 1e-12);
        assert!(nearest_rotation(&Matrix3::from_element(f64::NAN)).is_none());
    }
}
