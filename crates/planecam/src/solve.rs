//! The paper's solver as a front end: [`SolveOptions`], the [`Solution`] and [`solve_p4p`],
//! which checks the input, estimates the homography (paper eq. 8), solves eq. (10) for f and
//! alpha and eq. (9) for the pose ([`crate::solvers::planar_p4pfa`]) and, for 3-D points,
//! fits their plane first ([`crate::plane`]).

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::Intrinsics;
use crate::checks::{check_inputs, fmt_num};
use crate::degeneracy::DEFAULT_DEGENERACY_TOL;
use crate::error::{Error, Result};
use crate::homography;
use crate::interrupt::{self, Interrupt};
use crate::observations::ObjectPoints;
use crate::plane::{PlaneFrame, DEFAULT_PLANARITY_TOL};
use crate::rotation;
use crate::solvers;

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

/// The root of the mean of `n` squared residuals.
fn rms(residuals: impl Iterator<Item = f64>, n: usize) -> f64 {
    (residuals.sum::<f64>() / n as f64).sqrt()
}

/// [`solve_p4p`] on checked plane coordinates.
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

/// The paper's solver for N >= 4 object points and their pixels; `pp` is the principal point.
///
/// - [`ObjectPoints::Plane`]: plane coordinates (x, y) (the world plane z = 0, paper eq. 4),
///   one unit on both axes (a metric, orthonormal frame on the plane);
/// - [`ObjectPoints::Space`]: coplanar 3-D points in any frame: their plane is fitted (refusing
///   points farther than `opts.planarity_tol` from it), the problem solved in a plane frame,
///   and the pose returned in the frame of the points as given (X_cam = R X + t).
///
/// N = 4 uses the exact 4-point homography, N > 4 the normalized DLT. `interrupt` is asked once,
/// before the work (pass [`crate::interrupt::Never`] when there is no way to stop).
pub fn solve_p4p<'a>(
    object: impl Into<ObjectPoints<'a>>,
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &SolveOptions,
    interrupt: &dyn Interrupt,
) -> Result<Solution> {
    match object.into() {
        ObjectPoints::Field { .. } => Err(crate::observations::elements_not_taken("solve_p4p")),
        ObjectPoints::Plane(object) => {
            check_inputs(object, image, &pp)?;
            opts.check()?;
            interrupt::check(interrupt)?;
            solve_plane(object, image, &pp, opts)
        }
        ObjectPoints::Space(object) => solve_space(object, image, &pp, opts, interrupt),
    }
}

/// [`solve_p4p`] for coplanar 3-D points.
fn solve_space(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &SolveOptions,
    interrupt: &dyn Interrupt,
) -> Result<Solution> {
    let pp = *pp;
    check_inputs(object, image, &pp)?;
    opts.check()?;
    interrupt::check(interrupt)?;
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
