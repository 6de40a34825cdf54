//! The options of [`super::calibrate_sequence`] and [`super::split_shots`]: the centre model,
//! the smoothness priors between consecutive frames, the priors of the shared intrinsics (the
//! defaults of [`crate::estimate`]) and the thresholds that flag frames and split shots.

use crate::checks::fmt_num;
use crate::error::{Error, Result};
use crate::estimate::{
    AlphaModel, DEFAULT_ALPHA_SIGMA, DEFAULT_DISTORTION_SIGMA,
    DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION,
};

/// The squared Mahalanobis distance (3 degrees of freedom) beyond which a frame's own camera
/// centre does not fit the shared one (or the shot's): 25, a 5-sigma radius (chi^2 with 3
/// degrees of freedom exceeds it with probability 1.5e-5).
pub const DEFAULT_CENTRE_GATE: f64 = 25.0;

/// The factor on the pixel noise beyond which a frame's RMS error after the joint fit flags
/// it (its residuals do not fit the shared centre): 3.
pub const DEFAULT_RESIDUAL_GATE: f64 = 3.0;

/// How many consecutive frames must disagree with the current shot's centre (and agree among
/// themselves) before [`super::split_shots`] starts a new shot: 3 (a single frame that
/// disagrees is an outlier of its shot, not a cut).
pub const DEFAULT_MIN_SHOT_FRAMES: usize = 3;

/// Where the camera centre lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CentreModel {
    /// One centre for every frame (a camera on a tripod).
    Shared,
}

impl CentreModel {
    /// The model's name, as the Python API spells it.
    pub fn name(&self) -> &'static str {
        match self {
            CentreModel::Shared => "shared",
        }
    }

    /// The model of a name: only "shared" (per-frame centres are independent frames:
    /// [`crate::estimate`] per frame, or `estimate_batch`).
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "shared" => Ok(CentreModel::Shared),
            other => Err(Error::InvalidOption {
                option: "center",
                problem: format!(
                    "must be \"shared\" (frames with their own centres are independent: solve them with estimate or estimate_batch); got {other:?}"
                ),
            }),
        }
    }
}

/// Gaussian random-walk priors between consecutive frames (off by default).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Smoothness {
    /// Standard deviation of ln(f_{i+1} / f_i) per frame (dimensionless: 0.01 allows a 1 %
    /// zoom change per frame); `None`: no prior on the zoom.
    pub log_f: Option<f64>,
    /// Standard deviation of each component of the rotation vector of R_{i+1} R_i^T per frame,
    /// in degrees (so the angle between consecutive frames is about this times sqrt(3));
    /// `None`: no prior on the rotation.
    pub rotation_deg: Option<f64>,
}

impl Smoothness {
    /// Whether any prior is on.
    pub fn is_on(&self) -> bool {
        self.log_f.is_some() || self.rotation_deg.is_some()
    }
}

/// Options of [`super::calibrate_sequence`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequenceOptions {
    pub centre: CentreModel,
    pub smoothness: Smoothness,
    /// The aspect ratio: under the square-pixel prior by default, as [`crate::estimate`] for
    /// a photo of an unknown camera.
    pub alpha: AlphaModel,
    /// Standard deviation (px, per axis) of the principal point's Gaussian prior around the
    /// image centre ([`DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION`] of the diagonal by default; 0:
    /// known, at the image centre).
    pub principal_point_sigma: Option<f64>,
    /// Whether k1 is estimated (shared, under its zero-mean prior of std
    /// [`DEFAULT_DISTORTION_SIGMA`]`[0]`): the default; otherwise the pinhole.
    pub distortion: bool,
    /// Known pixel noise (px per coordinate); `None`: estimated from all residuals.
    pub sigma: Option<f64>,
    /// Iteration limit of the joint refinement.
    pub max_iterations: usize,
    /// See [`DEFAULT_CENTRE_GATE`].
    pub centre_gate: f64,
    /// See [`DEFAULT_RESIDUAL_GATE`].
    pub residual_gate: f64,
    /// The threads the frames' work runs on ([`crate::parallel::Workers`]: 0 all cores, the
    /// default; 1 the calling thread). The result does not depend on it.
    pub threads: usize,
}

impl Default for SequenceOptions {
    fn default() -> Self {
        SequenceOptions {
            centre: CentreModel::Shared,
            smoothness: Smoothness::default(),
            alpha: AlphaModel::Prior {
                sigma_log: DEFAULT_ALPHA_SIGMA,
            },
            principal_point_sigma: None,
            distortion: true,
            sigma: None,
            max_iterations: 100,
            centre_gate: DEFAULT_CENTRE_GATE,
            residual_gate: DEFAULT_RESIDUAL_GATE,
            threads: 0,
        }
    }
}

/// The default prior sigmas of the distortion, as [`crate::estimate`]'s.
pub(crate) const K1_SIGMA: f64 = DEFAULT_DISTORTION_SIGMA[0];

impl SequenceOptions {
    /// The principal point's prior sigma for an image of `size`.
    pub(crate) fn pp_sigma(&self, (w, h): (f64, f64)) -> f64 {
        self.principal_point_sigma
            .unwrap_or(DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION * w.hypot(h))
    }

    /// Checks every option (each names itself).
    pub(crate) fn check(&self) -> Result<()> {
        let positive = |option: &'static str, v: Option<f64>, unit: &str| -> Result<()> {
            match v {
                Some(x) if !(x.is_finite() && x > 0.0) => Err(Error::InvalidOption {
                    option,
                    problem: format!(
                        "must be a positive finite number ({unit}); got {}",
                        fmt_num(x)
                    ),
                }),
                _ => Ok(()),
            }
        };
        positive(
            "smoothness[\"log_f\"]",
            self.smoothness.log_f,
            "std of ln(f_{i+1} / f_i)",
        )?;
        positive(
            "smoothness[\"rotation\"]",
            self.smoothness.rotation_deg,
            "degrees per frame",
        )?;
        positive("sigma", self.sigma, "pixels")?;
        if let Some(s) = self.principal_point_sigma {
            if !(s.is_finite() && s >= 0.0) {
                return Err(Error::InvalidOption {
                    option: "principal_point_sigma",
                    problem: format!("must be a finite number >= 0 (pixels); got {}", fmt_num(s)),
                });
            }
        }
        if let AlphaModel::Prior { sigma_log } = self.alpha {
            positive("alpha_sigma", Some(sigma_log), "the std of ln alpha")?;
        }
        if let AlphaModel::Fixed(a) = self.alpha {
            crate::estimate::check_alpha_value("alpha", a)?;
        }
        if self.max_iterations == 0 || self.max_iterations > crate::estimate::MAX_ITERATIONS_LIMIT {
            return Err(Error::InvalidOption {
                option: "max_iterations",
                problem: format!(
                    "must be in 1 to {}; got {}",
                    crate::estimate::MAX_ITERATIONS_LIMIT,
                    self.max_iterations
                ),
            });
        }
        positive(
            "centre_gate",
            Some(self.centre_gate),
            "a squared Mahalanobis distance",
        )?;
        positive(
            "residual_gate",
            Some(self.residual_gate),
            "a factor on the pixel noise",
        )?;
        Ok(())
    }
}
