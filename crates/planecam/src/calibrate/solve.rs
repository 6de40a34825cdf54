//! The calibration itself: the closed-form start ([`super::linear`]), the joint
//! maximum-likelihood refinement of the shared intrinsics and every view's pose (the engine,
//! [`crate::refine::refine`], one [`ViewData`] per view), residuals, flagged views and
//! corners, and two uncertainty estimates:
//!
//! - **noise**: the covariance of white pixel noise propagated through the solution,
//!   s^2 (J^T J)^-1 ([`crate::refine::covariance`]), with s^2 the residual variance over
//!   2N - p degrees of freedom (N points, p = free intrinsics + 6 per view);
//! - **jackknife over views**: the calibration is repeated with each view left out in turn
//!   (warm-started from the full solution) and the spread of those V solutions gives
//!   C_J = (V - 1) / V sum_i (theta_(i) - theta_bar)(theta_(i) - theta_bar)^T (Quenouille,
//!   Tukey; Efron & Stein 1981). It sees what white noise does not: errors that are shared by
//!   the points of one view (blur, a bent board, a detector bias, model error that differs
//!   with the board's position).
//!
//! Which one the result reports is [`Uncertainty`]; see its documentation for the default
//! and the measurement behind it.

use nalgebra::{SMatrix, Vector2};

use super::linear::{linear_start, Start, StartOptions};
use super::{prepare_views, PlaneView, View};
use crate::camera::Camera;
use crate::error::{Arg, Error, Result};
use crate::interrupt::{Interrupt, Never};
use crate::refine::{covariance, refine_interruptible, Mode, Modes, Pose, Problem, ViewData};

/// The distortion models (OpenCV's formulas and order); the name says which coefficients
/// are free, the others are zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    None,
    K1,
    K1K2,
    K1K2P1P2,
    K1K2P1P2K3,
}

impl Model {
    pub const NAMES: [&'static str; 5] = ["none", "k1", "k1k2", "k1k2p1p2", "k1k2p1p2k3"];

    pub fn from_name(name: &str) -> Result<Model> {
        Ok(match name {
            "none" => Model::None,
            "k1" => Model::K1,
            "k1k2" => Model::K1K2,
            "k1k2p1p2" => Model::K1K2P1P2,
            "k1k2p1p2k3" => Model::K1K2P1P2K3,
            other => {
                return Err(Error::InvalidValue {
                    arg: Arg::Options,
                    problem: format!(
                        "model must be one of {}; got {other:?}",
                        Model::NAMES.join(", ")
                    ),
                })
            }
        })
    }

    pub fn name(self) -> &'static str {
        Model::NAMES[self as usize]
    }

    /// Which of (k1, k2, p1, p2, k3) are free.
    pub fn free_distortion(self) -> [bool; 5] {
        match self {
            Model::None => [false; 5],
            Model::K1 => [true, false, false, false, false],
            Model::K1K2 => [true, true, false, false, false],
            Model::K1K2P1P2 => [true, true, true, true, false],
            Model::K1K2P1P2K3 => [true; 5],
        }
    }
}

/// Which covariance [`Calibration::covariance`] (and so `std`) reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Uncertainty {
    /// White pixel noise propagated (s^2 (J^T J)^-1, degrees-of-freedom corrected).
    Noise,
    /// The jackknife over views.
    Jackknife,
    /// Per parameter the larger of the two variances (the default): the noise floor where
    /// few views make the jackknife itself noisy, the jackknife where errors shared within
    /// views dominate.
    Larger,
}

impl Uncertainty {
    pub fn from_name(name: &str) -> Result<Uncertainty> {
        Ok(match name {
            "noise" => Uncertainty::Noise,
            "jackknife" => Uncertainty::Jackknife,
            "larger" => Uncertainty::Larger,
            other => {
                return Err(Error::InvalidValue {
                    arg: Arg::Options,
                    problem: format!(
                        "uncertainty must be one of noise, jackknife, larger; got {other:?}"
                    ),
                })
            }
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Uncertainty::Noise => "noise",
            Uncertainty::Jackknife => "jackknife",
            Uncertainty::Larger => "larger",
        }
    }
}

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrateOptions {
    pub model: Model,
    /// A known principal point, kept fixed.
    pub principal_point: Option<Vector2<f64>>,
    /// A known aspect ratio alpha = fy / fx, kept fixed.
    pub fix_alpha: Option<f64>,
    pub uncertainty: Uncertainty,
    /// Drop the flagged views and corners and solve again.
    pub reject_outliers: bool,
    /// A corner is flagged when its residual exceeds this many robust standard deviations
    /// (sigma = median |e| / sqrt(2 ln 2), the Rayleigh median). Default 5.
    pub outlier_threshold: f64,
    /// A view is flagged when its median residual exceeds this many times the median over
    /// the views (and that median plus 5 robust standard deviations, 1.4826 MAD). The median
    /// rather than the RMS, so that one bad corner flags the corner, not its view. Default
    /// 2.5.
    pub view_threshold: f64,
    pub max_iterations: usize,
    pub degeneracy_tol: f64,
    pub planarity_tol: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            model: Model::K1K2P1P2,
            principal_point: None,
            fix_alpha: None,
            uncertainty: Uncertainty::Larger,
            reject_outliers: false,
            outlier_threshold: 5.0,
            view_threshold: 2.5,
            max_iterations: 100,
            degeneracy_tol: crate::DEFAULT_DEGENERACY_TOL,
            planarity_tol: crate::DEFAULT_PLANARITY_TOL,
        }
    }
}

type Mat9 = SMatrix<f64, 9, 9>;

/// The result of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub camera: Camera,
    pub model: Model,
    /// Per view (in the order given): its pose in the frame of its points as given; `None`
    /// for views that failed or were rejected.
    pub poses: Vec<Option<Pose>>,
    /// Per view: observed minus projected pixels, one per point (NaN for failed views; for
    /// rejected corners the residual at the final solution all the same).
    pub residuals: Vec<Vec<Vector2<f64>>>,
    /// Per view RMS reprojection error over the points used (NaN for failed views; for
    /// rejected views, at the final solution).
    pub view_rms: Vec<f64>,
    /// RMS over all points used, as OpenCV's: sqrt(sum |e|^2 / N).
    pub rms: f64,
    /// The reported covariance of the intrinsics ([`INTRINSIC_NAMES`] order; zero for fixed).
    pub covariance: Mat9,
    /// White pixel noise propagated; `None` if the information matrix is singular.
    pub covariance_noise: Option<Mat9>,
    /// The jackknife over views; `None` with fewer than 3 views, if a refit failed, or when
    /// [`Uncertainty::Noise`] is asked for (it is not computed then).
    pub covariance_jackknife: Option<Mat9>,
    pub uncertainty: Uncertainty,
    /// The pixel noise estimate s (px): sqrt(residual cost / (2N - p)).
    pub sigma: f64,
    /// Degrees of freedom 2N - p.
    pub dof: usize,
    pub flagged_views: Vec<usize>,
    /// (view, point) pairs.
    pub flagged_points: Vec<(usize, usize)>,
    /// Whether the flagged views and corners were left out of the final solution.
    pub rejected: bool,
    /// Views that could not be used at all ([`Error::InView`]).
    pub failed: Vec<Error>,
    pub start: Start,
    pub iterations: usize,
    pub converged: bool,
    pub warnings: Vec<String>,
}

impl Calibration {
    pub fn std(&self) -> [f64; 9] {
        std::array::from_fn(|i| self.covariance[(i, i)].max(0.0).sqrt())
    }
}

fn modes(opts: &CalibrateOptions) -> Modes {
    let mut m = [Mode::Free; 9];
    if opts.fix_alpha.is_some() {
        m[1] = Mode::Fixed;
    }
    if opts.principal_point.is_some() {
        m[2] = Mode::Fixed;
        m[3] = Mode::Fixed;
    }
    for (k, free) in opts.model.free_distortion().iter().enumerate() {
        if !free {
            m[4 + k] = Mode::Fixed;
        }
    }
    Modes(m)
}

fn check(opts: &CalibrateOptions) -> Result<()> {
    for (name, v) in [
        ("outlier_threshold", opts.outlier_threshold),
        ("view_threshold", opts.view_threshold),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::InvalidValue {
                arg: Arg::Options,
                problem: format!("{name} must be a positive finite number; got {v}"),
            });
        }
    }
    Ok(())
}

/// The points of the views in use: per used view, (its index, the kept point indices, the
/// kept object points and pixels).
struct Active {
    views: Vec<ActiveView>,
}

/// A view in use: its index, the kept point indices, their object points and pixels.
type ActiveView = (usize, Vec<usize>, Vec<Vector2<f64>>, Vec<Vector2<f64>>);

impl Active {
    fn data(&self) -> Vec<ViewData<'_>> {
        self.views
            .iter()
            .map(|(_, _, o, q)| ViewData {
                object: o,
                image: q,
            })
            .collect()
    }

    fn points(&self) -> usize {
        self.views.iter().map(|v| v.2.len()).sum()
    }
}

fn residuals_of(camera: &Camera, pose: &Pose, v: &PlaneView) -> Vec<Vector2<f64>> {
    let (r1, r2) = (pose.rotation.column(0), pose.rotation.column(1));
    v.object
        .iter()
        .zip(&v.image)
        .map(|(p, q)| {
            let xc = r1 * p.x + r2 * p.y + pose.translation;
            camera
                .project(&xc)
                .map_or(Vector2::repeat(f64::NAN), |uv| q - uv)
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Views and corners far from the others (robust thresholds, see [`CalibrateOptions`]).
fn flag(
    residuals: &[Vec<Vector2<f64>>],
    used: &[usize],
    opts: &CalibrateOptions,
) -> (Vec<usize>, Vec<(usize, usize)>) {
    // Views: by their median residual, which one bad corner does not move, against the
    // median and MAD of those medians over the views.
    let typical: Vec<f64> = used
        .iter()
        .map(|&i| median(&mut residuals[i].iter().map(|e| e.norm()).collect::<Vec<_>>()))
        .collect();
    let med = median(&mut typical.clone());
    let mut dev: Vec<f64> = typical.iter().map(|r| (r - med).abs()).collect();
    let mad = 1.4826 * median(&mut dev);
    // Residuals under a thousandth of a pixel are rounding, never outliers (noise-free data).
    const FLOOR_PX: f64 = 1e-3;
    let view_limit = (opts.view_threshold * med)
        .max(med + 5.0 * mad)
        .max(FLOOR_PX);
    let views: Vec<usize> = if used.len() >= 3 {
        used.iter()
            .zip(&typical)
            .filter(|(_, &m)| m > view_limit)
            .map(|(&i, _)| i)
            .collect()
    } else {
        Vec::new()
    };
    // Corners: of the other views, against the residual distribution of those views.
    let rest: Vec<usize> = used
        .iter()
        .copied()
        .filter(|i| !views.contains(i))
        .collect();
    let mut norms: Vec<f64> = rest
        .iter()
        .flat_map(|&i| residuals[i].iter().map(|e| e.norm()))
        .filter(|e| e.is_finite())
        .collect();
    // Rayleigh: the median of |e| is sigma sqrt(2 ln 2) for Gaussian noise of sigma per axis.
    let sigma = median(&mut norms) / (2.0 * std::f64::consts::LN_2).sqrt();
    let limit = (opts.outlier_threshold * sigma).max(FLOOR_PX);
    let points = rest
        .iter()
        .flat_map(|&i| {
            residuals[i]
                .iter()
                .enumerate()
                .filter(move |(_, e)| e.norm() > limit)
                .map(move |(j, _)| (i, j))
        })
        .collect();
    (views, points)
}

/// The refinement stops once a step moves the answer by less than this fraction of its
/// standard deviation ([`Problem::with_std_tolerance`]). On the shipped webcam photos
/// (k1k2p1p2) that takes 9 to 10 steps instead of 15 to 25, and the answer differs from the
/// one converged to rounding by at most 4.4e-4 of its std (f by 4e-5 px; the RMS by 1e-10
/// relative).
const STD_TOLERANCE: f64 = 1e-3;

/// One refinement over `data` from `camera` and the views' poses.
fn solve(
    data: &[ViewData<'_>],
    modes: Modes,
    camera: &Camera,
    poses: &[Pose],
    max_iterations: usize,
    interrupt: &dyn Interrupt,
) -> Result<crate::refine::Refined> {
    let problem = Problem::new(data, modes, 1.0).with_std_tolerance(STD_TOLERANCE);
    refine_interruptible(&problem, camera, poses, max_iterations, interrupt)
}

fn views_needed(opts: &CalibrateOptions) -> usize {
    if opts.principal_point.is_some() {
        1
    } else {
        super::linear::MIN_VIEWS_FREE_PRINCIPAL_POINT
    }
}

/// Calibrates one camera from several views of a plane (see the module docs).
pub fn calibrate(
    views: &[View<'_>],
    image_size: Vector2<f64>,
    opts: &CalibrateOptions,
) -> Result<Calibration> {
    calibrate_interruptible(views, image_size, opts, &Never)
}

/// [`calibrate`], asking `interrupt` between refinement steps
/// ([`crate::refine::refine_interruptible`]): `Err(Error::Interrupted)` when it says stop.
pub fn calibrate_interruptible(
    views: &[View<'_>],
    image_size: Vector2<f64>,
    opts: &CalibrateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Calibration> {
    check(opts)?;
    let plane_views = prepare_views(views, opts.planarity_tol)?;
    let start = linear_start(
        &plane_views,
        image_size,
        &StartOptions {
            principal_point: opts.principal_point,
            fix_alpha: opts.fix_alpha,
            degeneracy_tol: opts.degeneracy_tol,
        },
    )?;
    let modes = modes(opts);
    let mut warnings = start.warnings.clone();
    let mut camera = Camera::pinhole(start.intrinsics);
    if let Some(a) = opts.fix_alpha {
        camera.intrinsics.alpha = a;
    }
    let mut poses: Vec<Option<Pose>> = start
        .poses
        .iter()
        .map(|p| {
            p.map(|(rotation, translation)| Pose {
                rotation,
                translation,
            })
        })
        .collect();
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
        let r = solve(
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
        let residuals: Vec<Vec<Vector2<f64>>> = (0..plane_views.len())
            .map(|i| match &poses[i] {
                Some(p) => residuals_of(&camera, p, &plane_views[i]),
                None => vec![Vector2::repeat(f64::NAN); plane_views[i].object.len()],
            })
            .collect();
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
    if !converged {
        warnings.push(format!(
            "the refinement stopped at max_iterations = {} before converging",
            opts.max_iterations
        ));
    }

    // Views left out: their pose at the final camera (intrinsics fixed), so that their
    // reported residuals are those of this calibration.
    let active_ids: Vec<usize> = active.views.iter().map(|v| v.0).collect();
    for i in (0..plane_views.len()).filter(|i| usable[*i] && !active_ids.contains(i)) {
        let v = &plane_views[i];
        let data = [ViewData {
            object: &v.object,
            image: &v.image,
        }];
        let problem = Problem::new(&data, Modes::FIXED, 1.0);
        let pose = poses[i].expect("usable views have poses");
        let r = refine_interruptible(&problem, &camera, &[pose], opts.max_iterations, interrupt)?;
        if r.pixel_cost.is_finite() {
            poses[i] = Some(r.poses[0]);
        }
    }

    // Final residuals over all views (used or not), statistics over the points used.
    let residuals: Vec<Vec<Vector2<f64>>> = (0..plane_views.len())
        .map(|i| match &poses[i] {
            Some(p) => residuals_of(&camera, p, &plane_views[i]),
            None => vec![Vector2::repeat(f64::NAN); plane_views[i].object.len()],
        })
        .collect();
    let view_rms: Vec<f64> = residuals
        .iter()
        .map(|e| (e.iter().map(|e| e.norm_squared()).sum::<f64>() / e.len() as f64).sqrt())
        .collect();
    let n = active.points();
    let used_cost: f64 = active
        .views
        .iter()
        .map(|(i, idx, _, _)| {
            idx.iter()
                .map(|&j| residuals[*i][j].norm_squared())
                .sum::<f64>()
        })
        .sum();
    let rms = (used_cost / n as f64).sqrt();
    let data = active.data();
    let problem = Problem::new(&data, modes, 1.0);
    let p = problem.free_intrinsics() + 6 * active.views.len();
    let dof = (2 * n).saturating_sub(p);
    let sigma = if dof > 0 {
        (used_cost / dof as f64).sqrt()
    } else {
        f64::NAN
    };
    let pose_list: Vec<Pose> = active
        .views
        .iter()
        .map(|v| poses[v.0].expect("active views have poses"))
        .collect();
    let covariance_noise =
        covariance(&problem, &camera, &pose_list).map(|c| c.intrinsics * (sigma * sigma));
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
    let covariance_jackknife = match opts.uncertainty {
        Uncertainty::Noise => None,
        _ => jackknife(
            &active,
            modes,
            &camera,
            &pose_list,
            opts.max_iterations,
            interrupt,
        )?,
    };
    let nan = Mat9::from_element(f64::NAN);
    let covariance = match (opts.uncertainty, &covariance_noise, &covariance_jackknife) {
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
    Ok(Calibration {
        camera,
        model: opts.model,
        poses: poses
            .iter()
            .zip(&plane_views)
            .map(|(p, v)| {
                p.map(|p| {
                    let (rotation, translation) = v.pose_to_user(&p.rotation, &p.translation);
                    Pose {
                        rotation,
                        translation,
                    }
                })
            })
            .collect(),
        residuals,
        view_rms,
        rms,
        covariance,
        covariance_noise,
        covariance_jackknife,
        uncertainty: opts.uncertainty,
        sigma,
        dof,
        flagged_views,
        flagged_points,
        rejected,
        failed: start.failed.clone(),
        start,
        iterations,
        converged,
        warnings,
    })
}

/// Per parameter the larger variance: the covariance with the larger diagonal's correlation
/// kept, C = D R D with D = max of the two std and R the correlation of the noise covariance.
fn larger(noise: &Mat9, jack: &Mat9) -> Mat9 {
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
fn jackknife(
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
            let r = solve(&sub, modes, camera, &sub_poses, max_iterations, interrupt)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::ObjectPoints;
    use crate::camera::{Distortion, Intrinsics};
    use crate::rotation::rvec_to_rotation;
    use nalgebra::Vector3;

    fn truth() -> Camera {
        Camera {
            intrinsics: Intrinsics {
                f: 810.0,
                alpha: 0.99,
                cx: 324.0,
                cy: 236.0,
            },
            distortion: Distortion::from_array([-0.15, 0.08, 0.0012, -0.0007, 0.0]),
        }
    }

    /// The board, its pixels in each view, and the views' poses.
    type Scene = (Vec<Vector2<f64>>, Vec<Vec<Vector2<f64>>>, Vec<Pose>);

    fn scene(camera: &Camera) -> Scene {
        let board: Vec<Vector2<f64>> = (0..6)
            .flat_map(|r| (0..9).map(move |c| Vector2::new(c as f64 - 4.0, r as f64 - 2.5)))
            .map(|p| p * 0.025)
            .collect();
        let poses: Vec<Pose> = [
            [0.4, -0.2, 0.1],
            [-0.3, 0.35, -0.2],
            [0.2, 0.5, 0.9],
            [-0.45, -0.3, -0.5],
            [0.1, -0.5, 0.3],
        ]
        .iter()
        .enumerate()
        .map(|(k, r)| Pose {
            rotation: rvec_to_rotation(&Vector3::from_row_slice(r)),
            translation: Vector3::new(0.01 * k as f64, -0.01, 0.45 + 0.03 * k as f64),
        })
        .collect();
        let images = poses
            .iter()
            .map(|p| {
                board
                    .iter()
                    .map(|b| {
                        let x = p.rotation * Vector3::new(b.x, b.y, 0.0) + p.translation;
                        camera.project(&x).unwrap()
                    })
                    .collect()
            })
            .collect();
        (board, images, poses)
    }

    /// One view per image of the same board.
    fn views_of<'a>(board: &'a [Vector2<f64>], images: &'a [Vec<Vector2<f64>>]) -> Vec<View<'a>> {
        images
            .iter()
            .map(|q| View {
                object: ObjectPoints::Plane(board),
                image: q,
            })
            .collect()
    }

    #[test]
    fn an_interrupt_stops_the_calibration_and_otherwise_changes_nothing() {
        let cam = truth();
        let (board, images, _) = scene(&cam);
        let views = views_of(&board, &images);
        let size = Vector2::new(640.0, 480.0);
        let opts = CalibrateOptions::default();
        // Asked at the first refinement step: stops there.
        let asked = std::cell::Cell::new(0);
        let stop = || {
            asked.set(asked.get() + 1);
            true
        };
        assert_eq!(
            calibrate_interruptible(&views, size, &opts, &stop).err(),
            Some(Error::Interrupted)
        );
        assert_eq!(asked.get(), 1);
        // Asked and told to go on: the same calibration as without asking.
        let go_on = || {
            asked.set(asked.get() + 1);
            false
        };
        let c = calibrate_interruptible(&views, size, &opts, &go_on).unwrap();
        assert!(asked.get() > 1);
        assert_eq!(c.camera, calibrate(&views, size, &opts).unwrap().camera);
    }

    #[test]
    fn exact_on_noise_free_views_with_distortion_and_the_options_hold() {
        let cam = truth();
        let (board, images, poses) = scene(&cam);
        let views = views_of(&board, &images);
        let c = calibrate(&views, Vector2::new(640.0, 480.0), &Default::default()).unwrap();
        let (got, want) = (c.camera.params(), cam.params());
        for k in 0..9 {
            assert!(
                (got[k] - want[k]).abs() < 1e-8 * want[k].abs().max(1.0),
                "{k}"
            );
        }
        assert!(c.rms < 1e-8 && c.converged && c.flagged_views.is_empty());
        assert!(c.flagged_points.is_empty());
        for (p, q) in c.poses.iter().zip(&poses) {
            let p = p.unwrap();
            assert!((p.rotation - q.rotation).norm() < 1e-9);
            assert!((p.translation - q.translation).norm() < 1e-9);
        }
        assert_eq!(c.std()[8], 0.0);
        assert!(c.covariance_jackknife.is_some() && c.covariance_noise.is_some());
        // Fixed principal point and alpha stay exactly as given; the noise-only choice skips
        // the jackknife.
        let opts = CalibrateOptions {
            principal_point: Some(Vector2::new(324.0, 236.0)),
            fix_alpha: Some(0.99),
            model: Model::K1K2P1P2,
            uncertainty: Uncertainty::Noise,
            ..Default::default()
        };
        let c = calibrate(&views[..2], Vector2::new(640.0, 480.0), &opts).unwrap();
        assert_eq!(
            (
                c.camera.intrinsics.cx,
                c.camera.intrinsics.cy,
                c.camera.intrinsics.alpha
            ),
            (324.0, 236.0, 0.99)
        );
        assert!((c.camera.intrinsics.f - 810.0).abs() < 1e-7);
        assert!(c.covariance_jackknife.is_none());
        assert_eq!(c.std()[1], 0.0);
    }

    #[test]
    fn model_names_and_bad_options() {
        for name in Model::NAMES {
            assert_eq!(Model::from_name(name).unwrap().name(), name);
        }
        assert!(Model::from_name("fisheye")
            .unwrap_err()
            .to_string()
            .contains("k1k2p1p2k3"));
        assert!(Uncertainty::from_name("bootstrap").is_err());
        let (board, images, _) = scene(&truth());
        let views = [View {
            object: ObjectPoints::Plane(&board),
            image: &images[0],
        }];
        let opts = CalibrateOptions {
            outlier_threshold: -1.0,
            ..Default::default()
        };
        assert!(calibrate(&views, Vector2::new(640.0, 480.0), &opts)
            .unwrap_err()
            .to_string()
            .contains("outlier_threshold"));
        assert!(matches!(
            calibrate(&views, Vector2::new(640.0, 480.0), &Default::default()),
            Err(Error::TooFewViews { needed: 3, .. })
        ));
    }
}
