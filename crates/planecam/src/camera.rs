//! The camera model of the paper (eq. 3), with the principal point made explicit.
//!
//! K = [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]: fx = f, fy = alpha f, so alpha = fy / fx.
//! Pixels have their origin at the centre of the top-left pixel, x right, y down (OpenCV).
//! The camera frame has x right, y down, z forward, and X_cam = R X_world + t (paper eq. 2).

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::error::{Arg, Error, Result};

/// Pinhole intrinsics with square-free pixels: focal length `f`, aspect ratio `alpha = fy / fx`
/// and principal point `(cx, cy)`; zero skew.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub f: f64,
    pub alpha: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// Horizontal focal length in pixels (= f).
    pub fn fx(&self) -> f64 {
        self.f
    }

    /// Vertical focal length in pixels (= alpha f).
    pub fn fy(&self) -> f64 {
        self.alpha * self.f
    }

    /// The principal point.
    pub fn principal_point(&self) -> Vector2<f64> {
        Vector2::new(self.cx, self.cy)
    }

    /// The calibration matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.f, 0.0, self.cx, 0.0, self.fy(), self.cy, 0.0, 0.0, 1.0)
    }

    /// The intrinsics of a calibration matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (zero skew,
    /// positive focal lengths; a matrix scaled by a positive factor is accepted).
    pub fn from_k(k: &Matrix3<f64>) -> Result<Self> {
        let bad = |problem: String| {
            Err(Error::InvalidValue {
                arg: Arg::CameraMatrix,
                problem,
            })
        };
        if !k.iter().all(|v| v.is_finite()) {
            return bad("must be finite".into());
        }
        let w = k[(2, 2)];
        if !(w > 0.0) || k[(1, 0)] != 0.0 || k[(2, 0)] != 0.0 || k[(2, 1)] != 0.0 {
            return bad("must be upper triangular with K[2, 2] > 0, as [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]".into());
        }
        if k[(0, 1)] != 0.0 {
            return bad(format!(
                "has skew K[0, 1] = {}; planecam's camera model has zero skew",
                k[(0, 1)]
            ));
        }
        let (fx, fy) = (k[(0, 0)] / w, k[(1, 1)] / w);
        if !(fx > 0.0 && fy > 0.0) {
            return bad(format!(
                "must have positive focal lengths; got fx = {fx}, fy = {fy}"
            ));
        }
        Ok(Intrinsics {
            f: fx,
            alpha: fy / fx,
            cx: k[(0, 2)] / w,
            cy: k[(1, 2)] / w,
        })
    }

    /// Projects a point given in the camera frame to pixels. Returns `None` for points on the
    /// plane z = 0 of the camera frame.
    pub fn project(&self, x_cam: &Vector3<f64>) -> Option<Vector2<f64>> {
        if x_cam.z == 0.0 {
            return None;
        }
        Some(Vector2::new(
            self.cx + self.f * x_cam.x / x_cam.z,
            self.cy + self.fy() * x_cam.y / x_cam.z,
        ))
    }
}

/// The default principal point of an image of `width` x `height` pixels: its centre,
/// ((w - 1) / 2, (h - 1) / 2) in the pixel-centre convention, as OpenCV.
pub fn principal_point_from_image_size(width: f64, height: f64) -> Result<Vector2<f64>> {
    if !(width.is_finite() && height.is_finite() && width > 0.0 && height > 0.0) {
        return Err(Error::InvalidValue {
            arg: Arg::ImageSize,
            problem: format!(
                "must be two positive finite numbers (width, height); got ({width}, {height})"
            ),
        });
    }
    Ok(Vector2::new((width - 1.0) / 2.0, (height - 1.0) / 2.0))
}

/// Checks that a principal point is finite.
pub fn check_principal_point(pp: &Vector2<f64>) -> Result<()> {
    if pp.x.is_finite() && pp.y.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidValue {
            arg: Arg::PrincipalPoint,
            problem: format!(
                "must be two finite numbers (cx, cy); got ({}, {})",
                pp.x, pp.y
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_round_trips_and_bad_matrices_are_refused() {
        let c = Intrinsics {
            f: 800.0,
            alpha: 1.25,
            cx: 320.0,
            cy: 240.0,
        };
        assert_eq!(c.fy(), 1000.0);
        assert_eq!(Intrinsics::from_k(&c.k()).unwrap(), c);
        assert_eq!(Intrinsics::from_k(&(c.k() * 2.0)).unwrap(), c);
        let mut skew = c.k();
        skew[(0, 1)] = 1.0;
        assert!(Intrinsics::from_k(&skew)
            .unwrap_err()
            .to_string()
            .contains("skew"));
        let mut neg = c.k();
        neg[(1, 1)] = -5.0;
        assert!(matches!(
            Intrinsics::from_k(&neg),
            Err(Error::InvalidValue {
                arg: Arg::CameraMatrix,
                ..
            })
        ));
        assert_eq!(
            c.project(&Vector3::new(0.0, 0.0, 1.0)).unwrap(),
            c.principal_point()
        );
        assert!(c.project(&Vector3::new(1.0, 0.0, 0.0)).is_none());
    }

    #[test]
    fn image_size_gives_the_pixel_centre_convention() {
        assert_eq!(
            principal_point_from_image_size(640.0, 480.0).unwrap(),
            Vector2::new(319.5, 239.5)
        );
        assert!(principal_point_from_image_size(0.0, 480.0).is_err());
        assert!(principal_point_from_image_size(f64::NAN, 480.0).is_err());
        assert!(check_principal_point(&Vector2::new(1.0, f64::INFINITY)).is_err());
    }
}
