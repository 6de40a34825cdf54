//! The options of a calibration ([`super::calibrate`]): the distortion model, the reported
//! uncertainty, the outlier thresholds, and their checks; the free parameters they imply.

use nalgebra::Vector2;

use super::start::MIN_VIEWS_FREE_PRINCIPAL_POINT;
use crate::degeneracy::DEFAULT_DEGENERACY_TOL;
use crate::error::{Arg, Error, Result};
pub use crate::estimate::options::AlphaModel;
use crate::estimate::options::{check_alpha_value, ALPHA_SIGMA_RANGE};
use crate::plane::DEFAULT_PLANARITY_TOL;
use crate::refine::{Mode, Modes};

/// The distortion models (OpenCV's formulas and order); the name says which coefficients
/// are free, the others are zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationModel {
    None,
    K1,
    K1K2,
    K1K2P1P2,
    K1K2P1P2K3,
}

impl CalibrationModel {
    /// The models' names, as the Python API spells them, in the enum's order.
    pub const NAMES: [&'static str; 5] = ["none", "k1", "k1k2", "k1k2p1p2", "k1k2p1p2k3"];

    /// The model of a name of [`CalibrationModel::NAMES`].
    pub fn from_name(name: &str) -> Result<CalibrationModel> {
        Ok(match name {
            "none" => CalibrationModel::None,
            "k1" => CalibrationModel::K1,
            "k1k2" => CalibrationModel::K1K2,
            "k1k2p1p2" => CalibrationModel::K1K2P1P2,
            "k1k2p1p2k3" => CalibrationModel::K1K2P1P2K3,
            other => {
                return Err(Error::InvalidValue {
                    arg: Arg::Options,
                    problem: format!(
                        "model must be one of {}; got {other:?}",
                        CalibrationModel::NAMES.join(", ")
                    ),
                })
            }
        })
    }

    /// The name as the Python API spells it.
    pub fn name(self) -> &'static str {
        CalibrationModel::NAMES[self as usize]
    }

    /// Which of (k1, k2, p1, p2, k3) are free.
    pub fn free_distortion(self) -> [bool; 5] {
        match self {
            CalibrationModel::None => [false; 5],
            CalibrationModel::K1 => [true, false, false, false, false],
            CalibrationModel::K1K2 => [true, true, false, false, false],
            CalibrationModel::K1K2P1P2 => [true, true, true, true, false],
            CalibrationModel::K1K2P1P2K3 => [true; 5],
        }
    }
}

/// Which covariance [`super::Calibration::covariance`] (and so `std`) reports.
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
    /// The uncertainty of a name (noise, jackknife, larger).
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

    /// The name as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            Uncertainty::Noise => "noise",
            Uncertainty::Jackknife => "jackknife",
            Uncertainty::Larger => "larger",
        }
    }
}

/// Options of [`super::calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrateOptions {
    pub model: CalibrationModel,
    /// A known principal point, kept fixed.
    pub principal_point: Option<Vector2<f64>>,
    /// How alpha = fy / fx is treated: free by default (as `cv2.calibrateCamera`), fixed at a
    /// known value, or under the square-pixel prior (the closed-form start then takes
    /// alpha = 1, the prior's median).
    pub alpha: AlphaModel,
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
            model: CalibrationModel::K1K2P1P2,
            principal_point: None,
            alpha: AlphaModel::Free,
            uncertainty: Uncertainty::Larger,
            reject_outliers: false,
            outlier_threshold: 5.0,
            view_threshold: 2.5,
            max_iterations: 100,
            degeneracy_tol: DEFAULT_DEGENERACY_TOL,
            planarity_tol: DEFAULT_PLANARITY_TOL,
        }
    }
}

/// The free and fixed parameters the options imply.
pub(crate) fn modes(opts: &CalibrateOptions) -> Modes {
    let mut m = [Mode::Free; 9];
    m[1] = opts.alpha.mode();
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

/// Checks the outlier thresholds.
pub(crate) fn check(opts: &CalibrateOptions) -> Result<()> {
    match opts.alpha {
        AlphaModel::Fixed(a) => check_alpha_value("alpha", a)?,
        AlphaModel::Prior { sigma_log } => {
            let (lo, hi) = ALPHA_SIGMA_RANGE;
            if !(sigma_log >= lo && sigma_log <= hi) {
                return Err(Error::InvalidOption {
                    option: "alpha_sigma",
                    problem: format!("must be a number in [{lo:e}, {hi}]; got {sigma_log}"),
                });
            }
        }
        AlphaModel::Free => {}
    }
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

/// Views needed for the closed-form start with these options.
pub(crate) fn views_needed(opts: &CalibrateOptions) -> usize {
    if opts.principal_point.is_some() {
        1
    } else {
        MIN_VIEWS_FREE_PRINCIPAL_POINT
    }
}
