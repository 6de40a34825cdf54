//! Minimal and closed-form solvers, one per file (as PoseLib's `solvers/`):
//!
//! - [`planar_p4pfa`]: the paper's solver, f, alpha, R and t from a plane's homography
//!   (eqs. 8-11);
//! - [`eq10`]: the linear system of eq. (10) and its fixed-alpha solve, shared by the solvers,
//!   the conditioning of eq. (11) and the multi-view closed form;
//! - [`planar_pose`]: R and t from a homography with known intrinsics (eq. 9), and the planar
//!   two-fold ambiguity;
//! - [`dlt_lines`]: the homography from points and lines together (a normalised DLT).

pub mod dlt_lines;
pub mod eq10;
pub mod homography_4pt;
pub mod planar_p4pfa;
pub mod planar_pose;

pub use planar_p4pfa::{solve_from_homography, PlanarP4pfa};
