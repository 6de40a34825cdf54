//! The estimators users call (beyond the paper): a start from the paper's linear solver (or a
//! feasible fallback when eq. 10 has no real solution), then the refinement engine
//! ([`crate::refine`]) to the maximum-likelihood estimate under Gaussian pixel noise, or the
//! maximum a posteriori one where some intrinsics are under a prior, and its covariance.
//!
//! - [`estimate`] / [`estimate_3d`]: f, alpha ([`AlphaModel`]: free as in the paper, under a
//!   square-pixel prior, or fixed so that f alone is estimated, the paper's reference [10],
//!   Abidi & Chandra 1995), R, t; and, beyond the paper's camera, the principal
//!   point under a Gaussian prior ([`EstimateOptions::principal_point_sigma`]) and lens
//!   distortion in OpenCV's model ([`EstimateOptions::distortion`]).
//! - [`estimate_pose`] / [`estimate_pose_3d`]: R, t of a calibrated camera (intrinsics and
//!   distortion known); both poses of the planar two-fold ambiguity are refined and the better
//!   one is returned.
//!
//! Uncertainty: the covariance is the inverse of J^T W J at the solution, W = 1 / s^2 on the
//! pixel residuals and the priors' information on the parameters under a prior, so the prior
//! uncertainty of the principal point and the distortion flows into the std of everything else.
//! s is the given `sigma` if there is one, else estimated from the residuals with the degrees of
//! freedom 2N - p_eff, where p_eff counts the 6 pose parameters, the free intrinsics, and, for
//! each parameter under a prior, the share of its information that comes from the data
//! (1 - posterior variance / prior variance; the trace of the hat matrix). With no degree of
//! freedom left and no `sigma`, the std are NaN and a warning says what the priors alone imply.
//!
//! The plane coordinates are centred on their centroid before anything else, so the answer does
//! not depend on where the origin of the object coordinates lies.

use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};

use crate::camera::{Camera, Distortion, Intrinsics};
use crate::checks::{check_inputs, fmt_num};
use crate::degeneracy::classify;
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::interrupt::{Interrupt, Never};
use crate::plane::PlaneFrame;
use crate::refine::{covariance, refine_interruptible, Mode, Modes, Pose, Problem, ViewData};
use crate::solve::SolveOptions;
use crate::solvers::eq10::fixed_alpha_u;
use crate::solvers::planar_pose::{flipped_pose, in_front, pose_from_homography};
use crate::solvers::solve_from_homography;

/// Names of the estimate's parameters, in covariance order: the nine intrinsics of
/// [`crate::camera::INTRINSIC_NAMES`], then the pose (rx, ry, rz, tx, ty, tz).
pub const PARAM_NAMES: [&str; 15] = [
    "f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "rx", "ry", "rz", "tx", "ty", "tz",
];

/// The covariance of the 15 parameters of [`PARAM_NAMES`].
pub type Mat15 = SMatrix<f64, 15, 15>;

/// Default standard deviation of the principal point's prior, as a fraction of the image
/// diagonal, per axis (see [`principal_point_prior_sigma`]).
pub const DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION: f64 = 0.03;

/// Default standard deviations of the zero-mean priors on k1 and k2 when they are estimated.
pub const DEFAULT_DISTORTION_SIGMA: [f64; 2] = [0.25, 0.5];

/// The distortion model of the Python API's `estimate` when none is given.
pub const DEFAULT_DISTORTION_MODEL: DistortionModel = DistortionModel::Auto;

/// The largest `max_iterations` accepted (the refinement converges in tens of steps).
pub const MAX_ITERATIONS_LIMIT: usize = 10_000;

/// The least number of points, and the least spread of the points (their largest distance from
/// the principal point as a fraction of the image's half-diagonal, or, without an image size,
/// as a normalized radius x / f), for which distortion is estimated rather than kept fixed.
pub const DISTORTION_MIN_POINTS: [usize; 2] = [8, 12];
pub const DISTORTION_MIN_SPREAD: f64 = 0.6;

/// The default prior sigma of the principal point of a `width` x `height` image, pixels:
/// [`DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION`] of the diagonal.
pub fn principal_point_prior_sigma(width: f64, height: f64) -> f64 {
    DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION * width.hypot(height)
}

/// The default prior on f for a `width` x `height` image when the camera is unknown: log-normal
/// with its median at the image diagonal and a standard deviation of ln 10 in ln f, so that
/// one standard deviation spans 0.1 to 10 diagonals (fisheye to long telephoto). Its
/// information, 1 / ln(10)^2 = 0.19 in ln f, is negligible wherever a view determines f (a 10 %
/// std of f means an information of 100), and keeps f finite where it does not.
pub fn default_focal_prior(width: f64, height: f64) -> (f64, f64) {
    (width.hypot(height), std::f64::consts::LN_10)
}

/// Which lens distortion [`estimate`] models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DistortionModel {
    /// The pinhole camera (the paper's model).
    None,
    /// [`DistortionModel::K1`] when the points allow it, else [`DistortionModel::None`] without
    /// a warning (the default of the Python API).
    Auto,
    /// k1 estimated under a zero-mean prior (when the points allow it).
    K1,
    /// k1 and k2 estimated under zero-mean priors (when the points allow it).
    K1K2,
    /// Known coefficients, kept fixed.
    Fixed(Distortion),
}

impl DistortionModel {
    /// The model's name, as the Python API spells it.
    pub fn name(&self) -> &'static str {
        match self {
            DistortionModel::None => "none",
            DistortionModel::Auto => "auto",
            DistortionModel::K1 => "k1",
            DistortionModel::K1K2 => "k1k2",
            DistortionModel::Fixed(_) => "fixed",
        }
    }

    /// The model of a name: "none", "auto", "k1" or "k1k2".
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(DistortionModel::None),
            "auto" => Ok(DistortionModel::Auto),
            "k1" => Ok(DistortionModel::K1),
            "k1k2" => Ok(DistortionModel::K1K2),
            other => Err(Error::InvalidValue {
                arg: Arg::Distortion,
                problem: format!(
                    "must be \"auto\", \"none\", \"k1\", \"k1k2\" or five coefficients (k1, k2, p1, p2, k3); got {other:?}"
                ),
            }),
        }
    }

    fn estimated(&self) -> usize {
        match self {
            DistortionModel::K1 | DistortionModel::Auto => 1,
            DistortionModel::K1K2 => 2,
            _ => 0,
        }
    }
}

/// Default standard deviation of ln alpha under [`AlphaModel::Prior`]: 0.005, half a percent
/// (real digital cameras have square pixels to a fraction of a percent; the webcams of the
/// test photos calibrate to alpha = 0.99926 +- 0.00054).
pub const DEFAULT_ALPHA_SIGMA: f64 = 0.005;

/// How [`estimate`] treats the aspect ratio alpha = fy / fx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaModel {
    /// Estimated from the data alone: the paper's model (eqs. 10-11). Undetermined where the
    /// plane is nearly parallel to the camera's x or y axis (the degenerate case of eq. 11).
    Free,
    /// Under a log-normal prior with median 1 (square pixels) and this standard deviation of
    /// ln alpha ([`DEFAULT_ALPHA_SIGMA`] by default). The start solves eq. (10) with alpha = 1
    /// (the paper's reference [10]), so planes parallel to a camera axis start right.
    Prior { sigma_log: f64 },
    /// Fixed at this value: f alone is estimated (the paper's reference [10]).
    Fixed(f64),
}

impl AlphaModel {
    /// The default for a view: [`AlphaModel::Free`] (the paper's setting) when the principal
    /// point is known, square pixels under the prior ([`DEFAULT_ALPHA_SIGMA`]) for a photo
    /// from an unknown camera (only its image size known).
    pub fn default_for(principal_point_known: bool) -> Self {
        if principal_point_known {
            AlphaModel::Free
        } else {
            AlphaModel::Prior {
                sigma_log: DEFAULT_ALPHA_SIGMA,
            }
        }
    }

    /// The model's name, as the Python API spells it ("free", "prior" or "fixed").
    pub fn name(&self) -> &'static str {
        match self {
            AlphaModel::Free => "free",
            AlphaModel::Prior { .. } => "prior",
            AlphaModel::Fixed(_) => "fixed",
        }
    }

    /// The value alpha starts from and the linear solvers use, when it is not free: the fixed
    /// value, or 1 (the prior's median).
    pub fn known(&self) -> Option<f64> {
        match *self {
            AlphaModel::Free => None,
            AlphaModel::Prior { .. } => Some(1.0),
            AlphaModel::Fixed(a) => Some(a),
        }
    }

    /// The fixed value, if alpha is fixed.
    pub fn fixed(&self) -> Option<f64> {
        match *self {
            AlphaModel::Fixed(a) => Some(a),
            _ => None,
        }
    }
}

/// Options of the estimators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateOptions {
    /// How alpha = fy / fx is treated (free, under the square-pixel prior, or fixed).
    pub alpha: AlphaModel,
    /// Run the refinement (otherwise return the start).
    pub refine: bool,
    /// Known pixel noise (standard deviation per coordinate) for the covariance.
    pub sigma: Option<f64>,
    /// Iteration limit of the refinement, at most [`MAX_ITERATIONS_LIMIT`].
    pub max_iterations: usize,
    /// Tolerances shared with the linear solver.
    pub solve: SolveOptions,
    /// Standard deviation (pixels, per axis) of a Gaussian prior on the principal point,
    /// centred on the given one; 0 means the principal point is known exactly.
    pub principal_point_sigma: f64,
    /// The distortion model.
    pub distortion: DistortionModel,
    /// Standard deviations of the zero-mean priors on k1 and k2 when estimated.
    pub distortion_sigma: [f64; 2],
    /// The image size (width, height), pixels, if known: used to judge whether the points
    /// spread enough to estimate distortion, and whether it folds over inside the image.
    pub image_size: Option<(f64, f64)>,
    /// A log-normal prior on f: (median, standard deviation of ln f). It only keeps f finite
    /// where a view does not determine it (see [`default_focal_prior`]).
    pub focal_prior: Option<(f64, f64)>,
}

impl Default for EstimateOptions {
    fn default() -> Self {
        EstimateOptions {
            alpha: AlphaModel::Free,
            refine: true,
            sigma: None,
            max_iterations: 100,
            solve: SolveOptions::default(),
            principal_point_sigma: 0.0,
            distortion: DistortionModel::None,
            distortion_sigma: DEFAULT_DISTORTION_SIGMA,
            image_size: None,
            focal_prior: None,
        }
    }
}

fn invalid(arg: Arg, problem: String) -> Error {
    Error::InvalidValue { arg, problem }
}

/// The relative std of a free alpha above which [`estimate`] warns that the view does not
/// determine it (near eq. 11's degenerate set): 5 %, ten times the spread of real cameras.
pub const ALPHA_UNDETERMINED_STD: f64 = 0.05;

/// The range of a fixed alpha (alpha = fy / fx): beyond it no real camera, and fy = alpha f
/// would lose the precision of f.
pub const FIX_ALPHA_RANGE: (f64, f64) = (1e-3, 1e3);

/// The range of `alpha_sigma` (the std of ln alpha under [`AlphaModel::Prior`]): below it the
/// prior is a fixed alpha in all but name (the information matrix loses its precision), above
/// it no prior at all.
pub const ALPHA_SIGMA_RANGE: (f64, f64) = (1e-6, 1.0);

/// Checks a fixed alpha against [`FIX_ALPHA_RANGE`]; `option` names the argument it came from
/// (`alpha`, or the older `fix_alpha`).
pub fn check_alpha_value(option: &'static str, a: f64) -> Result<()> {
    let (lo, hi) = FIX_ALPHA_RANGE;
    if a > 0.0 && a >= lo && a <= hi {
        return Ok(());
    }
    Err(Error::InvalidOption {
        option,
        problem: format!(
            "must be a positive number in [0.001, 1000] (alpha = fy / fx), \"prior\" or \"free\"; got {}",
            fmt_num(a)
        ),
    })
}

/// The range of `sigma` (pixels): its square must stay finite and non-zero in the covariance.
pub const SIGMA_RANGE: (f64, f64) = (1e-12, 1e6);

impl EstimateOptions {
    /// The options for a photo of `width` x `height` pixels (or no image size): the size for
    /// the distortion and fold tests, and the default prior on f ([`default_focal_prior`]).
    pub fn with_image_size(self, size: Option<(f64, f64)>) -> Self {
        EstimateOptions {
            image_size: size,
            focal_prior: size.map(|(w, h)| default_focal_prior(w, h)),
            ..self
        }
    }

    fn check(&self) -> Result<()> {
        if let Some(a) = self.alpha.fixed() {
            check_alpha_value("alpha", a)?;
        }
        let (slo, shi) = SIGMA_RANGE;
        if let Some(x) = self.sigma {
            if !(x > 0.0 && x >= slo && x <= shi) {
                return Err(Error::InvalidOption {
                    option: "sigma",
                    problem: format!(
                        "must be a positive finite number in [1e-12, 1e6] (pixels); got {}",
                        fmt_num(x)
                    ),
                });
            }
        }
        if self.max_iterations > MAX_ITERATIONS_LIMIT {
            return Err(Error::InvalidOption {
                option: "max_iterations",
                problem: format!(
                    "must be at most {MAX_ITERATIONS_LIMIT} (the refinement converges in tens of steps); got {}",
                    self.max_iterations
                ),
            });
        }
        if let AlphaModel::Prior { sigma_log } = self.alpha {
            let (lo, hi) = ALPHA_SIGMA_RANGE;
            if !(sigma_log >= lo && sigma_log <= hi) {
                return Err(Error::InvalidOption {
                    option: "alpha_sigma",
                    problem: format!(
                        "must be a number in [{lo:e}, {hi}] (the std of ln alpha; 0.005 = half a percent); got {}",
                        fmt_num(sigma_log)
                    ),
                });
            }
        }
        let s = self.principal_point_sigma;
        if !(s.is_finite() && s >= 0.0) {
            return Err(invalid(
                Arg::PrincipalPointSigma,
                format!("must be a finite number >= 0 (pixels; 0 = known exactly); got {s}"),
            ));
        }
        for s in self.distortion_sigma {
            if !(s.is_finite() && s > 0.0) {
                return Err(invalid(
                    Arg::DistortionSigma,
                    format!("must be two positive finite numbers (the prior sigma of k1 and k2); got {s}"),
                ));
            }
        }
        if let DistortionModel::Fixed(d) = self.distortion {
            if !d.to_array().iter().all(|k| k.is_finite()) {
                return Err(invalid(
                    Arg::Distortion,
                    format!("coefficients must be finite; got {:?}", d.to_array()),
                ));
            }
        }
        if let Some((w, h)) = self.image_size {
            crate::camera::principal_point_from_image_size(w, h)?;
        }
        if let Some((median, sigma_log)) = self.focal_prior {
            if !(median.is_finite() && median > 0.0 && sigma_log.is_finite() && sigma_log > 0.0) {
                return Err(invalid(
                    Arg::Options,
                    format!("focal_prior must be (median > 0, sigma_log > 0), finite; got ({median}, {sigma_log})"),
                ));
            }
        }
        Ok(())
    }
}

/// How the refinement was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// The paper's linear solver (eq. 10).
    Linear,
    /// The linear solver for f with alpha fixed (both equations of eq. 10, least squares).
    FixedAlpha,
    /// Eq. (10) had no real solution: the best f on a search (alpha = 1 or the fixed alpha).
    Fallback,
    /// Known intrinsics: the pose from the homography (eq. 9).
    Homography,
}

impl Start {
    pub fn name(self) -> &'static str {
        match self {
            Start::Linear => "linear",
            Start::FixedAlpha => "fixed_alpha",
            Start::Fallback => "fallback",
            Start::Homography => "homography",
        }
    }
}

/// The result of the estimators.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub intrinsics: Intrinsics,
    pub distortion: Distortion,
    /// World to camera rotation.
    pub rotation: Matrix3<f64>,
    /// World to camera translation.
    pub translation: Vector3<f64>,
    /// Covariance of the parameters of [`PARAM_NAMES`]; NaN where undetermined, zero rows for
    /// fixed parameters.
    pub covariance: Mat15,
    /// How each intrinsic was treated: fixed, free or under a prior.
    pub modes: Modes,
    /// The pixel noise used for the covariance: the given `sigma`, or the estimate from the
    /// residuals (NaN when there is no degree of freedom to estimate it).
    pub pixel_sigma: f64,
    /// RMS reprojection error, px.
    pub reprojection_rms: f64,
    /// Accepted refinement steps.
    pub iterations: usize,
    /// Whether the refinement met its convergence test (true when not refining).
    pub converged: bool,
    pub start: Start,
    pub warnings: Vec<String>,
    /// For 3-D input: the fitted plane frame.
    pub plane: Option<PlaneFrame>,
}

impl Estimate {
    /// Standard deviations, in the order of [`PARAM_NAMES`].
    pub fn std(&self) -> [f64; 15] {
        std::array::from_fn(|i| self.covariance[(i, i)].sqrt())
    }

    /// The rotation as an axis-angle vector.
    pub fn rvec(&self) -> Vector3<f64> {
        crate::rotation::rotation_to_rvec(&self.rotation)
    }

    /// The camera (intrinsics and distortion).
    pub fn camera(&self) -> Camera {
        Camera {
            intrinsics: self.intrinsics,
            distortion: self.distortion,
        }
    }

    /// Moves the object frame: the points given to the estimator were X - offset in the frame
    /// X (a rotation `axes` applied first for 3-D input); brings pose and covariance to X.
    fn change_frame(&mut self, axes: &Matrix3<f64>, offset: &Vector3<f64>) {
        // X_cam = R_p A^T (X - o) + t_p, so R = R_p A^T and t = t_p - R o. A rotation error d
        // (about the camera axes) moves t by (R o) x d.
        let r = self.rotation * axes.transpose();
        let t = self.translation - r * offset;
        // C <- A C A^T with A the identity plus S = [R o]x in the (t, r) block: rows of t gain
        // S times the rows of r, then columns likewise (no 15 x 15 products).
        let s = (r * offset).cross_matrix();
        let c = &mut self.covariance;
        let rows: SMatrix<f64, 3, 15> = s * c.fixed_rows::<3>(9);
        let mut t_rows = c.fixed_rows_mut::<3>(12);
        t_rows += rows;
        let cols: SMatrix<f64, 15, 3> = c.fixed_columns::<3>(9) * s.transpose();
        let mut t_cols = c.fixed_columns_mut::<3>(12);
        t_cols += cols;
        self.rotation = r;
        self.translation = t;
    }
}

/// f for fixed alpha from eq. (10) ([`fixed_alpha_u`]). `Err` for a degenerate system,
/// `Ok(None)` when u <= 0.
fn fixed_alpha_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    object: &[Vector2<f64>],
    tol: f64,
) -> Result<Option<f64>> {
    let (u, size) = fixed_alpha_u(hc, alpha);
    if !(size > tol) {
        return Err(Error::Degenerate(classify(hc, object, size)));
    }
    Ok((u > 0.0 && u.is_finite()).then(|| 1.0 / u.sqrt()))
}

fn pinhole(f: f64, alpha: f64, pp: &Vector2<f64>) -> Intrinsics {
    Intrinsics {
        f,
        alpha,
        cx: pp.x,
        cy: pp.y,
    }
}

/// The best f on a logarithmic search, for a fixed alpha, poses from the homography.
fn search_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    pp: &Vector2<f64>,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    hint: Option<f64>,
    range: Option<(f64, f64)>,
) -> Option<(Intrinsics, Pose)> {
    let n = image.len() as f64;
    let radius = (image.iter().map(|q| (q - pp).norm_squared()).sum::<f64>() / n)
        .sqrt()
        .max(1.0);
    // 0.1 to 1000 radii of the points, or the plausible range of a prior on f (a nearly
    // fronto-parallel view fits almost as well with any f, and a search over all of them
    // picks an absurd one).
    let (lo, hi) = range.unwrap_or((0.1 * radius, 1000.0 * radius));
    let grid = (0..=90).map(|k| lo * (hi / lo).powf(k as f64 / 90.0));
    let hint = hint.filter(|f| (lo..=hi).contains(f));
    let mut best: Option<(f64, Intrinsics, Pose)> = None;
    for f in grid.chain(hint) {
        let Some((rotation, translation)) = pose_from_homography(hc, f, alpha, object) else {
            continue;
        };
        let k = pinhole(f, alpha, pp);
        let pose = Pose {
            rotation,
            translation,
        };
        let c = crate::refine::pinhole_cost(&k, &pose, object, image);
        if c.is_finite() && best.as_ref().is_none_or(|(bc, _, _)| c < *bc) {
            best = Some((c, k, pose));
        }
    }
    best.map(|(_, k, p)| (k, p))
}

/// The paper's linear start (or the fixed-alpha one, or the fallback search) from the
/// homography of `image` (pixels, already undistorted if the distortion is known).
fn linear_start(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &EstimateOptions,
    warnings: &mut Vec<String>,
) -> Result<(Intrinsics, Pose, Start)> {
    let hc = homography_about(object, image, pp)?;
    // One standard deviation of the prior on f either way.
    let range = opts
        .focal_prior
        .map(|(median, s)| (median * (-s).exp(), median * s.exp()));
    let behind = || {
        Error::Degenerate(Degeneracy::PointsBehindCamera {
            count: object.len(),
        })
    };
    let pose = |(rotation, translation)| Pose {
        rotation,
        translation,
    };
    match opts.alpha.known() {
        Some(alpha) => {
            let f = fixed_alpha_focal(&hc, alpha, object, opts.solve.degeneracy_tol)?;
            match f.and_then(|f| pose_from_homography(&hc, f, alpha, object).map(|p| (f, p))) {
                Some((f, p)) => Ok((pinhole(f, alpha, pp), pose(p), Start::FixedAlpha)),
                None => {
                    warnings.push(format!("eq. (10) with alpha = {alpha} has no positive 1/f^2; started from a search over f"));
                    let (k, p) = search_focal(&hc, alpha, pp, object, image, None, range)
                        .ok_or_else(behind)?;
                    Ok((k, p, Start::Fallback))
                }
            }
        }
        None => match solve_from_homography(&hc, pp, object, opts.solve.degeneracy_tol) {
            Ok(s) => Ok((
                s.intrinsics,
                Pose {
                    rotation: s.rotation,
                    translation: s.translation,
                },
                Start::Linear,
            )),
            Err(Error::NoRealSolution { u, w }) => {
                warnings.push(format!(
                    "the linear solver had no real solution (u = {u:.3e}, w = {w:.3e}); started from the best alpha = 1 solution of eq. (10) and a search over f"
                ));
                let hint = fixed_alpha_focal(&hc, 1.0, object, 0.0).ok().flatten();
                let (k, p) =
                    search_focal(&hc, 1.0, pp, object, image, hint, range).ok_or_else(behind)?;
                Ok((k, p, Start::Fallback))
            }
            Err(e) => Err(e),
        },
    }
}

/// Refuses given distortion coefficients that fold over inside the image.
fn check_fold(camera: &Camera, opts: &EstimateOptions) -> Result<()> {
    let Some((w, h)) = opts.image_size else {
        return Ok(());
    };
    match camera.fold_radius_in_image(w, h) {
        None => Ok(()),
        Some(r) => Err(invalid(
            Arg::Distortion,
            format!(
                "{:?} folds over {r:.0} px from the principal point, inside the {w} x {h} image (the model is not one-to-one there): check the coefficients and their order (k1, k2, p1, p2, k3)",
                camera.distortion.to_array()
            ),
        )),
    }
}

/// Undistorts pixels with a known camera (for the linear start of a known lens).
fn undistort_all(camera: &Camera, image: &[Vector2<f64>]) -> Result<Vec<Vector2<f64>>> {
    image
        .iter()
        .enumerate()
        .map(|(i, q)| camera.undistort_pixel(q, Arg::ImagePoints, i))
        .collect()
}

/// The modes of the intrinsics for the options: those to estimate with, those of the
/// covariance (distortion the points do not allow estimating stays at zero but keeps its prior
/// there), and a warning when distortion was asked for and is not estimated.
fn modes_for(
    opts: &EstimateOptions,
    pp: &Vector2<f64>,
    f: f64,
    image: &[Vector2<f64>],
) -> (Modes, Modes, Option<String>) {
    let mut modes = Modes::FIXED;
    modes.0[0] = match opts.focal_prior {
        Some((median, sigma_log)) => Mode::LogPrior { median, sigma_log },
        None => Mode::Free,
    };
    modes.0[1] = match opts.alpha {
        AlphaModel::Free => Mode::Free,
        AlphaModel::Prior { sigma_log } => Mode::LogPrior {
            median: 1.0,
            sigma_log,
        },
        AlphaModel::Fixed(_) => Mode::Fixed,
    };
    if opts.principal_point_sigma > 0.0 {
        let sigma = opts.principal_point_sigma;
        modes.0[2] = Mode::Prior { mean: pp.x, sigma };
        modes.0[3] = Mode::Prior { mean: pp.y, sigma };
    }
    let wanted = opts.distortion.estimated();
    // "auto" models distortion on photos (an image size is known); a caller who gives only
    // the principal point has a calibrated (or simulated) camera and gets the pinhole.
    if wanted == 0 || (opts.distortion == DistortionModel::Auto && opts.image_size.is_none()) {
        return (modes, modes, None);
    }
    let n = image.len();
    let reach = image.iter().map(|q| (q - pp).norm()).fold(0.0f64, f64::max);
    let (spread, of_what) = match opts.image_size {
        Some((w, h)) => (reach / (0.5 * w.hypot(h)), "of the image half-diagonal"),
        None => (reach / f, "in normalized radius (x / f)"),
    };
    let min_points = DISTORTION_MIN_POINTS[wanted - 1];
    let reason = if n < min_points {
        Some(format!(
            "{n} points (distortion \"{}\" needs at least {min_points})",
            opts.distortion.name()
        ))
    } else if spread < DISTORTION_MIN_SPREAD {
        Some(format!(
            "the points reach {:.0} % {of_what} from the principal point (at least {:.0} % needed)",
            100.0 * spread,
            100.0 * DISTORTION_MIN_SPREAD
        ))
    } else {
        None
    };
    let mut under_prior = modes;
    for k in 0..wanted {
        under_prior.0[4 + k] = Mode::Prior {
            mean: 0.0,
            sigma: opts.distortion_sigma[k],
        };
    }
    match reason {
        // Not estimated, but not ignored either: the coefficients stay at zero and their prior
        // uncertainty enters the covariance (what the view cannot estimate still blurs it).
        Some(reason) => (
            modes,
            under_prior,
            (opts.distortion != DistortionModel::Auto).then(|| {
                format!(
                    "distortion not estimated: {reason}; kept at zero, with its prior uncertainty in the std"
                )
            }),
        ),
        None => (under_prior, under_prior, None),
    }
}

/// The degrees of freedom left for the noise estimate: 2N minus the pose, the free intrinsics
/// and, for parameters under a prior, the data's share of their information.
fn degrees_of_freedom(
    problem: &Problem<'_>,
    camera: &Camera,
    cov: Option<&crate::refine::Covariance>,
) -> f64 {
    let mut p = 6.0;
    for (i, mode) in problem.modes.0.iter().enumerate() {
        p += match *mode {
            Mode::Fixed => 0.0,
            Mode::Free => 1.0,
            Mode::Prior { sigma, .. } => match cov {
                Some(c) => (1.0 - c.intrinsics[(i, i)] / (sigma * sigma)).clamp(0.0, 1.0),
                None => 1.0,
            },
            Mode::LogPrior { sigma_log, .. } => match cov {
                // Var(ln x) ~ Var(x) / x^2 at the estimate.
                Some(c) => {
                    let x = camera.params()[i];
                    (1.0 - c.intrinsics[(i, i)] / (x * x * sigma_log * sigma_log)).clamp(0.0, 1.0)
                }
                None => 1.0,
            },
        };
    }
    problem.residuals() as f64 - p
}

/// Refines from a start and computes the covariance, estimating the pixel noise where it is not
/// given (see the module docs).
fn finish(
    (camera, pose, start): (Camera, Pose, Start),
    (modes, covariance_modes): (Modes, Modes),
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    opts: &EstimateOptions,
    mut warnings: Vec<String>,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    let views = [ViewData { object, image }];
    let initial = (camera, pose);
    let n = object.len();
    let has_prior = modes.0.iter().any(Mode::has_prior);
    let mut camera = camera;
    let mut pose = pose;
    let (mut iterations, mut converged) = (0, true);
    // The last refinement, whose normal equations give the covariance when nothing is under
    // a prior.
    let mut last: Option<crate::refine::Refined> = None;
    // Refines (unless told not to) and returns the pixel cost at the result.
    let mut run = |problem: &Problem<'_>, camera: &mut Camera, pose: &mut Pose| -> Result<f64> {
        if opts.refine {
            let r =
                refine_interruptible(problem, camera, &[*pose], opts.max_iterations, interrupt)?;
            iterations += r.iterations;
            converged = r.converged;
            if r.pixel_cost.is_finite() {
                *camera = r.camera;
                *pose = r.poses[0];
                let cost = r.pixel_cost;
                last = Some(r);
                return Ok(cost);
            }
        }
        Ok(problem
            .pixel_cost(camera, &[*pose])
            .unwrap_or(f64::INFINITY))
    };
    // Pass 1: the parameters under a prior held at their means (the paper's camera when the
    // principal point is known and there is no distortion to estimate). The broad prior on f
    // only keeps f finite: f is free here. alpha under the square-pixel prior starts at its
    // median (1) and is held there, as a free alpha would run off along eq. (11)'s degenerate
    // direction on views of a plane parallel to a camera axis.
    let mut held = Modes(modes.0.map(|m| match m {
        Mode::Prior { .. } => Mode::Fixed,
        Mode::LogPrior { .. } => Mode::Free,
        other => other,
    }));
    if modes.0[1].has_prior() {
        held.0[1] = Mode::Fixed;
    }
    let first = Problem::new(&views, held, 1.0);
    let mut cost = run(&first, &mut camera, &mut pose)?;
    fn noise(
        problem: &Problem<'_>,
        camera: &Camera,
        cost: f64,
        cov: Option<&crate::refine::Covariance>,
    ) -> Option<f64> {
        let dof = degrees_of_freedom(problem, camera, cov);
        (dof > 0.5).then(|| (cost / dof).sqrt())
    }
    // The pixel noise that weighs the data against the priors: given, or estimated.
    let mut sigma = opts.sigma.or_else(|| noise(&first, &camera, cost, None));
    let floor = 1e-6;
    if has_prior {
        // Pass 2 and on: maximum a posteriori, re-estimating the noise until it settles.
        for _ in 0..6 {
            // Without a noise estimate (no degree of freedom) the data must win: a negligible
            // pixel noise (1e-3 px) leaves the priors only what the points do not fix.
            let weight = sigma.unwrap_or(1e-3).max(floor);
            let problem = Problem::new(&views, modes, weight);
            cost = run(&problem, &mut camera, &mut pose)?;
            if opts.sigma.is_some() {
                break;
            }
            let cov = covariance(&problem, &camera, &[pose]);
            let next = noise(&problem, &camera, cost, cov.as_ref());
            let settled = match (next, sigma) {
                (Some(a), Some(b)) => (a.max(floor) / b.max(floor) - 1.0).abs() < 0.01,
                (None, None) => true,
                _ => false,
            };
            sigma = next;
            if settled {
                break;
            }
        }
    }
    // Either a valid camera or a typed error, never garbage: on correspondences that fit no
    // camera the refinement can run to alpha or f at 0 or infinity, or lose points behind the
    // camera. Then the start is returned if it is valid, else the error.
    let valid = |camera: &Camera, pose: &Pose, cost: f64| {
        let k = &camera.intrinsics;
        cost.is_finite()
            && k.f.is_normal()
            && k.f > 0.0
            && k.alpha.is_normal()
            && (1e-6..=1e6).contains(&k.alpha)
            && pose.translation.iter().all(|v| v.is_finite())
            && camera.params().iter().all(|v| v.is_finite())
    };
    if !valid(&camera, &pose, cost) {
        let (c0, p0) = initial;
        let cost0 = Problem::new(&views, modes, 1.0)
            .pixel_cost(&c0, &[p0])
            .unwrap_or(f64::INFINITY);
        if !valid(&c0, &p0, cost0) {
            return Err(Error::Degenerate(Degeneracy::NoConsistentCamera));
        }
        warnings.push(
            "the refinement ran out of valid cameras (f or alpha at 0 or infinity, or points behind the camera): the start is returned, unrefined; the correspondences may not come from one camera".into(),
        );
        (camera, pose, cost) = (c0, p0, cost0);
    }
    if opts.refine && !converged {
        warnings.push(format!(
            "the refinement did not converge in {} iterations",
            opts.max_iterations
        ));
    }
    let full = |c: &crate::refine::Covariance| {
        let mut m = Mat15::zeros();
        m.fixed_view_mut::<9, 9>(0, 0).copy_from(&c.intrinsics);
        m.fixed_view_mut::<6, 6>(9, 9).copy_from(&c.poses[0]);
        m.fixed_view_mut::<9, 6>(0, 9).copy_from(&c.cross[0]);
        m.fixed_view_mut::<6, 9>(9, 0)
            .copy_from(&c.cross[0].transpose());
        m
    };
    let covariance_matrix = match sigma {
        Some(s) => match last
            .as_ref()
            .filter(|r| {
                !has_prior && covariance_modes == modes && r.camera == camera && r.poses[0] == pose
            })
            .map(|r| r.covariance(&first).map(|c| c.scaled(s.max(floor).powi(2))))
            .unwrap_or_else(|| {
                covariance(
                    &Problem::new(&views, covariance_modes, s.max(floor)),
                    &camera,
                    &[pose],
                )
            }) {
            Some(c) => full(&c),
            None => {
                warnings.push("J^T J is singular at the solution: the parameters are not all determined; std is NaN".into());
                Mat15::from_element(f64::NAN)
            }
        },
        None => {
            let mut message = format!(
                "{n} points leave no degrees of freedom to estimate the pixel noise: std and covariance are NaN; pass sigma (pixels) to get them"
            );
            // What the priors alone imply: the covariance with a negligible pixel noise
            // (1e-3 px; smaller ones make the information matrix too ill-conditioned to invert).
            if has_prior {
                if let Some(c) = covariance(
                    &Problem::new(&views, covariance_modes, 1e-3),
                    &camera,
                    &[pose],
                ) {
                    message.push_str(&format!(
                        "; the priors alone (without pixel noise) give std(f) = {:.1} px, std(alpha) = {:.4}",
                        c.intrinsics[(0, 0)].sqrt(),
                        c.intrinsics[(1, 1)].sqrt()
                    ));
                }
            }
            warnings.push(message);
            Mat15::from_element(f64::NAN)
        }
    };
    let std_f = covariance_matrix[(0, 0)].sqrt();
    if std_f > camera.intrinsics.f {
        warnings.push(format!(
            "this view does not determine f: its std ({std_f:.0} px) exceeds f itself ({:.0} px); the plane is seen nearly head-on (fronto-parallel) or with too little perspective: tilt the target, or give f",
            camera.intrinsics.f
        ));
    }
    let std_alpha = covariance_matrix[(1, 1)].sqrt();
    if opts.alpha == AlphaModel::Free
        && std_alpha > ALPHA_UNDETERMINED_STD * camera.intrinsics.alpha
    {
        warnings.push(format!(
            "this view does not determine alpha (fy / fx): its std ({std_alpha:.3}) exceeds {:.0} % of alpha ({:.3}); too few points, too little perspective, or a plane nearly parallel to the camera's x or y axis (paper eq. 11, as in broadcast views with no roll): pass alpha=\"prior\" (square pixels) or the known alpha",
            100.0 * ALPHA_UNDETERMINED_STD,
            camera.intrinsics.alpha
        ));
    }
    if let Some((w, h)) = opts.image_size {
        if modes.is_estimated(4) {
            if let Some(r) = camera.fold_radius_in_image(w, h) {
                warnings.push(format!(
                    "the estimated distortion folds over {r:.0} px from the principal point, inside the image: it is not valid beyond the points"
                ));
            }
        }
    }
    Ok(Estimate {
        intrinsics: camera.intrinsics,
        distortion: camera.distortion,
        rotation: pose.rotation,
        translation: pose.translation,
        covariance: covariance_matrix,
        modes: covariance_modes,
        pixel_sigma: sigma.unwrap_or(f64::NAN),
        reprojection_rms: (cost / n as f64).sqrt(),
        iterations,
        converged,
        start,
        warnings,
        plane: None,
    })
}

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
        object,
        image,
        opts,
        warnings,
        interrupt,
    )
}

/// f, alpha (or f alone), R, t, and where asked the principal point and distortion, from N >= 4
/// plane points: linear start, then maximum likelihood / a posteriori (see the module docs).
pub fn estimate(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    estimate_interruptible(object, image, pp, opts, &Never)
}

/// [`estimate`], asking `interrupt` between refinement steps (`Err(Error::Interrupted)` when
/// it says stop): for very many points, where one call can take seconds.
pub fn estimate_interruptible(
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

/// Pose of a calibrated camera (intrinsics and distortion known) from N >= 4 plane points:
/// the pose from the homography of the undistorted points and its planar-ambiguity twin are
/// both refined; the one with the lower reprojection error wins.
pub fn estimate_pose(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    camera: &Camera,
    opts: &EstimateOptions,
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
                    object,
                    image,
                    opts,
                    Vec::new(),
                    &Never,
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

/// [`estimate`] for coplanar 3-D points in any frame.
pub fn estimate_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    estimate_3d_interruptible(object, image, pp, opts, &Never)
}

/// [`estimate_3d`], asking `interrupt` between refinement steps.
pub fn estimate_3d_interruptible(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    lift_3d(object, image, &pp, opts, |plane| {
        estimate_interruptible(plane, image, pp, opts, interrupt)
    })
}

/// [`estimate_pose`] for coplanar 3-D points in any frame.
pub fn estimate_pose_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    camera: &Camera,
    opts: &EstimateOptions,
) -> Result<Estimate> {
    lift_3d(
        object,
        image,
        &camera.intrinsics.principal_point(),
        opts,
        |plane| estimate_pose(plane, image, camera, opts),
    )
}
