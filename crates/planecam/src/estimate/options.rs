//! The options of the single-view estimators ([`super::estimate`], [`super::estimate_pose`]):
//! the distortion model, the aspect-ratio model, the priors' defaults and the checks; and the
//! modes of the intrinsics they imply ([`modes_for`]).

use nalgebra::Vector2;

use crate::camera::Distortion;
use crate::checks::fmt_num;
use crate::error::{Arg, Error, Result};
use crate::refine::{Mode, Modes};
use crate::solve::SolveOptions;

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
/// The least spread of the points for which distortion is estimated (see
/// [`DISTORTION_MIN_POINTS`]).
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
    /// How the refinement treats alpha under this model (the engine's [`Mode`] of ln alpha).
    pub(crate) fn mode(&self) -> Mode {
        match *self {
            AlphaModel::Free => Mode::Free,
            AlphaModel::Prior { sigma_log } => Mode::LogPrior {
                median: 1.0,
                sigma_log,
            },
            AlphaModel::Fixed(_) => Mode::Fixed,
        }
    }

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

/// An invalid value of `arg`.
pub(crate) fn invalid(arg: Arg, problem: String) -> Error {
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

    /// Checks every option (each names itself in the error).
    pub(crate) fn check(&self) -> Result<()> {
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

/// The modes of the intrinsics for the options: those to estimate with, those of the
/// covariance (distortion the points do not allow estimating stays at zero but keeps its prior
/// there), and a warning when distortion was asked for and is not estimated.
pub(crate) fn modes_for(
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
    modes.0[1] = opts.alpha.mode();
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
