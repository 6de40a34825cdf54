//! Minimal solvers, one per file (as PoseLib's `solvers/`).

pub mod planar_p4pfa;

pub use planar_p4pfa::{solve_from_homography, PlanarP4pfa};
