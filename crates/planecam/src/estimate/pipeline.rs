//! The single-view estimators as a whole: [`estimate`] (the start, [`super::start`], then the
//! fit, [`super::fit`], its covariance and warnings) and [`estimate_pose`] (a calibrated
//! camera: the pose from the homography, eq. 9, and its planar-ambiguity twin, both refined),
//! over 2-D plane points or coplanar 3-D points, the plane coordinates centred on their
//! centroid first; a field's lines, circles and points off the plane go to [`super::field`].

use nalgebra::{Matrix3, Vector2, Vector3};

use super::field::estimate_field;
use super::finish::finish;
use super::options::{invalid, modes_for, DistortionModel, EstimateOptions};
use super::result::{Estimate, Start};
use super::start::{check_fold, linear_start, undistort_all};
use crate::camera::{Camera, Distortion};
use crate::checks::check_inputs;
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::interrupt::Interrupt;
use crate::observations::ObjectPoints;
use crate::plane::PlaneFrame;
use crate::refine::{Modes, Pose};
use crate::solvers::planar_pose::{flipped_pose, in_front, pose_from_homography};

/// The centroid of plane points and the points relative to it.
fn centred(object: &[Vector2<f64>]) -> (Vector2<f64>, Vec<Vector2<f64>>) {
    let c = object.iter().fold(Vector2::zeros(), |a, p| a + p) / object.len() as f64;
    (c, object.iter().map(|p| p - c).collect())
}

/// Runs a plane-point estimator on coordinates centred on their centroid and brings the result
/// back to the caller's origin.
fn with_centred_origin(
    object: &[Vector2<f64>],
    run: impl FnOnce(&[Vector2<f64>]) -> Result<Estimate>,
) -> Result<Estimate> {
    let (c, local) = centred(object);
    let mut e = run(&local)?;
    e.change_frame(&Matrix3::identity(), &Vector3::new(c.x, c.y, 0.0));
    Ok(e)
}

/// [`estimate`] on checked plane coordinates centred on their centroid.
fn estimate_centred(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    let mut warnings = Vec::new();
    let (mut intrinsics, pose, start) = match opts.distortion {
        DistortionModel::Fixed(d) if !d.is_zero() => {
            // A known lens: undistortion needs f, so alternate the linear start on undistorted
            // pixels with the f it gives (three rounds; the refinement does the rest).
            let mut scratch = Vec::new();
            let mut s = linear_start(object, image, &pp, opts, &mut scratch)?;
            check_fold(
                &Camera {
                    intrinsics: s.0,
                    distortion: d,
                },
                opts,
            )?;
            for _ in 0..3 {
                let camera = Camera {
                    intrinsics: s.0,
                    distortion: d,
                };
                let undistorted = undistort_all(&camera, image)?;
                scratch.clear();
                s = linear_start(object, &undistorted, &pp, opts, &mut scratch)?;
            }
            warnings.extend(scratch);
            s
        }
        _ => linear_start(object, image, &pp, opts, &mut warnings)?,
    };
    let distortion = match opts.distortion {
        DistortionModel::Fixed(d) => d,
        _ => Distortion::ZERO,
    };
    let (modes, covariance_modes, gated) = modes_for(opts, &pp, intrinsics.f, image);
    warnings.extend(gated);
    intrinsics.cx = pp.x;
    intrinsics.cy = pp.y;
    let camera = Camera {
        intrinsics,
        distortion,
    };
    finish(
        (camera, pose, start),
        (modes, covariance_modes),
        (object, image, &[]),
        opts,
        warnings,
        interrupt,
    )
}

/// f, alpha (or f alone), R, t, and where asked the principal point and distortion, from N >= 4
/// points and their pixels: linear start, then maximum likelihood / a posteriori (see the
/// module docs of [`super`]). `pp` is the principal point (or the mean of its prior).
///
/// - [`ObjectPoints::Plane`]: plane coordinates (x, y) on the world plane z = 0;
/// - [`ObjectPoints::Space`]: coplanar 3-D points in any frame: their plane is fitted and the
///   result (pose and covariance) expressed in their frame;
/// - [`ObjectPoints::Field`]: plane points (possibly none) with lines, circles and points off
///   the plane ([`super::field`]: at least 4 points or plane lines in general position for the
///   start; per-element residuals in [`Estimate::element_residuals`]).
///
/// `interrupt` is asked between refinement steps (`Err(Error::Interrupted)` when it says
/// stop; pass [`crate::interrupt::Never`] when there is no way to stop): for very many points,
/// where one call can take seconds.
pub fn estimate<'a>(
    object: impl Into<ObjectPoints<'a>>,
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    match object.into() {
        ObjectPoints::Field { points, elements } if elements.is_empty() => {
            estimate_plane(points, image, pp, opts, interrupt)
        }
        ObjectPoints::Field { points, elements } => {
            estimate_field(points, image, elements, pp, opts, interrupt)
        }
        ObjectPoints::Plane(object) => estimate_plane(object, image, pp, opts, interrupt),
        ObjectPoints::Space(object) => lift_3d(object, image, &pp, opts, |plane| {
            estimate_plane(plane, image, pp, opts, interrupt)
        }),
    }
}

/// [`estimate`] for plane points.
fn estimate_plane(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    check_inputs(object, image, &pp)?;
    opts.solve.check()?;
    opts.check()?;
    with_centred_origin(object, |local| {
        estimate_centred(local, image, pp, opts, interrupt)
    })
}

/// Pose of a calibrated camera (intrinsics and distortion known) from N >= 4 points (plane
/// coordinates or coplanar 3-D points, as [`estimate`]): the pose from the homography of the
/// undistorted points and its planar-ambiguity twin are both refined; the one with the lower
/// reprojection error wins. `interrupt` is asked between refinement steps.
pub fn estimate_pose<'a>(
    object: impl Into<ObjectPoints<'a>>,
    image: &[Vector2<f64>],
    camera: &Camera,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    match object.into() {
        ObjectPoints::Field { points, elements } if elements.is_empty() => {
            estimate_pose_plane(points, image, camera, opts, interrupt)
        }
        ObjectPoints::Field { .. } => Err(crate::observations::elements_not_taken(
            "estimate_pose (yet)",
        )),
        ObjectPoints::Plane(object) => estimate_pose_plane(object, image, camera, opts, interrupt),
        ObjectPoints::Space(object) => lift_3d(
            object,
            image,
            &camera.intrinsics.principal_point(),
            opts,
            |plane| estimate_pose_plane(plane, image, camera, opts, interrupt),
        ),
    }
}

/// [`estimate_pose`] for plane points.
fn estimate_pose_plane(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    camera: &Camera,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    let pp = camera.intrinsics.principal_point();
    check_inputs(object, image, &pp)?;
    opts.solve.check()?;
    opts.check()?;
    if !camera.distortion.to_array().iter().all(|k| k.is_finite()) {
        return Err(invalid(
            Arg::Dist,
            "must be five finite numbers (k1, k2, p1, p2, k3)".into(),
        ));
    }
    with_centred_origin(object, |object| {
        let undistorted = undistort_all(camera, image)?;
        let hc = homography_about(object, &undistorted, &pp)?;
        let k = &camera.intrinsics;
        let (r, t) = pose_from_homography(&hc, k.f, k.alpha, object).ok_or(Error::Degenerate(
            Degeneracy::PointsBehindCamera {
                count: object.len(),
            },
        ))?;
        let mut candidates = vec![(r, t)];
        let (r2, t2) = flipped_pose(&r, &t, object);
        if in_front(&r2, &t2, object) {
            candidates.push((r2, t2));
        }
        let best = candidates
            .into_iter()
            .map(|(rotation, translation)| {
                let pose = Pose {
                    rotation,
                    translation,
                };
                finish(
                    (*camera, pose, Start::Homography),
                    (Modes::FIXED, Modes::FIXED),
                    (object, image, &[]),
                    opts,
                    Vec::new(),
                    interrupt,
                )
            })
            .filter_map(Result::ok)
            .min_by(|a, b| a.reprojection_rms.total_cmp(&b.reprojection_rms));
        best.ok_or(Error::Degenerate(Degeneracy::PointsBehindCamera {
            count: object.len(),
        }))
    })
}

/// Runs a plane-point estimator on 3-D coplanar points and expresses the result in their frame
/// (pose and covariance).
fn lift_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &EstimateOptions,
    run: impl FnOnce(&[Vector2<f64>]) -> Result<Estimate>,
) -> Result<Estimate> {
    check_inputs(object, image, pp)?;
    opts.solve.check()?;
    let frame = PlaneFrame::fit(object, opts.solve.planarity_tol)?;
    let plane_points: Vec<Vector2<f64>> = object.iter().map(|p| frame.to_plane(p)).collect();
    let mut e = run(&plane_points)?;
    e.change_frame(&frame.axes, &frame.origin);
    e.plane = Some(frame);
    Ok(e)
}
