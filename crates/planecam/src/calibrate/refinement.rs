//! The joint maximum-likelihood refinement of a calibration: one refinement of the shared
//! intrinsics and every view's pose ([`refine_once`], the engine [`crate::refine`]), the
//! rounds that leave out flagged views and corners, and the poses of the views left out.

use nalgebra::Vector2;

use super::options::{views_needed, CalibrateOptions};
use super::outliers::{all_residuals, flag, Active};
use super::views::PlaneView;
use crate::camera::Camera;
use crate::error::{Arg, Error, Result};
use crate::interrupt::Interrupt;
use crate::refine::{refine_interruptible, Modes, Pose, Problem, Refined, ViewData};

/// The refinement stops once a step moves the answer by less than this fraction of its
/// standard deviation ([`Problem::with_std_tolerance`]). On the shipped webcam photos
/// (k1k2p1p2) that takes 9 to 10 steps instead of 15 to 25, and the answer differs from the
/// one converged to rounding by at most 4.4e-4 of its std (f by 4e-5 px; the RMS by 1e-10
/// relative).
const STD_TOLERANCE: f64 = 1e-3;

/// One refinement over `data` from `camera` and the views' poses.
pub(crate) fn refine_once(
    data: &[ViewData<'_>],
    modes: Modes,
    camera: &Camera,
    poses: &[Pose],
    max_iterations: usize,
    interrupt: &dyn Interrupt,
) -> Result<Refined> {
    let problem = Problem::new(data, modes, 1.0).with_std_tolerance(STD_TOLERANCE);
    refine_interruptible(&problem, camera, poses, max_iterations, interrupt)
}

/// What the refinement rounds found: the camera and the poses (in plane frames), the points
/// in use, and the flagged views and corners.
pub(crate) struct Fit {
    /// The refined camera.
    pub camera: Camera,
    /// Per view its pose; `None` for views without a start.
    pub poses: Vec<Option<Pose>>,
    /// Per view: whether it had a start (and so a pose).
    pub usable: Vec<bool>,
    /// The points of the final refinement.
    pub active: Active,
    /// The flagged views.
    pub flagged_views: Vec<usize>,
    /// The flagged (view, point) pairs.
    pub flagged_points: Vec<(usize, usize)>,
    /// Whether the flagged views and corners were left out.
    pub rejected: bool,
    /// Steps of the last refinement.
    pub iterations: usize,
    /// Whether the last refinement converged.
    pub converged: bool,
}

/// The joint refinement from `camera` and `poses`, then, with `opts.reject_outliers`, up to
/// three more rounds without the views and corners flagged at the previous solution (only
/// when they change; every view is kept when leaving out the flagged ones would leave too
/// few, with a warning).
pub(crate) fn refine_rejecting(
    plane_views: &[PlaneView],
    mut camera: Camera,
    mut poses: Vec<Option<Pose>>,
    modes: Modes,
    opts: &CalibrateOptions,
    interrupt: &dyn Interrupt,
    warnings: &mut Vec<String>,
) -> Result<Fit> {
    let all_points = |i: usize| (0..plane_views[i].object.len()).collect::<Vec<_>>();
    let build = |keep: &dyn Fn(usize) -> Option<Vec<usize>>| Active {
        views: (0..plane_views.len())
            .filter_map(|i| {
                let idx = keep(i)?;
                let v = &plane_views[i];
                let o = idx.iter().map(|&j| v.object[j]).collect();
                let q = idx.iter().map(|&j| v.image[j]).collect();
                Some((i, idx, o, q))
            })
            .collect(),
    };
    let usable: Vec<bool> = poses.iter().map(Option::is_some).collect();
    let ok = |i: usize| usable[i];
    let mut active = build(&|i| ok(i).then(|| all_points(i)));
    let mut rejected = false;
    let mut flagged_views = Vec::new();
    let mut flagged_points = Vec::new();
    let (mut iterations, mut converged);
    let mut pass = 0;
    loop {
        let pose_list: Vec<Pose> = active
            .views
            .iter()
            .map(|v| poses[v.0].expect("active views have poses"))
            .collect();
        let r = refine_once(
            &active.data(),
            modes,
            &camera,
            &pose_list,
            opts.max_iterations,
            interrupt,
        )?;
        if !r.pixel_cost.is_finite() {
            return Err(Error::InvalidValue {
                arg: Arg::Views,
                problem: "could not be refined: a point falls behind the camera at the \
                          closed-form start; check the correspondences of every view"
                    .into(),
            });
        }
        camera = r.camera;
        for (v, p) in active.views.iter().zip(&r.poses) {
            poses[v.0] = Some(*p);
        }
        iterations = r.iterations;
        converged = r.converged;
        // Residuals and flags at this solution; rejected views keep their last pose.
        let residuals: Vec<Vec<Vector2<f64>>> = all_residuals(&camera, &poses, plane_views);
        let used: Vec<usize> = (0..plane_views.len()).filter(|&i| ok(i)).collect();
        let (fv, fp) = flag(&residuals, &used, opts);
        if !opts.reject_outliers || pass == 3 {
            if pass == 0 {
                flagged_views = fv;
                flagged_points = fp;
            }
            break;
        }
        // Reject: leave out the flagged views, then the flagged corners of the others.
        let new_views: Vec<usize> = fv
            .into_iter()
            .filter(|i| !flagged_views.contains(i))
            .collect();
        let new_points: Vec<(usize, usize)> = fp
            .into_iter()
            .filter(|p| !flagged_points.contains(p) && !flagged_views.contains(&p.0))
            .filter(|p| !new_views.contains(&p.0))
            .collect();
        if new_views.is_empty() && new_points.is_empty() {
            break;
        }
        flagged_views.extend(new_views);
        flagged_views.sort_unstable();
        flagged_points.extend(new_points);
        flagged_points.sort_unstable();
        let remaining = used.iter().filter(|i| !flagged_views.contains(i)).count();
        if remaining < views_needed(opts) {
            warnings.push(format!(
                "reject_outliers: keeping every view, as rejecting the flagged views would \
                 leave {remaining} (at least {} are needed)",
                views_needed(opts)
            ));
            flagged_views.clear();
        }
        rejected = true;
        active = build(&|i| {
            if !ok(i) || flagged_views.contains(&i) {
                return None;
            }
            let keep: Vec<usize> = all_points(i)
                .into_iter()
                .filter(|j| !flagged_points.contains(&(i, *j)))
                .collect();
            (keep.len() >= 4).then_some(keep)
        });
        pass += 1;
    }
    Ok(Fit {
        camera,
        poses,
        usable,
        active,
        flagged_views,
        flagged_points,
        rejected,
        iterations,
        converged,
    })
}

/// Views left out of the final refinement: their pose at the final camera (intrinsics fixed),
/// so that their reported residuals are those of this calibration.
pub(crate) fn pose_left_out(
    plane_views: &[PlaneView],
    fit: &mut Fit,
    max_iterations: usize,
    interrupt: &dyn Interrupt,
) -> Result<()> {
    let active_ids: Vec<usize> = fit.active.views.iter().map(|v| v.0).collect();
    for i in (0..plane_views.len()).filter(|i| fit.usable[*i] && !active_ids.contains(i)) {
        let v = &plane_views[i];
        let data = [ViewData {
            object: &v.object,
            image: &v.image,
        }];
        let problem = Problem::new(&data, Modes::FIXED, 1.0);
        let pose = fit.poses[i].expect("usable views have poses");
        let r = refine_interruptible(&problem, &fit.camera, &[pose], max_iterations, interrupt)?;
        if r.pixel_cost.is_finite() {
            fit.poses[i] = Some(r.poses[0]);
        }
    }
    Ok(())
}
