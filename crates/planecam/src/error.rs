//! The one error type of the crate.
//!
//! Every failure carries the data a caller needs to act on it: which argument, which point, which
//! camera axis. The Python bindings map [`Error::kind`] onto the exception classes
//! `InvalidInputError`, `DegenerateError` and `NoRealSolutionError` (all subclasses of
//! `PlanecamError(ValueError)`), and use the `Display` text as the message.

use std::fmt;

/// Which user-facing argument an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arg {
    ObjectPoints,
    ImagePoints,
    PrincipalPoint,
    ImageSize,
    CameraMatrix,
    Options,
    /// The experiment's number of trials per noise level ([`crate::experiment`]).
    Trials,
    /// The index of one simulated trial.
    Trial,
    /// The number of points per simulated view ([`crate::sim::PaperSceneSpec`]).
    Points,
    /// The seed of a simulation.
    Seed,
    /// The noise model of a simulation (`uniform` or `gaussian`).
    Noise,
    /// The noise levels (amplitudes or sigmas, pixels) of a simulation.
    NoiseLevels,
    /// The estimation method of the experiment ([`crate::experiment::Method`]).
    Method,
    /// The views of a multi-view calibration ([`crate::calibrate`]).
    Views,
    /// The lens distortion model or coefficients to estimate with.
    Distortion,
    /// Known distortion coefficients (k1, k2, p1, p2, k3) of a calibrated camera.
    Dist,
    /// The prior's standard deviation of the principal point, pixels.
    PrincipalPointSigma,
    /// The prior's standard deviations of the estimated distortion coefficients.
    DistortionSigma,
    /// A world-to-camera rotation matrix.
    Rotation,
    /// A world-to-camera translation.
    Translation,
    /// The inlier threshold of the robust estimator, pixels ([`crate::robust`]).
    Threshold,
    /// The success probability of the robust estimator's stopping rule.
    Confidence,
    /// The sample limit of the robust estimator.
    MaxIterations,
    /// The least number of inliers of a robust model.
    MinInliers,
    /// The per-point quality scores (PROSAC ordering).
    Scores,
    /// The plausible focal lengths of the robust estimator.
    FRange,
    /// The plausible aspect ratios of the robust estimator.
    AlphaRange,
    /// Lines observed on the plane (or off it), each a segment and pixels along its image.
    Lines,
    /// Circles (or arcs) on the plane, each a centre, a radius and pixels along its image.
    Circles,
    /// Points off the plane (3-D, in the plane's frame) and their pixels.
    OffPlane,
    /// The frames of a sequence ([`crate::sequence`]) or of a batch
    /// ([`crate::batch::estimate_batch`]), each one view's observations.
    Frames,
}

impl Arg {
    /// The argument's name as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            Arg::ObjectPoints => "object_points",
            Arg::ImagePoints => "image_points",
            Arg::PrincipalPoint => "principal_point",
            Arg::ImageSize => "image_size",
            Arg::CameraMatrix => "K",
            Arg::Options => "options",
            Arg::Trials => "trials",
            Arg::Trial => "trial",
            Arg::Points => "points",
            Arg::Seed => "seed",
            Arg::Noise => "noise",
            Arg::NoiseLevels => "noise_levels",
            Arg::Method => "method",
            Arg::Views => "views",
            Arg::Distortion => "distortion",
            Arg::Dist => "dist",
            Arg::PrincipalPointSigma => "principal_point_sigma",
            Arg::DistortionSigma => "distortion_sigma",
            Arg::Rotation => "R",
            Arg::Translation => "t",
            Arg::Threshold => "threshold",
            Arg::Confidence => "confidence",
            Arg::MaxIterations => "max_iterations",
            Arg::MinInliers => "min_inliers",
            Arg::Scores => "scores",
            Arg::FRange => "f_range",
            Arg::AlphaRange => "alpha_range",
            Arg::Lines => "lines",
            Arg::Circles => "circles",
            Arg::OffPlane => "off_plane",
            Arg::Frames => "frames",
        }
    }
}

impl fmt::Display for Arg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A camera axis, in the camera frame (x right, y down, z forward).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        })
    }
}

/// Why a configuration does not determine a unique solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Degeneracy {
    /// Two points of one argument coincide (to a relative 1e-12 of the point spread).
    RepeatedPoints {
        arg: Arg,
        first: usize,
        second: usize,
    },
    /// With exactly four points, three of them lie on one line: H is not unique
    /// (paper, section 4).
    CollinearTriple { arg: Arg, indices: [usize; 3] },
    /// All points lie on one line (or too few are in general position to fix H).
    AllCollinear { arg: Arg },
    /// The object points are in general position but their images lie on a line: the object
    /// plane passes through the optical centre (paper, section 4).
    PlaneThroughCentre,
    /// The object plane is parallel to one camera axis: the determinant of eq. (11) vanishes
    /// (paper, appendix, eqs. A8-A9: r13 = 0, r23 = 0 or r33 = 0).
    ParallelToAxis { axis: Axis, conditioning: f64 },
    /// The object plane is parallel to the image plane (to both the x and y camera axes).
    FrontoParallel { conditioning: f64 },
    /// With the sign that makes most points lie in front of the camera, some do not: the
    /// correspondences cannot come from one pinhole camera.
    PointsBehindCamera { count: usize },
    /// No camera with positive, finite f and alpha puts every point in front and fits the
    /// correspondences: the refinement ran out of valid cameras.
    NoConsistentCamera,
    /// Several views together do not fix the intrinsics (all planes seen with the same
    /// orientation, or tilted about one camera axis only): the stacked linear system of
    /// [`crate::calibrate`] is singular to `conditioning`.
    DependentViews { conditioning: f64 },
    /// Points and lines together (at least four) that do not fix a homography: all lines
    /// through one point (or parallel), all points on one line with the lines through one of
    /// them, exactly two points with two lines (a homology keeps them all), and the like
    /// ([`crate::solvers::dlt_lines`]).
    ElementsNotInGeneralPosition { points: usize, lines: usize },
}

impl Degeneracy {
    /// A short machine-readable name, used as `DegenerateError.reason` in Python.
    pub fn reason(&self) -> &'static str {
        match self {
            Degeneracy::RepeatedPoints { .. } => "repeated_points",
            Degeneracy::CollinearTriple { .. } => "collinear_points",
            Degeneracy::AllCollinear { .. } => "collinear_points",
            Degeneracy::PlaneThroughCentre => "plane_through_centre",
            Degeneracy::ParallelToAxis { axis: Axis::X, .. } => "parallel_to_x_axis",
            Degeneracy::ParallelToAxis { axis: Axis::Y, .. } => "parallel_to_y_axis",
            Degeneracy::ParallelToAxis { axis: Axis::Z, .. } => "parallel_to_z_axis",
            Degeneracy::FrontoParallel { .. } => "fronto_parallel",
            Degeneracy::PointsBehindCamera { .. } => "points_behind_camera",
            Degeneracy::NoConsistentCamera => "no_consistent_camera",
            Degeneracy::DependentViews { .. } => "dependent_views",
            Degeneracy::ElementsNotInGeneralPosition { .. } => "elements_not_in_general_position",
        }
    }

    /// The camera axes the object plane is parallel to, if that is the problem.
    pub fn axes(&self) -> &'static [Axis] {
        match self {
            Degeneracy::ParallelToAxis { axis: Axis::X, .. } => &[Axis::X],
            Degeneracy::ParallelToAxis { axis: Axis::Y, .. } => &[Axis::Y],
            Degeneracy::ParallelToAxis { axis: Axis::Z, .. } => &[Axis::Z],
            Degeneracy::FrontoParallel { .. } => &[Axis::X, Axis::Y],
            _ => &[],
        }
    }
}

impl fmt::Display for Degeneracy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Degeneracy::RepeatedPoints { arg, first, second } => write!(
                f,
                "{arg}[{first}] and {arg}[{second}] are the same point: \
                 remove the duplicate or fix the correspondence"
            ),
            Degeneracy::CollinearTriple {
                arg,
                indices: [a, b, c],
            } => write!(
                f,
                "{arg}[{a}], {arg}[{b}] and {arg}[{c}] are collinear: with four points no three \
                 may lie on a line; use four points in general position or add more points"
            ),
            Degeneracy::AllCollinear { arg } => write!(
                f,
                "{arg} are (nearly) collinear: at least four points in general position \
                 (no three on a line) are needed"
            ),
            Degeneracy::PlaneThroughCentre => write!(
                f,
                "image_points are collinear while object_points are not: the object plane \
                 passes through the camera centre; view the plane from off its edge"
            ),
            Degeneracy::ParallelToAxis { axis, conditioning } => write!(
                f,
                "the object plane is parallel to the camera {axis} axis (paper eq. 11; \
                 conditioning {conditioning:.2e}): f and alpha are not both determined; \
                 tilt the target about another axis, or assume square pixels: \
                 estimate(..., alpha=\"prior\") (or alpha=1.0, or the known alpha) \
                 solves for f alone"
            ),
            Degeneracy::FrontoParallel { conditioning } => write!(
                f,
                "the object plane is parallel to the image plane (fronto-parallel; paper eq. 11; \
                 conditioning {conditioning:.2e}): f and alpha are not determined; \
                 tilt the target, or give the intrinsics and use estimate_pose"
            ),
            Degeneracy::PointsBehindCamera { count } => write!(
                f,
                "{count} point(s) would lie behind the camera whichever sign is chosen: the \
                 correspondences are inconsistent (check that object_points and image_points \
                 are in the same order)"
            ),
            Degeneracy::NoConsistentCamera => write!(
                f,
                "the correspondences fit no camera: no positive, finite f and alpha put every \
                 point in front of the camera (check that object_points and image_points \
                 correspond, are in the same order and use consistent units)"
            ),
            Degeneracy::DependentViews { conditioning } => write!(
                f,
                "the views do not determine the intrinsics together (conditioning \
                 {conditioning:.2e}): the board is seen with (nearly) the same orientation in \
                 every view, or tilted about one camera axis only; add views with the board \
                 tilted about different axes, or fix the principal point or alpha"
            ),
            Degeneracy::ElementsNotInGeneralPosition { points, lines } => write!(
                f,
                "the {points} point(s) and {lines} line(s) on the plane do not fix a homography: \
                 they are not in general position (lines through one common point or all \
                 parallel, points on one line, exactly two points with two lines, ...); add a \
                 line or point that breaks the pattern"
            ),
        }
    }
}

/// The three families of failure, mirrored by the Python exception classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    InvalidInput,
    Degenerate,
    NoRealSolution,
    /// The caller asked the computation to stop ([`crate::interrupt`]).
    Interrupted,
}

/// Everything that can go wrong in planecam.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An array argument has the wrong shape (raised by front ends that take arrays).
    #[error("{arg} must be {expected}; got shape {got}")]
    Shape {
        arg: Arg,
        expected: &'static str,
        got: String,
    },
    /// Too few correspondences.
    #[error("{arg} has {got} point(s); at least 4 are needed")]
    TooFewPoints { arg: Arg, got: usize },
    /// Object and image points differ in number.
    #[error(
        "object_points has {object} points but image_points has {image}: \
         give one image point per object point"
    )]
    LengthMismatch { object: usize, image: usize },
    /// A coordinate is NaN or infinite.
    #[error("{arg}[{index}] is {what}")]
    NonFinite {
        arg: Arg,
        index: usize,
        what: &'static str,
    },
    /// One point of an array argument cannot be used (beyond the distortion's fold, behind the
    /// camera, ...).
    #[error("{arg}[{index}] {problem}")]
    InvalidPoint {
        arg: Arg,
        index: usize,
        problem: String,
    },
    /// A scalar or pair argument is invalid (non-finite principal point, non-positive size, ...).
    #[error("{arg} {problem}")]
    InvalidValue { arg: Arg, problem: String },
    /// An option (a keyword argument such as `degeneracy_tol` or `max_iterations`) is out of
    /// its range; `option` is its name as the Python API spells it.
    #[error("{option} {problem}")]
    InvalidOption {
        option: &'static str,
        problem: String,
    },
    /// A coordinate is finite but beyond what the solver represents ([`crate::MAX_COORDINATE`]),
    /// or the points span less than [`crate::MIN_SPAN`].
    #[error("{arg} {problem}")]
    OutOfRange { arg: Arg, problem: String },
    /// 3-D object points that do not lie on one plane.
    #[error(
        "object_points are not coplanar: point {index} is {distance:.3e} from the best-fit plane, \
         {relative:.2e} of the points' spread (planarity_tol = {tol:.1e}); \
         pass (N, 2) plane coordinates, or raise planarity_tol if the points are measured with error"
    )]
    NotCoplanar {
        index: usize,
        distance: f64,
        relative: f64,
        tol: f64,
    },
    /// The configuration does not determine a unique solution.
    #[error("{0}")]
    Degenerate(Degeneracy),
    /// The 2x2 system of eq. (10) has a solution with u <= 0 or w <= 0: no real f or alpha.
    #[error(
        "the linear system (paper eq. 10) has no real solution: u = 1/f^2 = {u:.3e}, \
         w = 1/(alpha f)^2 = {w:.3e} (both must be > 0); this happens with noisy points; \
         use more points, check the principal point, or fix alpha"
    )]
    NoRealSolution { u: f64, w: f64 },
    /// The computation was stopped by its [`crate::interrupt::Interrupt`] (Ctrl-C in Python).
    #[error("interrupted")]
    Interrupted,
    /// The robust estimator found no camera supported by enough points or field elements
    /// ([`crate::robust`]; `points` counts the elements of a field).
    #[error(
        "no model found: {iterations} samples of the {points} points (with lines or circles: \
         elements) gave no camera with at least {min_inliers} inliers within {threshold} px (best: {best_inliers}); samples \
         refused or scored: {rejections}; the correspondences may be all outliers: check them, \
         or raise threshold, max_iterations or the f_range / alpha_range"
    )]
    NoModelFound {
        points: usize,
        iterations: usize,
        best_inliers: usize,
        min_inliers: usize,
        threshold: f64,
        rejections: Rejections,
    },
    /// Too few usable views for a multi-view calibration ([`crate::calibrate`]).
    #[error("{got} usable view(s); at least {needed} are needed {why}")]
    TooFewViews {
        got: usize,
        needed: usize,
        why: String,
    },
    /// Too few points and lines on the plane for the homography of the start
    /// ([`crate::solvers::dlt_lines`]): each gives two equations, and H has eight unknowns.
    #[error(
        "{points} point(s) and {lines} line(s) on the plane: the start needs at least {needed} \
         points or lines on the plane in general position (no three lines through one point, \
         no three points on a line); add {missing} more (circles and points off the plane enter \
         the refinement only)", missing = needed.saturating_sub(points + lines)
    )]
    TooFewElements {
        points: usize,
        lines: usize,
        needed: usize,
    },
    /// One element (a line, a circle, a point off the plane) cannot be used: `arg` and `index`
    /// name it.
    #[error("{arg}[{index}]: {problem}")]
    InvalidElement {
        arg: Arg,
        index: usize,
        problem: String,
    },
    /// An error in one view of a multi-view calibration: its index and the error.
    #[error("views[{view}]: {error}")]
    InView { view: usize, error: Box<Error> },
    /// An error in one frame of a sequence ([`crate::sequence`]): its index and the error.
    #[error("frames[{frame}]: {error}")]
    InFrame { frame: usize, error: Box<Error> },
}

impl Error {
    /// Which exception family this error belongs to.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::InView { error, .. } | Error::InFrame { error, .. } => error.kind(),
            Error::Degenerate(_) => ErrorKind::Degenerate,
            Error::NoRealSolution { .. } => ErrorKind::NoRealSolution,
            Error::Interrupted => ErrorKind::Interrupted,
            _ => ErrorKind::InvalidInput,
        }
    }
}

impl Error {
    /// The error itself, or for [`Error::InView`] the error inside it (the data of the
    /// exception; the message stays the outer one, which names the view).
    pub fn innermost(&self) -> &Error {
        match self {
            Error::InView { error, .. } | Error::InFrame { error, .. } => error.innermost(),
            other => other,
        }
    }

    /// Tags an error with the frame of a sequence it happened in.
    pub fn in_frame(self, frame: usize) -> Error {
        Error::InFrame {
            frame,
            error: Box::new(self),
        }
    }

    /// Tags an error with the view it happened in.
    pub fn in_view(self, view: usize) -> Error {
        Error::InView {
            view,
            error: Box::new(self),
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// How many samples were refused, by cause, and how many were scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rejections {
    /// A triangle of the sample too thin, in the plane or the image.
    pub collinear: usize,
    /// No camera sees the four points in front (orientation test, or the sign of eq. 9).
    pub behind_camera: usize,
    /// The eq. (11) conditioning below `degeneracy_tol` (or no homography).
    pub degenerate: usize,
    /// Eq. (10) without a real solution.
    pub no_real_solution: usize,
    /// f outside the plausible range.
    pub f_range: usize,
    /// alpha outside the plausible range.
    pub alpha_range: usize,
    /// Hypotheses that passed every test and were scored.
    pub scored: usize,
}

impl Rejections {
    /// (name, count) pairs, the names as the Python API spells them.
    pub fn named(&self) -> [(&'static str, usize); 7] {
        [
            ("collinear", self.collinear),
            ("behind_camera", self.behind_camera),
            ("degenerate", self.degenerate),
            ("no_real_solution", self.no_real_solution),
            ("f_range", self.f_range),
            ("alpha_range", self.alpha_range),
            ("scored", self.scored),
        ]
    }
}

impl fmt::Display for Rejections {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .named()
            .iter()
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        f.write_str(&parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_reasons_and_messages() {
        let d = Degeneracy::ParallelToAxis {
            axis: Axis::Y,
            conditioning: 1e-9,
        };
        assert_eq!(d.reason(), "parallel_to_y_axis");
        assert_eq!(d.axes(), &[Axis::Y]);
        assert!(d.to_string().contains("camera y axis"));
        assert_eq!(Error::Degenerate(d).kind(), ErrorKind::Degenerate);
        assert_eq!(
            Error::NoRealSolution { u: -1.0, w: 1.0 }.kind(),
            ErrorKind::NoRealSolution
        );
        let e = Error::NonFinite {
            arg: Arg::ImagePoints,
            index: 2,
            what: "NaN",
        };
        assert_eq!(e.kind(), ErrorKind::InvalidInput);
        assert_eq!(e.to_string(), "image_points[2] is NaN");
        assert_eq!(Arg::CameraMatrix.name(), "K");
        assert_eq!(Degeneracy::PlaneThroughCentre.axes(), &[] as &[Axis]);
    }
}
