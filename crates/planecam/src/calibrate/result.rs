//! The result of a calibration ([`Calibration`]).

use nalgebra::{SMatrix, Vector2};

use super::options::{CalibrationModel, Uncertainty};
use super::start::CalibrationStart;
use crate::camera::Camera;
use crate::error::Error;
use crate::refine::Pose;

/// A covariance of the nine intrinsics ([`crate::camera::INTRINSIC_NAMES`] order).
pub type Mat9 = SMatrix<f64, 9, 9>;

/// The result of [`super::calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub camera: Camera,
    pub model: CalibrationModel,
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
    /// The reported covariance of the intrinsics ([`crate::camera::INTRINSIC_NAMES`] order; zero for fixed).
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
    pub start: CalibrationStart,
    pub iterations: usize,
    pub converged: bool,
    pub warnings: Vec<String>,
}

impl Calibration {
    /// The standard deviations of the intrinsics (the reported covariance's diagonal).
    pub fn std(&self) -> [f64; 9] {
        std::array::from_fn(|i| self.covariance[(i, i)].max(0.0).sqrt())
    }
}
