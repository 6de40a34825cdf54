//! Lens distortion: OpenCV's model (Brown-Conrady radial and tangential terms), with exactly
//! the formulas and coefficient order of `cv::projectPoints` (OpenCV documentation, "Camera
//! Calibration and 3D Reconstruction", the distortion model with (k1, k2, p1, p2, k3)):
//!
//! ```text
//! x' = X / Z,  y' = Y / Z,  r^2 = x'^2 + y'^2
//! x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
//! y'' = y' (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
//! u = fx x'' + cx,  v = fy y'' + cy
//! ```
//!
//! The inverse (undistortion) has no closed form: [`Distortion::undistort`] solves it by Newton's
//! method with a convergence check, and refuses points where the model folds over.

use nalgebra::{Matrix2, SMatrix, Vector2};

/// Distortion coefficients in OpenCV's order (k1, k2, p1, p2, k3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distortion {
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
    pub k3: f64,
}

/// Names of the coefficients, in OpenCV's order.
pub const DISTORTION_NAMES: [&str; 5] = ["k1", "k2", "p1", "p2", "k3"];

/// The outcome of [`Distortion::undistort`] when it cannot invert the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UndistortFailure {
    /// The model's Jacobian is singular or reverses orientation on the way: the point lies
    /// beyond the region where the model is one-to-one (it folds over).
    Folds,
    /// Newton's method did not reach full precision.
    NoConvergence,
}

impl Distortion {
    /// No distortion.
    pub const ZERO: Distortion = Distortion {
        k1: 0.0,
        k2: 0.0,
        p1: 0.0,
        p2: 0.0,
        k3: 0.0,
    };

    /// From the five coefficients in OpenCV's order.
    pub fn from_array(k: [f64; 5]) -> Self {
        Distortion {
            k1: k[0],
            k2: k[1],
            p1: k[2],
            p2: k[3],
            k3: k[4],
        }
    }

    /// The five coefficients in OpenCV's order.
    pub fn to_array(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }

    /// Whether every coefficient is zero (the pinhole model).
    pub fn is_zero(&self) -> bool {
        self.to_array().iter().all(|&k| k == 0.0)
    }

    /// The distorted normalized coordinates (x'', y'') of undistorted ones (x', y').
    pub fn apply(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xy2 = 2.0 * x * y;
        Vector2::new(
            x * radial + self.p1 * xy2 + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + self.p2 * xy2,
        )
    }

    /// The distorted point, d(x'', y'') / d(x', y') and d(x'', y'') / d(k1, k2, p1, p2, k3).
    #[inline(always)]
    pub fn apply_with_jacobians(
        &self,
        p: &Vector2<f64>,
    ) -> (Vector2<f64>, Matrix2<f64>, SMatrix<f64, 2, 5>) {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let r4 = r2 * r2;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        // d radial / d r^2.
        let dr = self.k1 + r2 * (2.0 * self.k2 + 3.0 * r2 * self.k3);
        let xy2 = 2.0 * x * y;
        let d = Vector2::new(
            x * radial + self.p1 * xy2 + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + self.p2 * xy2,
        );
        let cross = 2.0 * x * y * dr + 2.0 * (self.p1 * x + self.p2 * y);
        let jp = Matrix2::new(
            radial + 2.0 * x * x * dr + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
            cross,
            cross,
            radial + 2.0 * y * y * dr + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
        );
        #[rustfmt::skip]
        let jk = SMatrix::<f64, 2, 5>::new(
            x * r2, x * r4, xy2, r2 + 2.0 * x * x, x * r4 * r2,
            y * r2, y * r4, r2 + 2.0 * y * y, xy2, y * r4 * r2,
        );
        (d, jp, jk)
    }

    /// The undistorted normalized coordinates (x', y') whose distorted image is `d`: Newton's
    /// method from `d` itself, to full precision (a step below 1e-15 relative), or why not.
    pub fn undistort(&self, d: &Vector2<f64>) -> Result<Vector2<f64>, UndistortFailure> {
        if self.is_zero() {
            return Ok(*d);
        }
        let mut p = *d;
        let scale = 1.0 + d.norm();
        for _ in 0..100 {
            let (q, jp, _) = self.apply_with_jacobians(&p);
            // A one-to-one model keeps its Jacobian's determinant positive (it is 1 at the
            // centre); a sign change means the point is beyond the fold.
            if !(jp.determinant() > 0.0) {
                return Err(UndistortFailure::Folds);
            }
            let step = jp.try_inverse().ok_or(UndistortFailure::Folds)? * (d - q);
            // Damp steps that would jump far beyond the current point (strong distortion).
            let limit = 0.5 * scale;
            let step = if step.norm() > limit {
                step * (limit / step.norm())
            } else {
                step
            };
            p += step;
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(UndistortFailure::NoConvergence);
            }
            if step.norm() <= 1e-15 * scale {
                let residual = (self.apply(&p) - d).norm();
                return if residual <= 1e-13 * scale {
                    Ok(p)
                } else {
                    Err(UndistortFailure::NoConvergence)
                };
            }
        }
        Err(UndistortFailure::NoConvergence)
    }

    /// The largest undistorted radius r0 (in normalized coordinates) up to which the radial
    /// part r (1 + k1 r^2 + k2 r^4 + k3 r^6) increases, searched up to `limit`; `limit` itself if
    /// it increases all the way. Beyond r0 the radial model folds over: two radii map to one.
    pub fn monotonic_radius(&self, limit: f64) -> f64 {
        // d/dr [r + k1 r^3 + k2 r^5 + k3 r^7] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6.
        let slope = |r: f64| {
            let r2 = r * r;
            1.0 + r2 * (3.0 * self.k1 + r2 * (5.0 * self.k2 + r2 * 7.0 * self.k3))
        };
        let steps = 2000;
        let mut previous = 0.0;
        for i in 1..=steps {
            let r = limit * i as f64 / steps as f64;
            if !(slope(r) > 0.0) {
                // Bisect between the last good radius and this one.
                let (mut lo, mut hi) = (previous, r);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if slope(mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
            previous = r;
        }
        limit
    }

    /// The distorted radius of the undistorted radius `r` (radial terms only).
    pub fn distorted_radius(&self, r: f64) -> f64 {
        let r2 = r * r;
        r * (1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LENS: Distortion = Distortion {
        k1: -0.28,
        k2: 0.09,
        p1: 1.2e-3,
        p2: -8e-4,
        k3: -0.01,
    };

    #[test]
    fn jacobians_match_central_differences() {
        for p in [
            Vector2::new(0.3, -0.2),
            Vector2::new(-0.45, 0.1),
            Vector2::new(0.0, 0.0),
        ] {
            let (d, jp, jk) = LENS.apply_with_jacobians(&p);
            assert_eq!(d, LENS.apply(&p));
            let h = 1e-6;
            for j in 0..2 {
                let mut e = Vector2::zeros();
                e[j] = h;
                let num = (LENS.apply(&(p + e)) - LENS.apply(&(p - e))) / (2.0 * h);
                assert!((num - jp.column(j)).norm() < 1e-8, "point column {j}");
            }
            for j in 0..5 {
                let mut k = LENS.to_array();
                k[j] += h;
                let plus = Distortion::from_array(k).apply(&p);
                k[j] -= 2.0 * h;
                let minus = Distortion::from_array(k).apply(&p);
                let num = (plus - minus) / (2.0 * h);
                assert!((num - jk.column(j)).norm() < 1e-8, "coefficient {j}");
            }
        }
    }

    #[test]
    fn undistort_inverts_apply_and_refuses_beyond_the_fold() {
        for i in 0..50 {
            let a = i as f64 * 0.7;
            let p = Vector2::new(a.cos(), a.sin()) * (0.01 * i as f64);
            let back = LENS.undistort(&LENS.apply(&p)).unwrap();
            assert!((back - p).norm() < 1e-14, "{p:?} -> {back:?}");
        }
        // k1 = -0.5: r (1 - 0.5 r^2) peaks at r = sqrt(2/3), radius 0.544.
        let folding = Distortion {
            k1: -0.5,
            ..Distortion::ZERO
        };
        let r0 = folding.monotonic_radius(3.0);
        assert!((r0 - (2.0f64 / 3.0).sqrt()).abs() < 1e-9, "{r0}");
        assert!(folding.undistort(&Vector2::new(0.5, 0.0)).is_ok());
        assert!(folding.undistort(&Vector2::new(0.7, 0.0)).is_err());
        assert_eq!(LENS.monotonic_radius(0.5), 0.5);
    }
}
