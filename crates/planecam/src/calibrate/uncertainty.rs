//! The uncertainty of a calibration: white pixel noise propagated through the solution
//! (s^2 (J^T J)^-1 over 2N - p degrees of freedom), the jackknife over views (Quenouille,
//! Tukey; Efron & Stein 1981), and the per-parameter larger of the two.

use super::options::Uncertainty;
use super::outliers::Active;
use super::refinement::refine_once;
use super::result::Mat9;
use crate::camera::Camera;
use crate::error::Result;
use crate::interrupt::Interrupt;
use crate::refine::{covariance, Modes, Pose, Problem, ViewData};

/// Per parameter the larger variance: the covariance with the larger diagonal's correlation
/// kept, C = D R D with D = max of the two std and R the correlation of the noise covariance.
pub(crate) fn larger(noise: &Mat9, jack: &Mat9) -> Mat9 {
    let sd = |m: &Mat9, i: usize| m[(i, i)].max(0.0).sqrt();
    Mat9::from_fn(|i, j| {
        let (ni, nj) = (sd(noise, i), sd(noise, j));
        let corr = if ni > 0.0 && nj > 0.0 {
            noise[(i, j)] / (ni * nj)
        } else if i == j {
            1.0
        } else {
            0.0
        };
        corr * sd(noise, i).max(sd(jack, i)) * sd(noise, j).max(sd(jack, j))
    })
}

/// Views from which the jackknife takes one Gauss-Newton step per left-out view instead of a
/// full refinement.
pub const JACKKNIFE_ONE_STEP_MIN_VIEWS: usize = 10;

/// The jackknife over views: each view left out in turn, refined from the full solution (one
/// Gauss-Newton step from [`JACKKNIFE_ONE_STEP_MIN_VIEWS`] views on).
pub(crate) fn jackknife(
    active: &Active,
    modes: Modes,
    camera: &Camera,
    poses: &[Pose],
    max_iterations: usize,
    interrupt: &dyn Interrupt,
) -> Result<Option<Mat9>> {
    let v = active.views.len();
    if v < 3 {
        return Ok(None);
    }
    let data = active.data();
    let thetas = if v >= JACKKNIFE_ONE_STEP_MIN_VIEWS {
        // Many views: leaving one out is a small change, and one Gauss-Newton step from the
        // full solution gets it (the one-step jackknife, [`crate::refine::leave_one_out`]): one
        // assembly of the normal equations instead of one refinement per view.
        let problem = Problem::new(&data, modes, 1.0);
        match crate::refine::leave_one_out(&problem, camera, poses) {
            Some(t) => t,
            None => return Ok(None),
        }
    } else {
        // Few views: each left out in turn and refined from the full solution (measured: the
        // one-step version understates the spread there, cx covered in 78 % of 8-view splits).
        let refit = |leave: usize| -> Result<Option<[f64; 9]>> {
            let keep = |k: &usize| *k != leave;
            let sub: Vec<ViewData<'_>> = (0..v).filter(keep).map(|k| data[k]).collect();
            let sub_poses: Vec<Pose> = (0..v).filter(keep).map(|k| poses[k]).collect();
            let r = refine_once(&sub, modes, camera, &sub_poses, max_iterations, interrupt)?;
            Ok(r.pixel_cost.is_finite().then(|| r.camera.params()))
        };
        let refits = (0..v).map(refit).collect::<Result<Vec<_>>>()?;
        match refits.into_iter().collect::<Option<Vec<_>>>() {
            Some(t) => t,
            None => return Ok(None),
        }
    };
    let vf = v as f64;
    let mean: [f64; 9] = std::array::from_fn(|k| thetas.iter().map(|t| t[k]).sum::<f64>() / vf);
    let mut c = Mat9::zeros();
    for t in &thetas {
        for a in 0..9 {
            for b in 0..9 {
                c[(a, b)] += (t[a] - mean[a]) * (t[b] - mean[b]);
            }
        }
    }
    let c = c * ((vf - 1.0) / vf);
    // Fixed parameters do not move: exact zeros.
    let c = Mat9::from_fn(|a, b| {
        if modes.is_estimated(a) && modes.is_estimated(b) {
            c[(a, b)]
        } else {
            0.0
        }
    });
    Ok(c.iter().all(|x| x.is_finite()).then_some(c))
}

/// The reported uncertainty of a calibration and its parts.
pub(crate) struct Spread {
    /// The reported covariance (as `uncertainty` asks).
    pub covariance: Mat9,
    /// White pixel noise propagated; `None` if the information matrix is singular.
    pub noise: Option<Mat9>,
    /// The jackknife over views, when computed and defined.
    pub jackknife: Option<Mat9>,
    /// The pixel noise estimate s (px).
    pub sigma: f64,
    /// Degrees of freedom 2N - p.
    pub dof: usize,
}

/// The covariances of the intrinsics at the solution (`camera`, the active views' `poses`),
/// `used_cost` the squared residuals over the points in use; warnings for undetermined
/// intrinsics, no degrees of freedom and a missing jackknife.
#[allow(clippy::too_many_arguments)]
pub(crate) fn spread(
    active: &Active,
    modes: Modes,
    camera: &Camera,
    pose_list: &[Pose],
    used_cost: f64,
    uncertainty: Uncertainty,
    max_iterations: usize,
    interrupt: &dyn Interrupt,
    warnings: &mut Vec<String>,
) -> Result<Spread> {
    let n = active.points();
    let data = active.data();
    let problem = Problem::new(&data, modes, 1.0);
    let p = problem.free_intrinsics() + 6 * active.views.len();
    let dof = (2 * n).saturating_sub(p);
    let sigma = if dof > 0 {
        (used_cost / dof as f64).sqrt()
    } else {
        f64::NAN
    };
    // With a prior (alpha under the square-pixel prior) the data's information is weighed by
    // the noise estimate and the prior's is not scaled; without one this is s^2 (J^T J)^-1.
    let covariance_noise = if modes.0.iter().any(|m| m.has_prior()) {
        let weighed = Problem::new(&data, modes, sigma);
        covariance(&weighed, camera, pose_list).map(|c| c.intrinsics)
    } else {
        covariance(&problem, camera, pose_list).map(|c| c.intrinsics * (sigma * sigma))
    };
    if covariance_noise.is_none() {
        warnings.push(
            "the intrinsics are not all determined by these views (singular information \
             matrix): their std are NaN; add views with the board tilted in different \
             directions, or fix the principal point or alpha"
                .into(),
        );
    }
    if dof == 0 {
        warnings.push("no degrees of freedom left: the pixel noise cannot be estimated".into());
    }
    // The jackknife costs one solve per view: only when it is reported.
    let covariance_jackknife = match uncertainty {
        Uncertainty::Noise => None,
        _ => jackknife(active, modes, camera, pose_list, max_iterations, interrupt)?,
    };
    let nan = Mat9::from_element(f64::NAN);
    let covariance = match (uncertainty, &covariance_noise, &covariance_jackknife) {
        (Uncertainty::Noise, Some(c), _) => *c,
        (Uncertainty::Jackknife, _, Some(j)) => *j,
        (Uncertainty::Larger, Some(c), Some(j)) => larger(c, j),
        (Uncertainty::Larger, Some(c), None) => {
            warnings.push(
                "std from pixel noise alone: the jackknife over views needs at least 3 \
                 views whose leave-one-out calibrations all succeed"
                    .into(),
            );
            *c
        }
        _ => nan,
    };
    Ok(Spread {
        covariance,
        noise: covariance_noise,
        jackknife: covariance_jackknife,
        sigma,
        dof,
    })
}
