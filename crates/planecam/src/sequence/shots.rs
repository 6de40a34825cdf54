//! [`split_shots`]: where a sequence changes camera. Consecutive frames whose single-frame
//! cameras agree on the centre form a shot; a run of [`DEFAULT_MIN_SHOT_FRAMES`] solved
//! frames (by default) whose centres all disagree with the current shot's starts a new one
//! (the new shot's centre is then theirs). Each frame is solved alone with
//! [`crate::estimate`] (refined: the linear starts' centres scatter too much at long zoom).
//! Frames that cannot be solved alone (or have no observations) stay in the shot around
//! them.

use std::ops::Range;

use nalgebra::{Matrix3, Vector3};

use super::frames::{
    alone_options, centre_of, mahalanobis2, read_frames, robust_centre, solve_alone,
};
use super::options::SequenceOptions;
use super::system::image_centre;
use crate::camera::principal_point_from_image_size;
use crate::error::Result;
use crate::interrupt::Interrupt;
use crate::observations::View;

/// The least move of the centre, as a fraction of the reference centre's distance from the
/// origin of the plane's frame (the field's centre), that can start a new shot: 10 % (8 m for
/// a camera 80 m from the centre mark). A frame's own centre can be off by more than its std
/// says (measured: by 1 to 3 m at f = 3800 px with 4 lines and 2 arcs, against a std of
/// 0.1 m; the linear starts of [`super::calibrate_sequence`], which ignore the distortion and
/// the principal point's offset, by tens of metres), where a cut to another broadcast camera
/// moves it by tens of metres. Cameras closer than this are not told apart.
pub const MIN_JUMP: f64 = 0.1;

/// How many of the current shot's last solved frames give its reference centre.
const REFERENCE_FRAMES: usize = 25;

/// The shots of `frames` as consecutive ranges of frame indices covering them all, in order
/// (see the module docs). A centre agrees when its squared Mahalanobis distance (under the
/// frame's own covariance) from the reference is at most `opts.centre_gate`, or it is within
/// [`MIN_JUMP`] of it; `min_frames`
/// (>= 1) frames in a row must disagree for a new shot. Errors as
/// [`super::calibrate_sequence`]'s for the input (an empty sequence, NaN, ...).
pub fn split_shots(
    frames: &[View<'_>],
    image_size: (f64, f64),
    opts: &SequenceOptions,
    min_frames: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<Range<usize>>> {
    opts.check()?;
    let (w, h) = image_size;
    principal_point_from_image_size(w, h)?;
    let frames = read_frames(frames)?;
    let pp = image_centre(image_size);
    let alone = alone_options(
        image_size,
        opts.alpha,
        opts.pp_sigma(image_size),
        opts.distortion,
    );
    let mut centres: Vec<Option<(Vector3<f64>, Matrix3<f64>)>> = Vec::with_capacity(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        if i % 64 == 0 {
            crate::interrupt::check(interrupt)?;
        }
        centres.push(
            solve_alone(frame, pp, &alone, interrupt)?
                .as_ref()
                .map(centre_of),
        );
    }
    Ok(split_centres(&centres, opts.centre_gate, min_frames.max(1)))
}

/// [`split_shots`] on the frames' centres (`None`: not solved alone).
pub(crate) fn split_centres(
    centres: &[Option<(Vector3<f64>, Matrix3<f64>)>],
    gate: f64,
    min_frames: usize,
) -> Vec<Range<usize>> {
    let mut starts = vec![0];
    // The solved frames of the current shot, and the run of frames that disagree with it.
    let mut shot: Vec<(Vector3<f64>, Matrix3<f64>)> = Vec::new();
    let mut pending: Vec<usize> = Vec::new();
    for (i, c) in centres.iter().enumerate() {
        let Some((c, cov)) = c else { continue };
        let reference = robust_centre(&shot[shot.len().saturating_sub(REFERENCE_FRAMES)..]);
        match reference {
            Some(r) if mahalanobis2(c, &r, cov) > gate && (c - r).norm() > MIN_JUMP * r.norm() => {
                pending.push(i);
                if pending.len() >= min_frames {
                    // A shot seen in fewer solved frames than the run is no reference: those
                    // frames were outliers of this one, not another shot.
                    if shot.len() >= min_frames {
                        starts.push(pending[0]);
                    }
                    shot = pending.iter().filter_map(|&j| centres[j]).collect();
                    pending.clear();
                }
            }
            _ => {
                shot.push((*c, *cov));
                pending.clear();
            }
        }
    }
    let mut out: Vec<Range<usize>> = starts.windows(2).map(|w| w[0]..w[1]).collect();
    out.push(*starts.last().unwrap_or(&0)..centres.len());
    out
}
