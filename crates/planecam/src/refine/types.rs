//! The refinement's problem description: the modes of the intrinsics ([`Mode`], [`Modes`]),
//! the views' data ([`ViewData`]), a pose ([`Pose`]) and the [`Problem`] (its costs are in
//! [`super`], built on the normal equations of `system.rs`), with the views' other elements
//! ([`Elements`], lines, circles and points off the plane) beside their points.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::observations::Elements;

/// Names of a pose block's parameters, in covariance order.
pub const POSE_NAMES: [&str; 6] = ["rx", "ry", "rz", "tx", "ty", "tz"];

/// How one intrinsic parameter enters the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Kept at the starting value.
    Fixed,
    /// Estimated from the data alone.
    Free,
    /// Estimated under a Gaussian prior (sigma > 0, finite).
    Prior { mean: f64, sigma: f64 },
    /// Estimated under a log-normal prior: ln x is Gaussian with mean ln `median` and standard
    /// deviation `sigma_log` (for the positive f and alpha only).
    LogPrior { median: f64, sigma_log: f64 },
}

impl Mode {
    /// Whether the mode carries a prior.
    pub fn has_prior(&self) -> bool {
        matches!(self, Mode::Prior { .. } | Mode::LogPrior { .. })
    }
}

/// The mode of each intrinsic, in [`crate::camera::INTRINSIC_NAMES`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes(pub [Mode; 9]);

impl Modes {
    /// Every intrinsic fixed (pose only).
    pub const FIXED: Modes = Modes([Mode::Fixed; 9]);

    /// Whether intrinsic `index` is estimated (free or under a prior).
    pub fn is_estimated(&self, index: usize) -> bool {
        !matches!(self.0[index], Mode::Fixed)
    }
}

/// The indices of the estimated intrinsics, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Free {
    indices: [usize; 9],
    len: usize,
}

impl Free {
    pub(crate) fn of(modes: &Modes) -> Self {
        let mut indices = [0; 9];
        let mut len = 0;
        for i in 0..9 {
            if modes.is_estimated(i) {
                indices[len] = i;
                len += 1;
            }
        }
        Free { indices, len }
    }

    pub(crate) fn indices(&self) -> &[usize] {
        &self.indices[..self.len]
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }
}

/// A world-to-camera pose: X_cam = R X + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// The points of one view: plane coordinates (x, y) on z = 0 and their pixels.
#[derive(Debug, Clone, Copy)]
pub struct ViewData<'a> {
    pub object: &'a [Vector2<f64>],
    pub image: &'a [Vector2<f64>],
}

/// What to refine: the views, the modes of the intrinsics and the pixel noise that weighs the
/// data against the priors.
#[derive(Debug, Clone)]
pub struct Problem<'a> {
    pub views: &'a [ViewData<'a>],
    pub modes: Modes,
    /// Standard deviation of the pixel noise per coordinate (weights the priors; scales the
    /// covariance).
    pub pixel_sigma: f64,
    /// Converged also when a step moves the parameters by less than this fraction of their
    /// standard deviation (0: off; see [`Problem::with_std_tolerance`]).
    pub(crate) std_tolerance: f64,
    pub(crate) free: Free,
    /// Each view's lines, circles and points off the plane (empty: points only; see
    /// [`Problem::with_elements`]).
    pub(crate) elements: &'a [Elements],
}

impl<'a> Problem<'a> {
    /// A problem over `views` with the intrinsics' `modes` and the pixel noise `pixel_sigma`.
    pub fn new(views: &'a [ViewData<'a>], modes: Modes, pixel_sigma: f64) -> Self {
        Problem {
            views,
            modes,
            pixel_sigma,
            std_tolerance: 0.0,
            free: Free::of(&modes),
            elements: &[],
        }
    }

    /// The views' lines, circles and points off the plane, one [`Elements`] per view, in
    /// the cost beside their points (each curve pixel one residual: its distance to the
    /// projected curve; each point off the plane two). An empty slice: points only.
    pub fn with_elements(mut self, elements: &'a [Elements]) -> Self {
        assert!(
            elements.is_empty() || elements.len() == self.views.len(),
            "one Elements per view"
        );
        self.elements = elements;
        self
    }

    /// The views' other elements (empty if there are none).
    pub fn elements(&self) -> &'a [Elements] {
        self.elements
    }

    /// Stop also when a step moves the parameters by less than `fraction` of their standard
    /// deviation: when its Mahalanobis length under the Gauss-Newton covariance, with the pixel
    /// noise estimated from the residuals (sum of squares / degrees of freedom), is below
    /// `fraction`. Gauss-Newton converges only linearly where the residuals are not small
    /// against the curvature (weakly determined distortion terms: 25 steps on a webcam's 18
    /// views), and the last steps move the answer by a negligible part of its uncertainty. On
    /// exact data the noise estimate falls with the cost, so this never stops early there.
    pub fn with_std_tolerance(mut self, fraction: f64) -> Self {
        self.std_tolerance = fraction;
        self
    }

    /// The weight of the pixel residuals, 1 / pixel_sigma^2.
    pub(crate) fn weight(&self) -> f64 {
        1.0 / (self.pixel_sigma * self.pixel_sigma)
    }

    /// The number of estimated intrinsics.
    pub fn free_intrinsics(&self) -> usize {
        self.free.len()
    }

    /// The number of residuals: 2 per point (on the plane or off it), 1 per curve pixel.
    pub fn residuals(&self) -> usize {
        2 * self.views.iter().map(|v| v.object.len()).sum::<usize>()
            + self.elements.iter().map(|e| e.residuals()).sum::<usize>()
    }
}
