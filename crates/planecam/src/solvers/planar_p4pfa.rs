//! The paper's solver: f, alpha, R and t from the homography of a plane (Hu, Lei & Wu 2001,
//! section 3, eqs. 8-10; uniqueness eq. 11).
//!
//! With the principal point known, write H_c = T H for the homography relative to it
//! (T translates pixels by -(cx, cy)). Then (eq. 9)
//!
//!   s H_c = diag(f, alpha f, 1) (r1 r2 t),
//!
//! and r1 . r2 = 0, |r1| = |r2| give the linear system (eq. 10) in u = 1/f^2, w = 1/(alpha f)^2:
//!
//!   h11 h12 u + h21 h22 w = -h31 h32
//!   (h11^2 - h12^2) u + (h21^2 - h22^2) w = h32^2 - h31^2.
//!
//! Both equations are homogeneous of degree two in H, so the overall scale of H drops out.
//! We solve it by Cramer's rule after checking the conditioning of eq. (11)
//! ([`crate::degeneracy`]). Then f = 1/sqrt(u), alpha = sqrt(u / w).
//!
//! The pose (eq. 9): with K0 = diag(f, alpha f, 1), the columns (m1 m2 m3) of K0^-1 H_c are
//! s^-1 (r1 r2 t). Because f and alpha solve eq. (10) exactly, |m1| = |m2| and m1 . m2 = 0 hold
//! to rounding for any H, noisy or not: the arithmetic and geometric means of |m1| and |m2|
//! coincide. We divide by the geometric mean sqrt(|m1| |m2|), which is also the choice that
//! stays meaningful when f or alpha are given rather than solved (it makes |r1| |r2| = 1).
//! The sign of s is the one that puts the points in front of the camera (positive depth
//! h31 x + h32 y + h33, up to the sign of s). r3 = r1 x r2 (eq. 7), and R is replaced by the
//! nearest rotation (section 6, remark 3), which here only removes rounding.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::eq10::eq10_system;
use crate::camera::Intrinsics;
use crate::degeneracy::{classify, system_conditioning};
use crate::error::{Degeneracy, Error, Result};
use crate::rotation::nearest_rotation;

/// The output of [`solve_from_homography`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarP4pfa {
    pub intrinsics: Intrinsics,
    /// World (plane) to camera rotation.
    pub rotation: Matrix3<f64>,
    /// World (plane) to camera translation.
    pub translation: Vector3<f64>,
    /// The conditioning kappa of eq. (10)/(11), in [0, 1]; see [`crate::degeneracy`].
    pub conditioning: f64,
    /// The homography, unit Frobenius norm, signed so that points in front of the camera map
    /// to a positive third coordinate.
    pub homography: Matrix3<f64>,
}

/// f, alpha, R, t from the plane-to-image homography `hc` **relative to the principal point**
/// (it maps plane points to pixels minus `pp`; any scale), the principal point `pp` (for the
/// returned intrinsics and pixel homography), and the plane points `object` (used to choose
/// the sign and to classify degeneracy). `degeneracy_tol` is the threshold on kappa.
///
/// Estimate `hc` with [`crate::homography::homography_about`] and origin `pp`: that keeps the
/// digits that forming T(-pp) H from a pixel homography would cancel.
pub fn solve_from_homography(
    hc: &Matrix3<f64>,
    pp: &Vector2<f64>,
    object: &[Vector2<f64>],
    degeneracy_tol: f64,
) -> Result<PlanarP4pfa> {
    let hc = *hc;
    // Which side of the camera: the depth of a point is s^-1 (h31 x + h32 y + h33), so all points
    // must give this the same sign (eq. 9); the sign of s is chosen to make them positive.
    let depth = |p: &Vector2<f64>| hc[(2, 0)] * p.x + hc[(2, 1)] * p.y + hc[(2, 2)];
    let (positive, negative) = object.iter().fold((0, 0), |(pos, neg), p| {
        let d = depth(p);
        (pos + usize::from(d > 0.0), neg + usize::from(d < 0.0))
    });
    let behind = positive.min(negative) + (object.len() - positive - negative);
    if behind > 0 {
        return Err(Error::Degenerate(Degeneracy::PointsBehindCamera {
            count: behind,
        }));
    }
    let side = if negative > positive { -1.0 } else { 1.0 };
    // Eq. (11): is the system of eq. (10) regular?
    let (a, b) = eq10_system(&hc);
    let kappa = system_conditioning(&a);
    if !(kappa > degeneracy_tol) {
        return Err(Error::Degenerate(classify(&hc, object, kappa)));
    }
    // Eq. (10), by Cramer's rule.
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let u = (b[0] * a[(1, 1)] - a[(0, 1)] * b[1]) / det;
    let w = (a[(0, 0)] * b[1] - b[0] * a[(1, 0)]) / det;
    if !(u > 0.0 && w > 0.0 && u.is_finite() && w.is_finite()) {
        return Err(Error::NoRealSolution { u, w });
    }
    // 1/f = sqrt(u) and 1/fy = sqrt(w): K0^-1 is diag(sqrt u, sqrt w, 1), no division needed.
    let (su, sw) = (u.sqrt(), w.sqrt());
    let f = 1.0 / su;
    let alpha = su / sw;

    // Eq. (9): the columns of K0^-1 H_c are proportional to r1, r2, t.
    let (h11, h12, h13) = (hc[(0, 0)], hc[(0, 1)], hc[(0, 2)]);
    let (h21, h22, h23) = (hc[(1, 0)], hc[(1, 1)], hc[(1, 2)]);
    let (h31, h32, h33) = (hc[(2, 0)], hc[(2, 1)], hc[(2, 2)]);
    let m1 = Vector3::new(h11 * su, h21 * sw, h31);
    let m2 = Vector3::new(h12 * su, h22 * sw, h32);
    let m3 = Vector3::new(h13 * su, h23 * sw, h33);
    let scale = side / (m1.norm_squared() * m2.norm_squared()).sqrt().sqrt();

    let r1 = m1 * scale;
    let r2 = m2 * scale;
    let t = m3 * scale;
    let r3 = r1.cross(&r2);
    let rotation = nearest_rotation(&Matrix3::from_columns(&[r1, r2, r3]))
        .ok_or(Error::NoRealSolution { u, w })?;
    // The pixel homography T(pp) H_c, signed so points in front map to a positive w.
    let mut h = hc;
    for j in 0..3 {
        h[(0, j)] += pp.x * hc[(2, j)];
        h[(1, j)] += pp.y * hc[(2, j)];
    }
    let sign = scale.signum() / h.norm();
    Ok(PlanarP4pfa {
        intrinsics: Intrinsics {
            f,
            alpha,
            cx: pp.x,
            cy: pp.y,
        },
        rotation,
        translation: t,
        conditioning: kappa,
        homography: h * sign,
    })
}
