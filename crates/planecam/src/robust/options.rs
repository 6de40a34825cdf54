//! The options of the robust estimator ([`super::estimate_robust`]): its defaults and their
//! checks.

use crate::error::{Arg, Error, Result};
use crate::estimate::EstimateOptions;

use super::sampler::SAMPLE_SIZE;

/// Default inlier threshold on the reprojection error, pixels (OpenCV's default
/// `ransacReprojThreshold`; about 3 sigma for 1 px Gaussian noise).
pub const DEFAULT_THRESHOLD: f64 = 3.0;
/// Default success probability of the adaptive stopping.
pub const DEFAULT_CONFIDENCE: f64 = 0.9999;
/// Default sample limit: enough for 90 % outliers at the default confidence (which needs
/// about 92 000 samples).
pub const DEFAULT_MAX_ITERATIONS: usize = 100_000;
/// Default plausible aspect ratios alpha = fy / fx.
pub const DEFAULT_ALPHA_RANGE: (f64, f64) = (0.5, 2.0);
/// The default plausible focal lengths, in units of the RMS distance of the image points from
/// the principal point: from a 170 degree to a 1.1 degree field of view over that radius.
pub const DEFAULT_F_RANGE_RADII: (f64, f64) = (0.1, 100.0);
/// Default least number of inliers of a model (at most the number of points).
pub const DEFAULT_MIN_INLIERS: usize = 8;
/// PROSAC's own stopping rule applies once the samples are drawn from at least this many
/// best-ranked points (or all): a handful of top-ranked points agreeing with a model is no
/// evidence against a wrong ranking (a stand-in for the paper's non-randomness test).
pub const PROSAC_MIN_SET: usize = 50;
/// At most this many final estimates with re-selected inliers.
pub const FINAL_ROUNDS: usize = 3;
/// The inliers are re-selected with the final estimate and it is repeated only when more
/// than 1 / FINAL_CHANGE_DIVISOR of them change: a few points at the threshold move the
/// maximum-likelihood estimate by far less than its standard deviation, and each round costs
/// a full estimate.
pub const FINAL_CHANGE_DIVISOR: usize = 100;

/// Options of [`super::estimate_robust`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    /// Inlier threshold on the reprojection error, pixels (> 0).
    pub threshold: f64,
    /// Success probability of the adaptive stopping, in (0, 1).
    pub confidence: f64,
    /// The largest number of samples drawn (>= 1).
    pub max_iterations: usize,
    /// The seed of the sampler.
    pub seed: u64,
    /// Plausible focal lengths [lo, hi] in pixels; `None`: [`DEFAULT_F_RANGE_RADII`] times the
    /// RMS distance of the image points from the principal point.
    pub f_range: Option<(f64, f64)>,
    /// Plausible aspect ratios (ignored unless `estimate.alpha` is free).
    pub alpha_range: (f64, f64),
    /// The least number of inliers a model must have (capped at the number of points).
    pub min_inliers: usize,
    /// Local optimization of each so-far-the-best hypothesis.
    pub local_optimization: bool,
    /// Options of the final maximum-likelihood estimate (alpha, sigma, iterations,
    /// tolerances); a fixed alpha, or alpha under the square-pixel prior (alpha = 1), applies
    /// to the samples too.
    pub estimate: EstimateOptions,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            threshold: DEFAULT_THRESHOLD,
            confidence: DEFAULT_CONFIDENCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            seed: 0,
            f_range: None,
            alpha_range: DEFAULT_ALPHA_RANGE,
            min_inliers: DEFAULT_MIN_INLIERS,
            local_optimization: true,
            estimate: EstimateOptions::default(),
        }
    }
}

/// Refuses NaN and infinite scores.
fn check_finite_scores(scores: &[f64]) -> Result<()> {
    match scores.iter().position(|s| !s.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            arg: Arg::Scores,
            index,
            what: if scores[index].is_nan() {
                "NaN"
            } else {
                "infinite"
            },
        }),
    }
}

/// An invalid value of `arg`.
fn invalid(arg: Arg, problem: String) -> Error {
    Error::InvalidValue { arg, problem }
}

/// A range 0 < lo <= hi of finite numbers.
fn check_range(arg: Arg, (lo, hi): (f64, f64)) -> Result<()> {
    if lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi {
        Ok(())
    } else {
        Err(invalid(
            arg,
            format!("must be two finite numbers 0 < lo <= hi; got ({lo}, {hi})"),
        ))
    }
}

impl RobustOptions {
    /// Checks every option, and `scores` (one finite score per point of `n`) if given.
    pub(crate) fn check(&self, n: usize, scores: Option<&[f64]>) -> Result<()> {
        let t = self.threshold;
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                Arg::Threshold,
                format!("must be a positive finite number of pixels; got {t}"),
            ));
        }
        let c = self.confidence;
        if !(c > 0.0 && c < 1.0) {
            return Err(invalid(
                Arg::Confidence,
                format!("must be a probability strictly between 0 and 1; got {c}"),
            ));
        }
        if self.max_iterations == 0 {
            return Err(invalid(Arg::MaxIterations, "must be at least 1".into()));
        }
        if self.min_inliers < SAMPLE_SIZE {
            return Err(invalid(
                Arg::MinInliers,
                format!("must be at least 4; got {}", self.min_inliers),
            ));
        }
        if let Some(r) = self.f_range {
            check_range(Arg::FRange, r)?;
        }
        check_range(Arg::AlphaRange, self.alpha_range)?;
        if let Some(s) = scores {
            if s.len() != n {
                return Err(invalid(
                    Arg::Scores,
                    format!("must have one score per point ({n}); got {}", s.len()),
                ));
            }
            check_finite_scores(s)?;
        }
        Ok(())
    }
}
