//! # planecam
//!
//! Camera pose (R, t), focal length f and pixel aspect ratio alpha from one image of four or
//! more points on a plane, after Hu Zhan-Yi, Lei Cheng and Wu Fu-Chao, "A short note on P4P
//! problem", Acta Automatica Sinica 27(6), 2001 (the paper).
//!
//! Conventions: pixels have their origin at the centre of the top-left pixel, x right, y down;
//! the camera frame has x right, y down, z forward; X_cam = R X_world + t;
//! K = [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]], so alpha = fy / fx.
//!
//! ```
//! use nalgebra::{Vector2, Vector3, Matrix3};
//! use planecam::{solve_p4p, SolveOptions, camera::Intrinsics, rotation::rvec_to_rotation};
//!
//! let cam = Intrinsics { f: 900.0, alpha: 1.1, cx: 320.0, cy: 240.0 };
//! let r = rvec_to_rotation(&Vector3::new(0.4, -0.3, 0.1));
//! let t = Vector3::new(-0.5, 0.2, 4.0);
//! let object = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, 1.0), Vector2::new(0.0, 1.0)];
//! let image: Vec<_> = object.iter().map(|p| cam.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap()).collect();
//! let s = solve_p4p(&object, &image, Vector2::new(320.0, 240.0), &SolveOptions::default()).unwrap();
//! assert!((s.intrinsics.f - 900.0).abs() < 1e-9 * 900.0);
//! assert!((s.intrinsics.alpha - 1.1).abs() < 1e-9);
//! ```

// `!(x > tol)` is used on purpose throughout: unlike `x <= tol` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
pub mod calibrate;
pub mod camera;
pub mod degeneracy;
pub mod error;
pub mod estimate;
pub mod experiment;
pub mod homography;
pub mod interrupt;
pub mod plane;
pub mod pose;
pub mod refine;
pub mod robust;
pub mod rotation;
pub mod sim;
pub mod solvers;

use nalgebra::{Matrix3, SVector, Vector2, Vector3};

pub use batch::{solve_batch, Status};
pub use camera::{Camera, Distortion, Intrinsics};
pub use degeneracy::DEFAULT_DEGENERACY_TOL;
pub use error::{Arg, Axis, Degeneracy, Error, ErrorKind, Result};
pub use estimate::{
    estimate, estimate_3d, estimate_pose, estimate_pose_3d, AlphaModel, DistortionModel, Estimate,
    EstimateOptions, Start,
};
pub use plane::{PlaneFrame, DEFAULT_PLANARITY_TOL};
pub use robust::{estimate_robust, estimate_robust_3d, Rejections, RobustEstimate, RobustOptions};

/// Tolerances of [`solve_p4p`] and [`solve_p4p_3d`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Threshold on the conditioning kappa of eq. (10)/(11) (see [`degeneracy`]); below it the
    /// configuration is reported as degenerate. Default [`DEFAULT_DEGENERACY_TOL`].
    pub degeneracy_tol: f64,
    /// For 3-D object points: the largest allowed distance from the best-fit plane, relative to
    /// the RMS spread of the points. Default [`DEFAULT_PLANARITY_TOL`].
    pub planarity_tol: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            degeneracy_tol: DEFAULT_DEGENERACY_TOL,
            planarity_tol: DEFAULT_PLANARITY_TOL,
        }
    }
}

impl SolveOptions {
    /// Checks the tolerances (each in [0, 1]); every solver calls it, and front ends may call
    /// it before any work.
    pub fn check(&self) -> Result<()> {
        // kappa lies in [0, 1] (eq. 11), and a distance from the plane beyond the points' own
        // spread means they are not on a plane at all: both tolerances live in [0, 1].
        for (option, v) in [
            ("degeneracy_tol", self.degeneracy_tol),
            ("planarity_tol", self.planarity_tol),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::InvalidOption {
                    option,
                    problem: format!("must be a number in [0, 1]; got {}", fmt_num(v)),
                });
            }
        }
        Ok(())
    }
}

/// A number for a message: plain for moderate magnitudes, in exponent notation otherwise (not
/// the 300 digits of `{}` for 1e300).
pub(crate) fn fmt_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The largest absolute value of a coordinate (object points, pixels, principal point) that
/// the solvers accept. Beyond it the products of the homography's entries in eq. (10)
/// overflow or underflow and the answer would be a wrong error or a wrong number.
pub const MAX_COORDINATE: f64 = 1e30;

/// The smallest extent (largest coordinate range over the axes) of a set of object points that
/// the solvers accept, in object units; points that coincide exactly (extent 0) are reported
/// as repeated points instead.
pub const MIN_SPAN: f64 = 1e-100;

/// The result of [`solve_p4p`] / [`solve_p4p_3d`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    pub intrinsics: Intrinsics,
    /// World to camera rotation (X_cam = R X + t).
    pub rotation: Matrix3<f64>,
    /// World to camera translation.
    pub translation: Vector3<f64>,
    /// The homography used, plane (x, y, 1) to pixels, unit Frobenius norm, points in front of
    /// the camera mapping to a positive third coordinate. For 3-D input the plane coordinates
    /// are those of [`Solution::plane`].
    pub homography: Matrix3<f64>,
    /// The conditioning kappa of eq. (10)/(11), in [0, 1] (see [`degeneracy`]).
    pub conditioning: f64,
    /// RMS reprojection error over the input points, pixels.
    pub reprojection_rms: f64,
    /// For 3-D input: the fitted plane frame (plane coordinates = A^T (X - origin)).
    pub plane: Option<PlaneFrame>,
}

impl Solution {
    /// The calibration matrix.
    pub fn k(&self) -> Matrix3<f64> {
        self.intrinsics.k()
    }

    /// The rotation as an axis-angle vector (OpenCV `rvec`).
    pub fn rvec(&self) -> Vector3<f64> {
        rotation::rotation_to_rvec(&self.rotation)
    }
}

fn check_finite<const D: usize>(arg: Arg, points: &[SVector<f64, D>]) -> Result<()> {
    // Branch-free scan first (`&`, not `&&`; NaN fails the comparison); the search for the
    // culprit only on failure.
    let all_ok = points.iter().fold(true, |ok, p| {
        p.iter().fold(ok, |ok, v| ok & (v.abs() <= MAX_COORDINATE))
    });
    if all_ok {
        return Ok(());
    }
    for (index, p) in points.iter().enumerate() {
        if let Some(v) = p.iter().find(|v| !v.is_finite()) {
            let what = if v.is_nan() { "NaN" } else { "infinite" };
            return Err(Error::NonFinite { arg, index, what });
        }
        if let Some(v) = p.iter().find(|v| !(v.abs() <= MAX_COORDINATE)) {
            return Err(Error::OutOfRange {
                arg,
                problem: format!(
                    "has the coordinate {v:e} (point {index}), beyond the supported range \
                     [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}]: express the points in a \
                     smaller unit or relative to a nearby origin"
                ),
            });
        }
    }
    Ok(())
}

/// Refuses object points whose extent is positive but below [`MIN_SPAN`] (O(N)).
fn check_span<const D: usize>(arg: Arg, points: &[SVector<f64, D>]) -> Result<()> {
    let Some(first) = points.first() else {
        return Ok(());
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let span = (hi - lo).max();
    if span > 0.0 && span < MIN_SPAN {
        return Err(Error::OutOfRange {
            arg,
            problem: format!(
                "span only {span:e} units, below the supported {MIN_SPAN:e}: express the points \
                 in a larger unit"
            ),
        });
    }
    Ok(())
}

/// The plane-to-image homography of N >= 4 correspondences, with the same input checks as
/// [`solve_p4p`]: exact for N = 4, normalized DLT otherwise (see [`homography`]).
pub fn find_homography(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<Matrix3<f64>> {
    check_counts(object, image)?;
    homography::homography(object, image)
}

pub(crate) fn check_counts<const D: usize>(
    object: &[SVector<f64, D>],
    image: &[Vector2<f64>],
) -> Result<()> {
    if object.len() != image.len() {
        return Err(Error::LengthMismatch {
            object: object.len(),
            image: image.len(),
        });
    }
    if object.len() < 4 {
        return Err(Error::TooFewPoints {
            arg: Arg::ObjectPoints,
            got: object.len(),
        });
    }
    check_finite(Arg::ObjectPoints, object)?;
    check_finite(Arg::ImagePoints, image)?;
    check_span(Arg::ObjectPoints, object)
}

pub(crate) fn check_inputs<const D: usize>(
    object: &[SVector<f64, D>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &SolveOptions,
) -> Result<()> {
    check_counts(object, image)?;
    camera::check_principal_point(pp)?;
    if !(pp.abs().max() <= MAX_COORDINATE) {
        return Err(Error::OutOfRange {
            arg: Arg::PrincipalPoint,
            problem: format!(
                "({:e}, {:e}) is beyond the supported range [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}]",
                pp.x, pp.y
            ),
        });
    }
    opts.check()
}

fn rms(residuals: impl Iterator<Item = f64>, n: usize) -> f64 {
    (residuals.sum::<f64>() / n as f64).sqrt()
}

fn solve_plane(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &SolveOptions,
) -> Result<Solution> {
    let hc = homography::homography_about(object, image, pp)?;
    let s = solvers::solve_from_homography(&hc, pp, object, opts.degeneracy_tol)?;
    // Plane points have z = 0: X_cam = r1 x + r2 y + t.
    let (r1, r2) = (s.rotation.column(0), s.rotation.column(1));
    let k = &s.intrinsics;
    let (f, fy) = (k.f, k.fy());
    let reprojection_rms = rms(
        object.iter().zip(image).map(|(p, q)| {
            let xc = r1 * p.x + r2 * p.y + s.translation;
            if !(xc.z > 0.0) {
                return f64::INFINITY;
            }
            let iz = 1.0 / xc.z;
            let (du, dv) = (k.cx + f * xc.x * iz - q.x, k.cy + fy * xc.y * iz - q.y);
            du * du + dv * dv
        }),
        object.len(),
    );
    Ok(Solution {
        intrinsics: s.intrinsics,
        rotation: s.rotation,
        translation: s.translation,
        homography: s.homography,
        conditioning: s.conditioning,
        reprojection_rms,
        plane: None,
    })
}

/// The paper's solver for N >= 4 points given by their plane coordinates (x, y) (the world
/// plane z = 0, paper eq. 4) and their pixels; `pp` is the principal point.
///
/// Plane coordinates must use one unit on both axes (a metric, orthonormal frame on the
/// plane). N = 4 uses the exact 4-point homography, N > 4 the normalized DLT.
pub fn solve_p4p(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &SolveOptions,
) -> Result<Solution> {
    check_inputs(object, image, &pp, opts)?;
    solve_plane(object, image, &pp, opts)
}

/// The paper's solver for N >= 4 coplanar 3-D points in any frame: fits their plane (refusing
/// points farther than `opts.planarity_tol` from it), solves in a plane frame, and returns the
/// pose in the frame of the points as given (X_cam = R X + t).
pub fn solve_p4p_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &SolveOptions,
) -> Result<Solution> {
    check_inputs(object, image, &pp, opts)?;
    let frame = PlaneFrame::fit(object, opts.planarity_tol)?;
    let plane_points: Vec<Vector2<f64>> = object.iter().map(|p| frame.to_plane(p)).collect();
    let s = solve_plane(&plane_points, image, &pp, opts)?;
    let (rotation, translation) = frame.pose_to_world(&s.rotation, &s.translation);
    let reprojection_rms = rms(
        object.iter().zip(image).map(|(p, q)| {
            s.intrinsics
                .project(&(rotation * p + translation))
                .map_or(f64::INFINITY, |uv| (uv - q).norm_squared())
        }),
        object.len(),
    );
    Ok(Solution {
        rotation,
        translation,
        reprojection_rms,
        plane: Some(frame),
        ..s
    })
}
