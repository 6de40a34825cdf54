//! The result of the single-view estimators ([`Estimate`]), how the refinement was started
//! ([`Start`]), and the change of object frame of a result.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::camera::{Camera, Distortion, Intrinsics};
use crate::plane::PlaneFrame;
use crate::refine::Modes;

/// Names of the estimate's parameters, in covariance order: the nine intrinsics of
/// [`crate::camera::INTRINSIC_NAMES`], then the pose (rx, ry, rz, tx, ty, tz).
pub const PARAM_NAMES: [&str; 15] = [
    "f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "rx", "ry", "rz", "tx", "ty", "tz",
];

/// The covariance of the 15 parameters of [`PARAM_NAMES`].
pub type Mat15 = SMatrix<f64, 15, 15>;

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
    /// The start's name as the Python API spells it.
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
    /// RMS reprojection error, px (with lines and circles: over the points and the curve
    /// pixels, a curve pixel's error its distance to the projected curve).
    pub reprojection_rms: f64,
    /// Accepted refinement steps.
    pub iterations: usize,
    /// Whether the refinement met its convergence test (true when not refining).
    pub converged: bool,
    pub start: Start,
    pub warnings: Vec<String>,
    /// For 3-D input: the fitted plane frame.
    pub plane: Option<PlaneFrame>,
    /// With lines, circles or points off the plane ([`crate::ObjectPoints::Field`]): the
    /// residuals of each element at the solution (empty otherwise).
    pub element_residuals: Vec<ElementResidual>,
}

/// What kind of element an [`ElementResidual`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// The plane points, together.
    Points,
    /// One line.
    Line,
    /// One circle or arc.
    Circle,
    /// The points off the plane, together.
    OffPlane,
}

impl ElementKind {
    /// The name as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Points => "points",
            ElementKind::Line => "line",
            ElementKind::Circle => "circle",
            ElementKind::OffPlane => "off_plane",
        }
    }
}

/// The residuals of one element at the solution: for points the RMS of their pixel errors
/// (the distance between pixel and projection), for a line or circle the RMS of its pixels'
/// distances to the projected curve, px; `count` points or pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementResidual {
    pub kind: ElementKind,
    /// The element's index in its list (0 for the points).
    pub index: usize,
    pub rms: f64,
    pub count: usize,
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
    pub(crate) fn change_frame(&mut self, axes: &Matrix3<f64>, offset: &Vector3<f64>) {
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
