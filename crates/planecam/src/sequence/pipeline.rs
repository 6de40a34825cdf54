//! [`calibrate_sequence`] as a whole: the frames alone (the starts), the shared centre from
//! their centres, the frames that do not fit it flagged, the frames that cannot be solved alone
//! started from their neighbours, the joint fit with the noise estimated from its residuals,
//! the frames whose residuals do not fit flagged and the fit repeated without them, and the
//! covariance.

use nalgebra::{Matrix3, Vector2, Vector3, Vector4};

use super::frames::{
    alone_options, mahalanobis2, read_frames, robust_centre, solve_alone, start_alone, Frame, Start,
};
use super::lm::{assemble, fit, Fitted};
use super::options::{SequenceOptions, K1_SIGMA};
use super::result::{Flagged, Sequence};
use super::shots::MIN_JUMP;
use super::solve::covariance;
use super::system::{frame_pixel_cost, image_centre, Model, State, NS};
use crate::camera::{principal_point_from_image_size, Distortion};
use crate::error::{Arg, Error, Result};
use crate::estimate::{default_focal_prior, AlphaModel};
use crate::interrupt::Interrupt;
use crate::observations::View;
use crate::refine::{Mode, Modes};
use crate::rotation::{rotation_to_rvec, rvec_to_rotation};

const NO_OBSERVATIONS: &str = "no observations";

/// The most rounds of leaving out the frames whose residuals do not fit.
const MAX_FLAG_ROUNDS: usize = 8;

/// The least pixel noise the fit assumes (px): below it the residuals are rounding, and the
/// gates on them would flag rounding.
const MIN_NOISE: f64 = 1e-6;

/// The degrees of freedom a frame's observations give its 4 unknowns (rotation, f) when the
/// centre and the intrinsics are known: 2 per point, 2 per line, up to 5 per circle (an
/// ellipse), 1 per curve pixel otherwise.
fn frame_dof(frame: &Frame) -> usize {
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

fn median(mut v: Vec<f64>) -> Option<f64> {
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

/// The model of the shared parameters for the options.
fn model_for(opts: &SequenceOptions, size: (f64, f64), pp: &Vector2<f64>) -> Model {
    let mut modes = Modes::FIXED;
    let mut estimated = [true; NS];
    modes.0[1] = match opts.alpha {
        AlphaModel::Free => Mode::Free,
        AlphaModel::Prior { sigma_log } => Mode::LogPrior {
            median: 1.0,
            sigma_log,
        },
        AlphaModel::Fixed(_) => Mode::Fixed,
    };
    let pp_sigma = opts.pp_sigma(size);
    if pp_sigma > 0.0 {
        modes.0[2] = Mode::Prior {
            mean: pp.x,
            sigma: pp_sigma,
        };
        modes.0[3] = Mode::Prior {
            mean: pp.y,
            sigma: pp_sigma,
        };
    }
    if opts.distortion {
        modes.0[4] = Mode::Prior {
            mean: 0.0,
            sigma: K1_SIGMA,
        };
    }
    for e in 1..9 {
        estimated[2 + e] = modes.is_estimated(e);
    }
    let (w, h) = size;
    Model {
        estimated,
        modes,
        focal_prior: default_focal_prior(w, h),
        smooth_log_f: opts.smoothness.log_f,
        smooth_rotation: opts.smoothness.rotation_deg.map(f64::to_radians),
    }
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

/// The per-frame RMS errors of a fit's frames (their pixel costs over their observations).
fn rms_of(frames: &[Frame], active: &[usize], fitted: &Fitted) -> Vec<f64> {
    active
        .iter()
        .zip(&fitted.pixel_costs)
        .map(|(&i, c)| (c / frames[i].observations().max(1) as f64).sqrt())
        .collect()
}

/// The frames of `candidates` whose residuals fit the shared camera of `state` (f and the
/// rotation fitted with everything shared fixed, from their own start and from their
/// neighbours' in `active`, the better kept): their RMS error at most `gate` px. Their f and
/// rotation are kept in `state`.
fn rescue(
    frames: &[Frame],
    candidates: &[usize],
    active: &[usize],
    state: &mut State,
    model: &Model,
    (weight, gate): (f64, f64),
    interrupt: &dyn Interrupt,
) -> Result<Vec<usize>> {
    let local = Model {
        estimated: [false; NS],
        smooth_log_f: None,
        smooth_rotation: None,
        ..*model
    };
    let mut known = vec![false; frames.len()];
    for &i in active {
        known[i] = true;
    }
    let mut back = Vec::new();
    for &i in candidates {
        let one = [i];
        // Two starts: the frame's own (if it has one) and its fitted neighbours'.
        let mut neighbours = state.clone();
        fill_from_neighbours(&mut neighbours, &known, &one);
        let mut best: Option<(f64, State)> = None;
        for start in [state.clone(), neighbours] {
            if !start.f[i].is_finite() || frame_pixel_cost(&frames[i], &start, i).is_none() {
                continue;
            }
            let fitted = fit(
                frames,
                &one,
                start,
                &local,
                weight,
                50,
                &mut |_, _| {},
                interrupt,
            )?;
            let rms = rms_of(frames, &one, &fitted)[0];
            if best.as_ref().is_none_or(|b| rms < b.0) {
                best = Some((rms, fitted.state));
            }
        }
        if let Some((rms, fitted)) = best {
            if rms <= gate {
                state.f[i] = fitted.f[i];
                state.r[i] = fitted.r[i];
                back.push(i);
            }
        }
    }
    Ok(back)
}

/// The pixel noise from the residuals of the fit: sum of squares / (residuals - unknowns).
fn noise(frames: &[Frame], active: &[usize], fitted: &Fitted, model: &Model) -> Option<f64> {
    let n: usize = active.iter().map(|&i| frames[i].residuals()).sum();
    let p = 4 * active.len() + model.estimated.iter().filter(|&&e| e).count();
    let dof = n as f64 - p as f64;
    (dof > 0.0).then(|| (fitted.pixel_costs.iter().sum::<f64>() / dof).sqrt())
}

/// One camera over `frames` (one [`View`] per frame: plane points and their pixels, or a field
/// of points with lines, circles and points off the plane) of `image_size` (width, height):
/// the centre, principal point, alpha and distortion shared, f and the rotation per frame. See
/// the module docs of [`super`]. `progress` gets (iteration, cost) after each accepted step of
/// the joint fit; `interrupt` is asked between the frames' starts and the iterations.
///
/// Errors (typed, naming the frame as `frames[i]: ...`): an empty sequence, a frame with 3-D
/// object points or a coordinate that is not finite, no frame that can be solved alone.
pub fn calibrate_sequence(
    frames: &[View<'_>],
    image_size: (f64, f64),
    opts: &SequenceOptions,
    progress: &mut dyn FnMut(usize, f64),
    interrupt: &dyn Interrupt,
) -> Result<Sequence> {
    opts.check()?;
    let (w, h) = image_size;
    principal_point_from_image_size(w, h)?;
    let frames = read_frames(frames)?;
    let n = frames.len();
    let pp0 = image_centre(image_size);
    let alone_opts = alone_options(
        image_size,
        opts.alpha,
        opts.pp_sigma(image_size),
        opts.distortion,
    );
    let mut starts: Vec<Option<Start>> = Vec::with_capacity(n);
    for (i, frame) in frames.iter().enumerate() {
        if i % 64 == 0 {
            crate::interrupt::check(interrupt)?;
        }
        starts.push(start_alone(frame, pp0, &alone_opts));
    }
    let solved_alone: Vec<bool> = starts.iter().map(Option::is_some).collect();
    let centres: Vec<Option<(Vector3<f64>, Matrix3<f64>)>> = starts
        .iter()
        .map(|s| s.and_then(|s| s.centre_cov.map(|c| (s.centre, c))))
        .collect();
    let known: Vec<(Vector3<f64>, Matrix3<f64>)> = centres.iter().flatten().copied().collect();
    let centre0 = robust_centre(&known).ok_or_else(|| Error::InvalidValue {
        arg: Arg::Frames,
        problem: format!(
            "has no frame that can be solved alone ({n} frames): at least one frame needs 4 points or lines on the plane in general position"
        ),
    })?;
    let mut flagged: Vec<Flagged> = Vec::new();
    // Frames whose own (linear, pinhole) start puts the centre far away: tried again against
    // the shared camera once it is fitted (the start ignores the distortion and the principal
    // point's offset, so its centre can be off by more than its std says).
    let mut retry: Vec<usize> = Vec::new();
    let mut in_fit = vec![false; n];
    let mut usable = vec![false; n];
    for (i, frame) in frames.iter().enumerate() {
        if frame.observations() == 0 {
            flagged.push(Flagged {
                frame: i,
                reason: NO_OBSERVATIONS.into(),
            });
        } else if frame_dof(frame) < 4 {
            flagged.push(Flagged {
                frame: i,
                reason: format!(
                    "too few observations to be solved even within the sequence ({} constraints on its 4 unknowns, rotation and f)",
                    frame_dof(frame)
                ),
            });
        } else if let Some((c, cov)) = centres[i] {
            let d2 = mahalanobis2(&c, &centre0, &cov);
            if d2 > opts.centre_gate && (c - centre0).norm() > MIN_JUMP * centre0.norm() {
                retry.push(i);
                flagged.push(Flagged {
                    frame: i,
                    reason: format!(
                        "its own camera centre is {:.2} m from the shared one ({:.1} of its std): another camera, a replay or wrong annotations",
                        (c - centre0).norm(),
                        d2.sqrt()
                    ),
                });
            } else {
                usable[i] = true;
            }
        } else {
            usable[i] = true;
        }
    }
    // The start: each frame's own f and R (its linear start); the shared camera square
    // pixels, the principal point at the image centre, no distortion.
    let alpha0 = match opts.alpha {
        AlphaModel::Fixed(a) => a,
        _ => 1.0,
    };
    let mut state = State {
        centre: centre0,
        shared: [alpha0, pp0.x, pp0.y, 0.0, 0.0, 0.0, 0.0, 0.0],
        f: starts.iter().map(|s| s.map_or(f64::NAN, |s| s.f)).collect(),
        r: starts
            .iter()
            .map(|s| s.map_or(Matrix3::identity(), |s| s.rotation))
            .collect(),
    };
    let known_start: Vec<bool> = (0..n).map(|i| usable[i] && solved_alone[i]).collect();
    let targets: Vec<usize> = (0..n).filter(|&i| usable[i] && !solved_alone[i]).collect();
    fill_from_neighbours(&mut state, &known_start, &targets);
    let model = model_for(opts, image_size, &pp0);
    let mut active: Vec<usize> = Vec::with_capacity(n);
    for i in (0..n).filter(|&i| usable[i]) {
        if state.f[i].is_finite() && frame_pixel_cost(&frames[i], &state, i).is_some() {
            active.push(i);
        } else {
            // Its start sees points behind the camera from the shared centre: tried again
            // from its fitted neighbours.
            retry.push(i);
            flagged.push(Flagged {
                frame: i,
                reason: "its start does not fit the shared camera (points behind it), nor did a start from its neighbours".into(),
            });
        }
    }
    let mut sigma = opts.sigma.unwrap_or(1.0);
    let mut iterations = 0;
    let mut warnings = Vec::new();
    let mut fitted;
    // The fit, the noise from its residuals and the fit again at that noise (the priors weigh
    // against the data by it), then the frames whose residuals do not fit left out.
    let (mut noise_rounds, mut flag_rounds) = (0, 0);
    loop {
        fitted = fit(
            &frames,
            &active,
            state.clone(),
            &model,
            1.0 / (sigma * sigma),
            opts.max_iterations,
            progress,
            interrupt,
        )?;
        iterations += fitted.iterations;
        state = fitted.state.clone();
        let rms = rms_of(&frames, &active, &fitted);
        // The gates' scale: the median frame's RMS error (a frame that does not fit inflates
        // the noise estimate of all residuals, not the median).
        let scale = median(rms.clone())
            .unwrap_or(sigma)
            .min(sigma)
            .max(MIN_NOISE);
        let gate = opts.residual_gate * scale;
        // The frames far above the noise left out, the worst first (a frame that does not
        // fit pulls its neighbours' residuals up too), a few rounds at most.
        let worst = rms.iter().copied().fold(0.0f64, f64::max);
        let bad: Vec<(usize, f64)> = active
            .iter()
            .zip(&rms)
            .filter(|(_, r)| !(**r <= gate) && !(**r < 0.5 * worst))
            .map(|(&i, &r)| (i, r))
            .collect();
        if !bad.is_empty() && flag_rounds < MAX_FLAG_ROUNDS {
            for &(i, r) in &bad {
                retry.push(i);
                flagged.push(Flagged {
                    frame: i,
                    reason: format!(
                        "its residuals do not fit the shared camera: RMS {r:.2} px, the median frame's {scale:.2} px"
                    ),
                });
            }
            active.retain(|i| !bad.iter().any(|b| b.0 == *i));
            flag_rounds += 1;
            continue;
        }
        // Then the frames left out tried once against the fitted shared camera.
        if !retry.is_empty() {
            let back = rescue(
                &frames,
                &std::mem::take(&mut retry),
                &active,
                &mut state,
                &model,
                (1.0 / (sigma * sigma), gate),
                interrupt,
            )?;
            if !back.is_empty() {
                flagged.retain(|f| !back.contains(&f.frame));
                active.extend(back);
                active.sort_unstable();
                continue;
            }
        }
        if opts.sigma.is_none() {
            if let Some(s) = noise(&frames, &active, &fitted, &model) {
                let s = s.max(MIN_NOISE);
                // Within 5 %, the weights of the priors against the data barely move the
                // answer; the covariance is scaled by the final noise anyway.
                let changed = (s / sigma - 1.0).abs() > 0.05;
                sigma = s;
                if changed && noise_rounds < 8 {
                    noise_rounds += 1;
                    continue;
                }
            }
        }
        break;
    }
    if !fitted.converged {
        warnings.push(format!(
            "the joint refinement did not converge in {} iterations",
            opts.max_iterations
        ));
    }
    let weight = 1.0 / (sigma * sigma);
    let cov =
        assemble(&frames, &active, &state, &model, weight).and_then(|(b, _, _)| covariance(&b));
    if cov.is_none() {
        warnings.push(
            "the joint covariance is singular: some parameter is not determined; std are NaN"
                .into(),
        );
    }
    let rms = rms_of(&frames, &active, &fitted);
    let nan3 = Vector3::from_element(f64::NAN);
    let mut out = Sequence {
        f: vec![f64::NAN; n],
        rotations: vec![Matrix3::from_element(f64::NAN); n],
        translations: vec![nan3; n],
        centre: state.centre,
        principal_point: Vector2::new(state.shared[1], state.shared[2]),
        alpha: state.shared[0],
        distortion: Distortion {
            k1: state.shared[3],
            k2: state.shared[4],
            p1: state.shared[5],
            p2: state.shared[6],
            k3: state.shared[7],
        },
        std_f: vec![f64::NAN; n],
        std_rotation: vec![nan3; n],
        std_centre: nan3,
        std_principal_point: Vector2::from_element(f64::NAN),
        std_alpha: f64::NAN,
        std_distortion: [0.0; 5],
        frame_rms: vec![f64::NAN; n],
        flagged: Vec::new(),
        in_fit: vec![false; n],
        solved_alone,
        pixel_sigma: sigma,
        iterations,
        converged: fitted.converged,
        warnings,
    };
    for (k, &i) in active.iter().enumerate() {
        in_fit[i] = true;
        let pose = state.pose(i);
        out.f[i] = state.f[i];
        out.rotations[i] = pose.rotation;
        out.translations[i] = pose.translation;
        out.frame_rms[i] = rms[k];
    }
    out.in_fit = in_fit;
    if let Some((sigma_s, blocks)) = &cov {
        let sd = |k: usize| sigma_s[(k, k)].max(0.0).sqrt();
        out.std_centre = Vector3::new(sd(0), sd(1), sd(2));
        out.std_alpha = if model.estimated[3] {
            out.alpha * sd(3)
        } else {
            0.0
        };
        out.std_principal_point = Vector2::new(sd(4), sd(5));
        for k in 0..5 {
            out.std_distortion[k] = sd(6 + k);
        }
        for (&i, p) in active.iter().zip(blocks) {
            let d = Vector4::from_fn(|k, _| p[(k, k)].max(0.0).sqrt());
            out.std_f[i] = state.f[i] * d[3];
            out.std_rotation[i] = Vector3::new(d[0], d[1], d[2]);
        }
    }
    // Flagged frames solved alone keep their own camera ([`crate::estimate`] of the frame).
    for fl in &flagged {
        if fl.reason == NO_OBSERVATIONS || !out.solved_alone[fl.frame] {
            continue;
        }
        if let Some(e) = &solve_alone(&frames[fl.frame], pp0, &alone_opts, interrupt)? {
            let i = fl.frame;
            out.f[i] = e.intrinsics.f;
            out.rotations[i] = e.rotation;
            out.translations[i] = e.translation;
            out.frame_rms[i] = e.reprojection_rms;
            out.std_f[i] = e.covariance[(0, 0)].max(0.0).sqrt();
            out.std_rotation[i] =
                Vector3::from_fn(|k, _| e.covariance[(9 + k, 9 + k)].max(0.0).sqrt());
        }
    }
    flagged.sort_by_key(|f| f.frame);
    let unsolved = (0..n)
        .filter(|&i| out.in_fit[i] && !out.solved_alone[i])
        .count();
    if unsolved > 0 {
        out.warnings.push(format!(
            "{unsolved} frame(s) could not be solved alone and were solved within the sequence"
        ));
    }
    if !flagged.is_empty() {
        out.warnings.push(format!(
            "{} frame(s) flagged and left out of the shared fit (see flagged_frames)",
            flagged.len()
        ));
    }
    out.flagged = flagged;
    Ok(out)
}
