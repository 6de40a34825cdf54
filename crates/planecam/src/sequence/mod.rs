//! A camera over a sequence of frames (beyond the paper): a broadcast camera on a tripod
//! keeps its centre, principal point, aspect ratio and lens for a whole shot while it pans,
//! tilts and zooms. [`calibrate_sequence`] solves the frames of one shot together: shared, the
//! camera centre C (in the plane's frame; t_i = -R_i C), the principal point under its prior
//! (as [`crate::estimate`]'s), alpha under the square-pixel log-normal prior by default
//! ([`crate::estimate::AlphaModel`]) and k1 under its prior ([`crate::estimate`]'s defaults);
//! per frame, the rotation and f (the zoom). [`split_shots`] finds where the camera changes.
//!
//! How ([`start`]): each frame alone with [`crate::estimate`]'s linear start; the shared
//! centre the median of the frames' centres; each frame's f and rotation moved to that centre
//! (fitted to the correspondences its start implies); a frame whose moved start misses its
//! observations by far more than the median start does (another camera, a replay, wrong
//! annotations, a wrong f) is set aside, and so is a frame whose own centre is far from the
//! shared one (in its own std, and by [`shots::MIN_JUMP`] of its distance) unless its moved
//! start fits; frames that cannot be started alone (two lines and an arc) start from their
//! neighbours (ln f and the rotation interpolated).
//! Then the joint maximum a posteriori fit: Levenberg-Marquardt over the normal equations of
//! the one engine ([`crate::refine`], per frame in its (pose 6 | intrinsics 9) order), changed
//! to the sequence's variables per frame and eliminated onto the shared block by the Schur
//! complement (Triggs et al. 2000, section 6.1; block-tridiagonal with the optional smoothness
//! priors [`Smoothness`]), so each step is linear in the number of frames. The pixel noise is
//! estimated from all residuals; frames whose RMS error exceeds
//! [`SequenceOptions::residual_gate`] times it are flagged and the fit repeated without them.
//! The frames set aside are tried again against the fitted camera ([`start::rescue`]). The
//! covariance is the inverse of the joint information matrix (by the same blocks). The
//! frames' blocks are formed on [`SequenceOptions::threads`] threads; the result does not
//! depend on their number.
//!
//! Per-frame centres (`center="free"`) are not a sequence model: those frames are independent
//! ([`crate::estimate`] per frame).
//!
//! Files: [`options`], [`frames`] (input, each frame's start and centre), [`start`] (the
//! starts of the joint fit, the frames set aside and tried again), [`system`] (the
//! parameters, the change of variables, the priors), [`solve`] (the Schur / block-tridiagonal
//! solve and the covariance), [`lm`] (the LM loop), [`pipeline`] (the entry point),
//! [`shots`] ([`split_shots`]), [`result`].

pub(crate) mod frames;
pub(crate) mod lm;
pub mod options;
pub mod pipeline;
pub mod result;
pub mod shots;
pub(crate) mod solve;
pub(crate) mod start;
pub mod system;

pub use options::{
    CentreModel, SequenceOptions, Smoothness, DEFAULT_CENTRE_GATE, DEFAULT_MIN_SHOT_FRAMES,
    DEFAULT_RESIDUAL_GATE,
};
pub use pipeline::calibrate_sequence;
pub use result::{Flagged, Sequence};
pub use shots::split_shots;
pub use system::SHARED_NAMES;

#[cfg(test)]
mod tests;
