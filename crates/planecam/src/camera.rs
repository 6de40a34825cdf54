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
