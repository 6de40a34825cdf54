//! The starts of a sequence fit: each frame alone (its linear start), the shared centre from
//! their centres, each frame's f and rotation moved to it, the frames whose starts do not fit
//! (another camera, a wrong f) set aside, the frames that cannot be started alone started from
//! their neighbours; and, once the shared camera is fitted, the frames set aside tried again
//! against it ([`rescue`]).

use nalgebra::{Matrix3, Vector3};

use super::frames::{mahalanobis2, robust_centre, start_alone, start_at_centre, Frame, Start};
use super::lm::{fit, rms_of, Job};
use super::options::SequenceOptions;
use super::result::Flagged;
use super::shots::MIN_JUMP;
use super::system::{frame_pixel_cost, image_centre, Model, State, NS};
use crate::error::{Arg, Error, Result};
use crate::estimate::{AlphaModel, EstimateOptions};
use crate::interrupt::{Interrupt, Never};
use crate::parallel::Workers;
use crate::rotation::{rotation_to_rvec, rvec_to_rotation};

/// The reason of a frame flagged for having no observations.
pub(crate) const NO_OBSERVATIONS: &str = "no observations";

/// The least pixel noise the fit assumes (px): below it the residuals are rounding, and the
/// gates on them would flag rounding.
pub(crate) const MIN_NOISE: f64 = 1e-6;

/// The frames whose starts are formed between two questions to the interrupt.
pub(crate) const START_ROUND: usize = 64;

/// A frame's start is one when its RMS error is within this many times the median start's
/// (the starts ignore the lens: their errors are tens of pixels on a wide lens, and a wrong
/// f or another camera's frame misses by ten times more).
const START_GATE: f64 = 5.0;

/// The degrees of freedom a frame's observations give its 4 unknowns (rotation, f) when the
/// centre and the intrinsics are known: 2 per point, 2 per line, up to 5 per circle (an
/// ellipse), 1 per curve pixel otherwise.
pub(crate) fn frame_dof(frame: &Frame) -> usize {
    2 * frame.points.len()
        + frame
            .elements
            .lines
            .iter()
            .map(|l| l.pixels.len().min(2))
            .sum::<usize>()
        + frame
            .elements
            .circles
            .iter()
            .map(|c| c.pixels.len().min(5))
            .sum::<usize>()
        + 2 * frame.elements.off_plane.len()
}

/// The median of the finite values, `None` if there is none.
pub(crate) fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The rotation a fraction `s` of the way from `a` to `b`.
fn interpolate(a: &Matrix3<f64>, b: &Matrix3<f64>, s: f64) -> Matrix3<f64> {
    rvec_to_rotation(&(rotation_to_rvec(&(b * a.transpose())) * s)) * a
}

/// f and R of the frames that were not solved alone, from the nearest solved frames on either
/// side (ln f and the rotation interpolated; the nearest one alone at the ends).
fn fill_from_neighbours(state: &mut State, known: &[bool], targets: &[usize]) {
    for &i in targets {
        let before = (0..i).rev().find(|&j| known[j]);
        let after = (i + 1..known.len()).find(|&j| known[j]);
        let (f, r) = match (before, after) {
            (Some(a), Some(b)) => {
                let s = (i - a) as f64 / (b - a) as f64;
                (
                    (state.f[a].ln() * (1.0 - s) + state.f[b].ln() * s).exp(),
                    interpolate(&state.r[a], &state.r[b], s),
                )
            }
            (Some(a), None) | (None, Some(a)) => (state.f[a], state.r[a]),
            (None, None) => continue,
        };
        state.f[i] = f;
        state.r[i] = r;
    }
}

/// Where the joint fit starts: the state, the frames in the fit, those flagged (with the
/// frames to try again against the fitted camera), and which frames could be started alone.
pub(crate) struct Started {
    pub state: State,
    pub active: Vec<usize>,
    pub flagged: Vec<Flagged>,
    pub retry: Vec<usize>,
    pub solved_alone: Vec<bool>,
}

/// The starts of the frames of a sequence of `image_size` (see the module docs), each frame
/// alone with `alone` (the options of [`crate::estimate`]'s linear start), on the workers;
/// the interrupt asked between rounds of frames. An error when no frame can be started alone.
pub(crate) fn start(
    frames: &[Frame],
    image_size: (f64, f64),
    opts: &SequenceOptions,
    (alone_opts, workers): (&EstimateOptions, &Workers),
    interrupt: &dyn Interrupt,
) -> Result<Started> {
    let n = frames.len();
    let pp0 = image_centre(image_size);
    // The frames' starts in rounds, the interrupt asked between them.
    let mut starts: Vec<Option<Start>> = Vec::with_capacity(n);
    for these in frames.chunks(START_ROUND) {
        crate::interrupt::check(interrupt)?;
        workers.extend(&mut starts, these.len(), |k| {
            start_alone(&these[k], pp0, alone_opts)
        });
    }
    let solved_alone: Vec<bool> = starts.iter().map(Option::is_some).collect();
    let centres: Vec<Option<(Vector3<f64>, Matrix3<f64>)>> = starts
        .iter()
        .map(|s| s.as_ref().and_then(|s| s.centre_cov.map(|c| (s.centre, c))))
        .collect();
    let known: Vec<(Vector3<f64>, Matrix3<f64>)> = centres.iter().flatten().copied().collect();
    let centre0 = robust_centre(&known).ok_or_else(|| Error::InvalidValue {
        arg: Arg::Frames,
        problem: format!(
            "has no frame that can be solved alone ({n} frames): at least one frame needs 4 points or lines on the plane in general position"
        ),
    })?;
    let mut flagged: Vec<Flagged> = Vec::new();
    // Frames that cannot be in the fit at all flagged; the others are candidates, and those
    // whose own (linear, pinhole) start puts the centre far away are suspects: the start
    // ignores the lens and the principal point's offset, and near eq. 11's degenerate case
    // its centre is off by more than its std says, so a suspect is let in when its start moved
    // to the shared centre fits (below), and is otherwise tried again against the fitted
    // camera (`retry`).
    let mut retry: Vec<usize> = Vec::new();
    let mut candidate = vec![false; n];
    let mut far: Vec<Option<String>> = vec![None; n];
    for (i, frame) in frames.iter().enumerate() {
        if frame.observations() == 0 {
            flagged.push(Flagged {
                frame: i,
                reason: NO_OBSERVATIONS.into(),
            });
            continue;
        }
        if frame_dof(frame) < 4 {
            flagged.push(Flagged {
                frame: i,
                reason: format!(
                    "too few observations to be solved even within the sequence ({} constraints on its 4 unknowns, rotation and f)",
                    frame_dof(frame)
                ),
            });
            continue;
        }
        candidate[i] = true;
        if let Some((c, cov)) = centres[i] {
            let d2 = mahalanobis2(&c, &centre0, &cov);
            if d2 > opts.centre_gate && (c - centre0).norm() > MIN_JUMP * centre0.norm() {
                far[i] = Some(format!(
                    "its own camera centre is {:.2} m from the shared one ({:.1} of its std): another camera, a replay or wrong annotations",
                    (c - centre0).norm(),
                    d2.sqrt()
                ));
            }
        }
    }
    // The start: each frame's f and R moved to the shared centre; the shared camera square
    // pixels, the principal point at the image centre, no distortion.
    let alpha0 = match opts.alpha {
        AlphaModel::Fixed(a) => a,
        _ => 1.0,
    };
    let typical_f = median(
        (0..n)
            .filter(|&i| candidate[i] && far[i].is_none())
            .filter_map(|i| starts[i].as_ref().map(|s| s.f))
            .collect(),
    )
    .unwrap_or(f64::NAN);
    let moved: Vec<Option<(f64, Matrix3<f64>)>> = workers.map(n, |i| {
        let s = starts[i].as_ref().filter(|_| candidate[i])?;
        start_at_centre(s, &centre0, (alpha0, &pp0), typical_f)
    });
    let mut state = State {
        centre: centre0,
        shared: [alpha0, pp0.x, pp0.y, 0.0, 0.0, 0.0, 0.0, 0.0],
        f: moved.iter().map(|m| m.map_or(f64::NAN, |m| m.0)).collect(),
        r: moved
            .iter()
            .map(|m| m.map_or(Matrix3::identity(), |m| m.1))
            .collect(),
    };
    // Each start's RMS error over the frame's own observations; a start that misses them by
    // far more than the median start does (a wrong f, another camera) is not one.
    let start_rms = |state: &State, i: usize| {
        frame_pixel_cost(&frames[i], state, i)
            .map(|c| frames[i].rms(c))
            .filter(|r| r.is_finite())
    };
    let rms0: Vec<Option<f64>> = workers.map(n, |i| moved[i].and_then(|_| start_rms(&state, i)));
    let typical = median(
        (0..n)
            .filter(|&i| far[i].is_none())
            .filter_map(|i| rms0[i])
            .collect(),
    )
    .unwrap_or(f64::INFINITY);
    let start_gate = (START_GATE * typical).max(MIN_NOISE);
    let good: Vec<bool> = rms0
        .iter()
        .map(|r| r.is_some_and(|r| r <= start_gate))
        .collect();
    // The frames without a good start of their own, and not suspects, started from their
    // neighbours with good starts.
    let targets: Vec<usize> = (0..n)
        .filter(|&i| candidate[i] && far[i].is_none() && !good[i])
        .collect();
    fill_from_neighbours(&mut state, &good, &targets);
    let fits: Vec<bool> = workers.map(n, |i| {
        good[i]
            || (candidate[i]
                && far[i].is_none()
                && state.f[i].is_finite()
                && start_rms(&state, i).is_some_and(|r| r <= start_gate))
    });
    let mut active: Vec<usize> = Vec::with_capacity(n);
    for i in (0..n).filter(|&i| candidate[i]) {
        if fits[i] {
            active.push(i);
            continue;
        }
        retry.push(i);
        flagged.push(Flagged {
            frame: i,
            reason: far[i].take().unwrap_or_else(|| {
                "its start does not fit the shared camera, nor did a start from its neighbours"
                    .into()
            }),
        });
    }
    Ok(Started {
        state,
        active,
        flagged,
        retry,
        solved_alone,
    })
}

/// The frames of `candidates` whose residuals fit the shared camera of `state` (f and the
/// rotation fitted with everything shared fixed, from their own start and from their
/// neighbours' in `active`, the better kept): their RMS error at most `gate` px. Their f and
/// rotation are kept in `state`. Each candidate on its own, on the job's workers.
pub(crate) fn rescue(
    job: &Job<'_>,
    candidates: &[usize],
    active: &[usize],
    state: &mut State,
    (weight, gate): (f64, f64),
) -> Result<Vec<usize>> {
    crate::interrupt::check(job.interrupt)?;
    let local = Model {
        estimated: [false; NS],
        smooth_log_f: None,
        smooth_rotation: None,
        ..*job.model
    };
    let mut known = vec![false; job.frames.len()];
    for &i in active {
        known[i] = true;
    }
    let frames = job.frames;
    let here = &*state;
    let fitted: Vec<Option<(f64, f64, nalgebra::Matrix3<f64>)>> =
        job.workers.map(candidates.len(), |k| {
            let i = candidates[k];
            let one = [i];
            let single = Workers::new(1).ok()?;
            let local_job = Job {
                frames,
                model: &local,
                workers: &single,
                interrupt: &Never,
            };
            // Two starts: the frame's own (if it has one) and its fitted neighbours'.
            let mut neighbours = here.clone();
            fill_from_neighbours(&mut neighbours, &known, &one);
            let mut best: Option<(f64, f64, nalgebra::Matrix3<f64>)> = None;
            for start in [here.clone(), neighbours] {
                if !start.f[i].is_finite() || frame_pixel_cost(&frames[i], &start, i).is_none() {
                    continue;
                }
                let fit = fit(&local_job, &one, (start, None), weight, 50, &mut |_, _| {}).ok()?;
                let rms = rms_of(frames, &one, &fit)[0];
                if best.as_ref().is_none_or(|b| rms < b.0) {
                    best = Some((rms, fit.state.f[i], fit.state.r[i]));
                }
            }
            best
        });
    let mut back = Vec::new();
    for (&i, found) in candidates.iter().zip(fitted) {
        if let Some((_, f, r)) = found.filter(|b| b.0 <= gate) {
            state.f[i] = f;
            state.r[i] = r;
            back.push(i);
        }
    }
    Ok(back)
}
