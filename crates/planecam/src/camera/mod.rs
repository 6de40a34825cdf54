//! The camera model: the paper's pinhole (eq. 3) with the principal point made explicit
//! ([`Intrinsics`]), and OpenCV's lens distortion ([`Distortion`]) on top of it ([`Camera`]).
//!
//! K = [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]: fx = f, fy = alpha f, so alpha = fy / fx.
//! Pixels have their origin at the centre of the top-left pixel, x right, y down (OpenCV).
//! The camera frame has x right, y down, z forward, and X_cam = R X_world + t (paper eq. 2).

mod distortion;

pub use distortion::{Distortion, UndistortFailure, DISTORTION_NAMES};

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::error::{Arg, Error, Result};

/// Names of the nine intrinsic parameters of a [`Camera`], in the order used everywhere
/// (covariances, parameter modes): f, alpha, cx, cy, then the distortion in OpenCV's order.
pub const INTRINSIC_NAMES: [&str; 9] = ["f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3"];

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

/// A camera: pinhole intrinsics and lens distortion (OpenCV's model and order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub intrinsics: Intrinsics,
    pub distortion: Distortion,
}

impl Camera {
    /// A camera without distortion.
    pub fn pinhole(intrinsics: Intrinsics) -> Self {
        Camera {
            intrinsics,
            distortion: Distortion::ZERO,
        }
    }

    /// The nine parameters in [`INTRINSIC_NAMES`] order.
    pub fn params(&self) -> [f64; 9] {
        let (k, d) = (&self.intrinsics, &self.distortion);
        [k.f, k.alpha, k.cx, k.cy, d.k1, d.k2, d.p1, d.p2, d.k3]
    }

    /// The camera of nine parameters in [`INTRINSIC_NAMES`] order.
    pub fn from_params(p: &[f64; 9]) -> Self {
        Camera {
            intrinsics: Intrinsics {
                f: p[0],
                alpha: p[1],
                cx: p[2],
                cy: p[3],
            },
            distortion: Distortion::from_array([p[4], p[5], p[6], p[7], p[8]]),
        }
    }

    /// The pixel of a point in the camera frame, as `cv::projectPoints`; `None` unless the
    /// point is in front of the camera (z > 0).
    #[inline]
    pub fn project(&self, x_cam: &Vector3<f64>) -> Option<Vector2<f64>> {
        if !(x_cam.z > 0.0) {
            return None;
        }
        let iz = 1.0 / x_cam.z;
        let n = Vector2::new(x_cam.x * iz, x_cam.y * iz);
        if self.distortion.is_zero() {
            return Some(self.pixel_of_normalized(&n));
        }
        Some(self.pixel_of_normalized(&self.distortion.apply(&n)))
    }

    /// The pixel of distorted normalized coordinates (x'', y'').
    pub fn pixel_of_normalized(&self, d: &Vector2<f64>) -> Vector2<f64> {
        let k = &self.intrinsics;
        Vector2::new(k.cx + k.f * d.x, k.cy + k.fy() * d.y)
    }

    /// The undistorted pixel of a pixel: K (x', y', 1) for the undistorted normalized
    /// coordinates, as `cv::undistortPoints` with P = K iterated to convergence. `index` names
    /// the point in the error.
    pub fn undistort_pixel(
        &self,
        uv: &Vector2<f64>,
        arg: Arg,
        index: usize,
    ) -> Result<Vector2<f64>> {
        let k = &self.intrinsics;
        let d = Vector2::new((uv.x - k.cx) / k.f, (uv.y - k.cy) / k.fy());
        match self.distortion.undistort(&d) {
            Ok(n) => Ok(Vector2::new(k.cx + k.f * n.x, k.cy + k.fy() * n.y)),
            Err(failure) => Err(Error::InvalidPoint {
                arg,
                index,
                problem: format!(
                    "= ({}, {}) cannot be undistorted: {}",
                    uv.x,
                    uv.y,
                    match failure {
                        UndistortFailure::Folds => "it lies beyond the radius where the distortion model is one-to-one (the model folds over there); check the distortion coefficients",
                        UndistortFailure::NoConvergence => "the inversion of the distortion model did not converge; check the distortion coefficients",
                    }
                ),
            }),
        }
    }

    /// The radius, in pixels from the principal point along the image's farthest corner
    /// direction, up to which the radial distortion is one-to-one; `None` if it is one-to-one
    /// over the whole image of `width` x `height` pixels (checked with a margin of 50 %).
    pub fn fold_radius_in_image(&self, width: f64, height: f64) -> Option<f64> {
        let k = &self.intrinsics;
        // The farthest image corner in normalized (distorted) coordinates.
        let corners = [
            (-0.5, -0.5),
            (width - 0.5, -0.5),
            (-0.5, height - 0.5),
            (width - 0.5, height - 0.5),
        ];
        let reach = corners
            .iter()
            .map(|&(u, v)| ((u - k.cx) / k.f).hypot((v - k.cy) / k.fy()))
            .fold(0.0f64, f64::max);
        // Undistorted radius whose distorted radius reaches the corner: search where the
        // model is monotonic, with margin.
        let limit = 4.0 * reach.max(1e-12) + 1.0;
        let r0 = self.distortion.monotonic_radius(limit);
        let fold = self.distortion.distorted_radius(r0);
        if r0 >= limit || fold > 1.5 * reach {
            None
        } else {
            Some(fold * k.f.min(k.fy()))
        }
    }
}

/// Pixels of 3-D points (world frame) seen by `camera` at pose (R, t), as `cv::projectPoints`.
/// Refuses points that are not finite, not in front of the camera, or beyond the radius where
/// the distortion is one-to-one (where OpenCV returns a folded-over pixel).
pub fn project_points(
    camera: &Camera,
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
    object: &[Vector3<f64>],
) -> Result<Vec<Vector2<f64>>> {
    check_camera(camera)?;
    let mut cam_points = Vec::with_capacity(object.len());
    for (index, p) in object.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite {
                arg: Arg::ObjectPoints,
                index,
                what: if p.iter().any(|v| v.is_nan()) {
                    "NaN"
                } else {
                    "infinite"
                },
            });
        }
        let xc = rotation * p + translation;
        if !(xc.z > 0.0) {
            return Err(Error::InvalidValue {
                arg: Arg::ObjectPoints,
                problem: format!(
                    "[{index}] is not in front of the camera (depth {:.3e}); check R and t",
                    xc.z
                ),
            });
        }
        cam_points.push(xc);
    }
    let radius = |xc: &Vector3<f64>| xc.x.hypot(xc.y) / xc.z;
    let reach = cam_points.iter().map(radius).fold(0.0f64, f64::max);
    let fold = camera.distortion.monotonic_radius(reach);
    if fold < reach {
        let index = cam_points
            .iter()
            .position(|xc| radius(xc) > fold)
            .unwrap_or(0);
        return Err(Error::InvalidPoint {
            arg: Arg::ObjectPoints,
            index,
            problem: format!(
                "projects beyond the radius where the distortion is one-to-one (normalized radius {:.4} > {fold:.4}): its pixel would be folded over; check dist",
                radius(&cam_points[index])
            ),
        });
    }
    Ok(cam_points
        .iter()
        .map(|xc| camera.project(xc).expect("in front"))
        .collect())
}

/// Undistorted pixels (as `cv::undistortPoints` with P = K, iterated to full precision).
pub fn undistort_points(camera: &Camera, image: &[Vector2<f64>]) -> Result<Vec<Vector2<f64>>> {
    check_camera(camera)?;
    image
        .iter()
        .enumerate()
        .map(|(index, q)| {
            if !(q.x.is_finite() && q.y.is_finite()) {
                return Err(Error::NonFinite {
                    arg: Arg::ImagePoints,
                    index,
                    what: if q.x.is_nan() || q.y.is_nan() {
                        "NaN"
                    } else {
                        "infinite"
                    },
                });
            }
            camera.undistort_pixel(q, Arg::ImagePoints, index)
        })
        .collect()
}

/// Checks that a camera's distortion coefficients are finite (the intrinsics are checked where
/// they are made, by [`Intrinsics::from_k`]).
pub fn check_camera(camera: &Camera) -> Result<()> {
    let d = camera.distortion.to_array();
    if d.iter().all(|k| k.is_finite()) {
        Ok(())
    } else {
        Err(Error::InvalidValue {
            arg: Arg::Dist,
            problem: format!("must be five finite numbers (k1, k2, p1, p2, k3); got {d:?}"),
        })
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
