//! The single-view estimators (beyond the paper): [`estimate`] and [`estimate_pose`].
//!
//! The estimators users call: a start from the paper's linear solver (or a
//! feasible fallback when eq. 10 has no real solution), then the refinement engine
//! ([`crate::refine`]) to the maximum-likelihood estimate under Gaussian pixel noise, or the
//! maximum a posteriori one where some intrinsics are under a prior, and its covariance.
//!
//! - [`estimate`] (plane points or coplanar 3-D points): f, alpha ([`AlphaModel`]: free as in the paper, under a
//!   square-pixel prior, or fixed so that f alone is estimated, the paper's reference [10],
//!   Abidi & Chandra 1995), R, t; and, beyond the paper's camera, the principal
//!   point under a Gaussian prior ([`EstimateOptions::principal_point_sigma`]) and lens
//!   distortion in OpenCV's model ([`EstimateOptions::distortion`]).
//! - [`estimate_pose`]: R, t of a calibrated camera (intrinsics and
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
//!
//! Files: [`options`] (the options and the modes they imply), [`start`] (the linear start and
//! the fallback search), [`fit`] (the maximum-likelihood / a-posteriori loop), [`noise`] (the
//! pixel noise and its degrees of freedom), [`covariance`], [`warnings`], [`result`], and
//! [`finish`] (the fit, covariance and warnings of a start), [`pipeline`] (the entry
//! points), [`field`] (lines, circles and points off the plane with
//! the plane points: their checks, the joint start and the per-element residuals).

pub mod covariance;
pub mod field;
pub mod finish;
pub mod fit;
pub mod noise;
pub mod options;
pub mod pipeline;
pub mod result;
pub mod start;
pub mod warnings;

pub use options::{
    check_alpha_value, default_focal_prior, principal_point_prior_sigma, AlphaModel,
    DistortionModel, EstimateOptions, ALPHA_SIGMA_RANGE, ALPHA_UNDETERMINED_STD,
    DEFAULT_ALPHA_SIGMA, DEFAULT_DISTORTION_MODEL, DEFAULT_DISTORTION_SIGMA,
    DEFAULT_PRINCIPAL_POINT_SIGMA_FRACTION, DISTORTION_MIN_POINTS, DISTORTION_MIN_SPREAD,
    FIX_ALPHA_RANGE, MAX_ITERATIONS_LIMIT, SIGMA_RANGE,
};
pub use pipeline::{estimate, estimate_pose};
pub use result::{ElementKind, ElementResidual, Estimate, Mat15, Start, PARAM_NAMES};
