//! The result of the robust estimator ([`super::estimate_robust`]).

use crate::error::Rejections;
use crate::estimate::Estimate;

/// The result of [`super::estimate_robust`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustEstimate {
    /// The maximum-likelihood estimate on the inliers (its reprojection error and covariance
    /// are over the inliers).
    pub estimate: Estimate,
    /// Per input point (of a field: per plane point): the points the final estimate used
    /// (within the threshold of the local-optimized model, or of the previous estimate when
    /// more than 1 % changed).
    pub inliers: Vec<bool>,
    /// Per line of a field (empty without): the lines the final estimate used (their RMS
    /// distance to the projected line within the threshold).
    pub inlier_lines: Vec<bool>,
    /// Per circle of a field (empty without), as the lines.
    pub inlier_circles: Vec<bool>,
    /// Per point off the plane of a field (empty without), as the points.
    pub inlier_off_plane: Vec<bool>,
    /// The number of inliers (of a field: inlier elements of every kind).
    pub n_inliers: usize,
    /// Samples drawn (named `iterations` before; the Python binding keeps that name as a
    /// deprecated alias).
    pub samples: usize,
    /// Samples refused by cause, and scored.
    pub rejections: Rejections,
    /// Local optimizations run.
    pub local_optimizations: usize,
    /// The focal range used for the plausibility test, pixels.
    pub f_range: (f64, f64),
}
