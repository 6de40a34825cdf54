//! The result of [`super::calibrate_sequence`]: per frame f, R, t and their std, the shared
//! centre and intrinsics with theirs, the frames' RMS errors and the flagged frames.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::Distortion;

/// Why a frame is not in the shared fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Flagged {
    pub frame: usize,
    /// What was found, in words (its centre far from the shared one, its residuals far above
    /// the noise, no observations, too few to be solved).
    pub reason: String,
}

/// A camera over a sequence of frames with one centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Per frame: f (px). Frames in the shared fit have the shared centre, principal point,
    /// alpha and distortion; a flagged frame solved alone carries its own camera (its
    /// [`crate::estimate`]); a frame that cannot be solved at all has NaN rows.
    pub f: Vec<f64>,
    /// Per frame: the world-to-camera rotation.
    pub rotations: Vec<Matrix3<f64>>,
    /// Per frame: the translation (t = -R C for the frames of the shared fit).
    pub translations: Vec<Vector3<f64>>,
    /// The shared camera centre, in the plane's frame.
    pub centre: Vector3<f64>,
    pub principal_point: Vector2<f64>,
    pub alpha: f64,
    pub distortion: Distortion,
    /// Std of each frame's f (px).
    pub std_f: Vec<f64>,
    /// Std of each frame's rotation, radians, about the camera's x, y, z axes (an increment
    /// R <- exp([d]x) R, as the single-view estimate's rx, ry, rz).
    pub std_rotation: Vec<Vector3<f64>>,
    pub std_centre: Vector3<f64>,
    pub std_principal_point: Vector2<f64>,
    pub std_alpha: f64,
    /// Std of (k1, k2, p1, p2, k3); zero where not estimated.
    pub std_distortion: [f64; 5],
    /// Per frame: RMS error (px) over its points and curve pixels.
    pub frame_rms: Vec<f64>,
    /// Frames left out of the shared fit, in frame order.
    pub flagged: Vec<Flagged>,
    /// Per frame: whether it was in the shared fit.
    pub in_fit: Vec<bool>,
    /// Per frame: whether it could be solved alone (the start).
    pub solved_alone: Vec<bool>,
    /// The pixel noise (px per coordinate): the given sigma, or estimated from all residuals
    /// of the shared fit.
    pub pixel_sigma: f64,
    pub iterations: usize,
    pub converged: bool,
    pub warnings: Vec<String>,
}

impl Sequence {
    /// The indices of the flagged frames.
    pub fn flagged_frames(&self) -> Vec<usize> {
        self.flagged.iter().map(|f| f.frame).collect()
    }
}
