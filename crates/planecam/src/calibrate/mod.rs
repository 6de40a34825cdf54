//! Calibration of one camera from several views of a plane (beyond the paper).
//!
//! The views as the user gives them ([`crate::observations::View`]: 2-D plane coordinates or
//! 3-D coplanar points, one point set per view or shared) are checked and brought to plane
//! coordinates ([`views`]); then the closed-form start from all views together ([`start`]):
//!
//! 1. one homography per view ([`crate::homography`]);
//! 2. the intrinsics from all of them: the paper's eq. (10) stacked over the views when the
//!    principal point is known ([`closed_form`]), and with three or more views the image of
//!    the absolute conic with the principal point free ([`zhang`]: Zhang 2000, "A flexible new
//!    technique for camera calibration", IEEE TPAMI 22(11), eqs. 8-9 and appendix B, with
//!    zero skew);
//! 3. each view's pose from its homography (the paper's eq. 9,
//!    [`crate::solvers::planar_pose`]).
//!
//! Then the joint refinement ([`refinement`]), the outliers ([`outliers`]), the uncertainty
//! ([`uncertainty`]) and the result ([`result`]), put together by [`calibrate`]
//! ([`pipeline`]); the options are in [`options`].
//!
//! A view whose homography or pose cannot be found (collinear points, an inconsistent order)
//! does not stop the others: it is listed in [`CalibrationStart::failed`] with its error. Input
//! that is wrong (mismatched lengths, fewer than 4 points, NaN, 3-D points off their plane) is
//! an error naming the view ([`crate::error::Error::InView`]).

pub mod closed_form;
pub mod normalization;
pub mod options;
pub mod outliers;
pub mod pipeline;
pub mod refinement;
pub mod result;
pub mod start;
pub mod uncertainty;
pub mod views;
pub mod zhang;

pub use crate::observations::{ObjectPoints, View};
pub use options::{CalibrateOptions, CalibrationModel, Uncertainty};
pub use pipeline::calibrate;
pub use result::{Calibration, Mat9};
pub use start::{
    calibration_start, CalibrationStart, StartMethod, StartOptions, MIN_VIEWS_FREE_PRINCIPAL_POINT,
};
pub use uncertainty::JACKKNIFE_ONE_STEP_MIN_VIEWS;
pub use views::{prepare_views, PlaneView};
