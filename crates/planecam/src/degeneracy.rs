//! When do four coplanar points fail to fix f and alpha? (paper eq. 11 and appendix)
//!
//! Write H_c for the homography relative to the principal point, with rows
//! h_1 = (h11, h12), h_2 = (h21, h22), h_3 = (h31, h32) restricted to its first two columns.
//! The system of eq. (10) has the coefficient columns
//!
//!   m_1 = (2 h11 h12, h11^2 - h12^2),   m_2 = (2 h21 h22, h21^2 - h22^2)
//!
//! (the first equation doubled, which changes nothing in its solution). Eq. (11) asks for
//! det [m_1 m_2] != 0. We measure how far from singular the system is by the **conditioning**
//!
//!   kappa = |det [m_1 m_2]| / (|m_1| |m_2|) = |sin(angle between m_1 and m_2)|, in [0, 1].
//!
//! kappa is scale-free: it does not change when H is scaled, when its rows are scaled (so it
//! does not depend on f, alpha or the pixel unit), or when the object frame is moved, rotated or
//! mirrored within its plane, or rescaled. With the plane normal n = R e_3 = (r13, r23, r33)
//! in the camera frame, it is a function of the geometry alone:
//!
//!   kappa = 2 |n_x n_y n_z| / ((1 - n_x^2)(1 - n_y^2)),
//!
//! which vanishes exactly when the plane is parallel to a camera axis (the appendix: r13 = 0,
//! r23 = 0 or r33 = 0). The relative error of f and alpha is about the relative error of H
//! divided by kappa, so kappa is also the number to watch for noise amplification.
//!
//! Which axis: with h_1 ~ (r11, r12), h_2 ~ (r21, r22), h_3 ~ (r31, r32) (rows of R up to
//! scale), kappa = 2 |sin(h_1, h_2)| |cos(h_1, h_2)|, and
//! - |sin(h_1, h_2)| ~ |r33|: rows 1 and 2 parallel means the plane is parallel to the z axis;
//! - |cos(h_1, h_2)| ~ |r13 r23|: then r13 = 0 (x axis) makes h_1 orthogonal to h_3, r23 = 0
//!   (y axis) makes h_2 orthogonal to h_3, and both (fronto-parallel) make h_3 vanish, which we
//!   detect scale-free as a relative depth variation across the points below
//!   [`FRONTO_DEPTH_TOL`].

use nalgebra::{Matrix2, Matrix3, Vector2};

use crate::error::{Axis, Degeneracy};
use crate::solvers::eq10::eq10_system;

/// Default threshold on the conditioning kappa below which the solver reports the
/// configuration as degenerate. At kappa = 1e-6 a relative error of 1e-12 in H already moves f
/// by a relative 1e-6; exact degeneracy gives kappa at rounding level (about 1e-16).
/// Callers with noisy data should apply a stricter, noise-aware threshold of their own
/// (the solution reports kappa).
pub const DEFAULT_DEGENERACY_TOL: f64 = 1e-6;

/// Relative depth variation across the points below which a degenerate plane counts as
/// parallel to the image plane rather than to one axis.
pub const FRONTO_DEPTH_TOL: f64 = 1e-6;

/// The conditioning kappa of an eq. (10) matrix (see the module docs): the sine of the angle
/// between its columns once the first equation is doubled.
pub(crate) fn system_conditioning(a: &Matrix2<f64>) -> f64 {
    let m1 = Vector2::new(2.0 * a[(0, 0)], a[(1, 0)]);
    let m2 = Vector2::new(2.0 * a[(0, 1)], a[(1, 1)]);
    let denom = (m1.norm_squared() * m2.norm_squared()).sqrt();
    if denom > 0.0 {
        (m1.perp(&m2).abs() / denom).min(1.0)
    } else {
        0.0
    }
}

/// The conditioning kappa of eq. (10) for a homography relative to the principal point.
pub fn conditioning(hc: &Matrix3<f64>) -> f64 {
    system_conditioning(&eq10_system(hc).0)
}

fn abs_cos(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let d = a.norm() * b.norm();
    if d > 0.0 {
        (a.dot(b) / d).abs()
    } else {
        0.0
    }
}

fn abs_sin(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let d = a.norm() * b.norm();
    if d > 0.0 {
        (a.perp(b) / d).abs()
    } else {
        0.0
    }
}

/// Which degeneracy of eq. (11) a homography (relative to the principal point) with a small
/// conditioning shows. `object` are the plane points, used for the fronto-parallel test.
pub fn classify(hc: &Matrix3<f64>, object: &[Vector2<f64>], conditioning: f64) -> Degeneracy {
    let row = |i: usize| Vector2::new(hc[(i, 0)], hc[(i, 1)]);
    let (h1, h2, h3) = (row(0), row(1), row(2));
    if abs_sin(&h1, &h2) <= abs_cos(&h1, &h2) {
        return Degeneracy::ParallelToAxis {
            axis: Axis::Z,
            conditioning,
        };
    }
    // Relative variation of the projective depth h31 x + h32 y + h33 over the points.
    let depths = object
        .iter()
        .map(|p| hc[(2, 0)] * p.x + hc[(2, 1)] * p.y + hc[(2, 2)]);
    let (lo, hi, big) = depths.fold(
        (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64),
        |(lo, hi, big), d| (lo.min(d), hi.max(d), big.max(d.abs())),
    );
    if big == 0.0 || (hi - lo) <= FRONTO_DEPTH_TOL * big {
        return Degeneracy::FrontoParallel { conditioning };
    }
    let axis = if abs_cos(&h1, &h3) <= abs_cos(&h2, &h3) {
        Axis::X
    } else {
        Axis::Y
    };
    Degeneracy::ParallelToAxis { axis, conditioning }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rvec_to_rotation;
    use nalgebra::Vector3;

    /// H_c = K0 (r1 r2 t) for a rotation, up to an arbitrary scale.
    fn hc(r: &Matrix3<f64>, f: f64, alpha: f64, scale: f64) -> Matrix3<f64> {
        let k0 = Matrix3::from_diagonal(&Vector3::new(f, alpha * f, 1.0));
        k0 * Matrix3::from_columns(&[
            r.column(0).into(),
            r.column(1).into(),
            Vector3::new(0.1, -0.2, 5.0),
        ]) * scale
    }

    #[test]
    fn conditioning_is_the_geometric_formula_and_scale_free() {
        for rv in [
            Vector3::new(0.3, 0.5, 0.2),
            Vector3::new(-0.8, 0.1, 1.0),
            Vector3::new(0.05, 0.6, -2.0),
        ] {
            let r = rvec_to_rotation(&rv);
            let n = r.column(2);
            let expect = 2.0 * (n.x * n.y * n.z).abs() / ((1.0 - n.x * n.x) * (1.0 - n.y * n.y));
            for (f, alpha, scale) in [(500.0, 1.0, 1.0), (5000.0, 0.3, -1e-3), (50.0, 3.0, 7.0)] {
                let k = conditioning(&hc(&r, f, alpha, scale));
                assert!((k - expect).abs() < 1e-12, "{k} vs {expect}");
            }
        }
    }

    #[test]
    fn classify_names_the_axis() {
        let pts = [
            Vector2::new(-1.0, -1.0),
            Vector2::new(1.0, -1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(-1.0, 1.0),
        ];
        let cases = [
            (
                rvec_to_rotation(&Vector3::new(0.5, 0.0, 0.0))
                    * rvec_to_rotation(&Vector3::new(0.0, 0.0, 0.3)),
                "parallel_to_x_axis",
            ),
            (
                rvec_to_rotation(&Vector3::new(0.0, 0.5, 0.0))
                    * rvec_to_rotation(&Vector3::new(0.0, 0.0, 0.3)),
                "parallel_to_y_axis",
            ),
            (
                rvec_to_rotation(&Vector3::new(0.0, 0.0, 0.3)),
                "fronto_parallel",
            ),
        ];
        for (r, reason) in cases {
            let h = hc(&r, 900.0, 1.1, 1.0);
            assert!(conditioning(&h) < 1e-12);
            assert_eq!(classify(&h, &pts, 0.0).reason(), reason);
        }
    }
}
