//! # planecam
//!
//! Camera pose (R, t), focal length f and pixel aspect ratio alpha from one image of four or
//! more points on a plane, after Hu Zhan-Yi, Lei Cheng and Wu Fu-Chao, "A short note on P4P
//! problem", Acta Automatica Sinica 27(6), 2001 (the paper).
//!
//! Conventions: pixels have their origin at the centre of the top-left pixel, x right, y down;
//! the camera frame has x right, y down, z forward; X_cam = R X_world + t;
//! K = [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]], so alpha = fy / fx.
//!
//! ```
//! use nalgebra::{Vector2, Vector3, Matrix3};
//! use planecam::{solve_p4p, SolveOptions, camera::Intrinsics, interrupt::Never, rotation::rvec_to_rotation};
//!
//! let cam = Intrinsics { f: 900.0, alpha: 1.1, cx: 320.0, cy: 240.0 };
//! let r = rvec_to_rotation(&Vector3::new(0.4, -0.3, 0.1));
//! let t = Vector3::new(-0.5, 0.2, 4.0);
//! let object = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, 1.0), Vector2::new(0.0, 1.0)];
//! let image: Vec<_> = object.iter().map(|p| cam.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap()).collect();
//! let s = solve_p4p(&object, &image, Vector2::new(320.0, 240.0), &SolveOptions::default(), &Never).unwrap();
//! assert!((s.intrinsics.f - 900.0).abs() < 1e-9 * 900.0);
//! assert!((s.intrinsics.alpha - 1.1).abs() < 1e-9);
//! ```

//! The crate root only declares the modules and re-exports the main items; see each module's
//! docs for what it owns.

// `!(x > tol)` is used on purpose throughout: unlike `x <= tol` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
pub mod calibrate;
pub mod camera;
pub mod checks;
pub mod degeneracy;
pub mod error;
pub mod estimate;
pub mod experiment;
pub mod homography;
pub mod interrupt;
pub mod observations;
pub mod parallel;
pub mod plane;
pub mod refine;
pub mod rng;
pub mod robust;
pub mod rotation;
pub mod sequence;
pub mod sim;
pub mod sim_shots;
pub mod solve;
pub mod solvers;

pub use batch::{estimate_batch, solve_batch, Status};
pub use camera::{Camera, Distortion, Intrinsics};
pub use checks::{MAX_COORDINATE, MIN_SPAN};
pub use degeneracy::DEFAULT_DEGENERACY_TOL;
pub use error::{Arg, Axis, Degeneracy, Error, ErrorKind, Rejections, Result};
pub use estimate::{
    estimate, estimate_pose, AlphaModel, DistortionModel, Estimate, EstimateOptions, Start,
};
pub use homography::find_homography;
pub use observations::{Circle, Elements, Line, ObjectPoints, View};
pub use plane::{PlaneFrame, DEFAULT_PLANARITY_TOL};
pub use robust::{estimate_robust, RobustEstimate, RobustOptions};
pub use sequence::{calibrate_sequence, split_shots, Sequence, SequenceOptions};
pub use solve::{solve_p4p, Solution, SolveOptions};
