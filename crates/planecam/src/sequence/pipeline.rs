//! [`calibrate_sequence`] as a whole: the starts ([`super::start`]), the joint fit with the
//! noise estimated from its residuals, the frames whose residuals do not fit flagged and the
//! fit repeated without them, the frames set aside tried again against the fitted camera, and
//! the covariance. A round that changes neither the state nor a frame keeps the frames' pixel
//! blocks (a new noise level only re-weighs them), so it costs no pass over the pixels.

use nalgebra::{Matrix3, Vector2, Vector3, Vector4};

use super::frames::{alone_options, read_frames, solve_alone, Frame};
use super::lm::{fit, frames_data, rms_of, weighted, Fitted, Job};
use super::options::{SequenceOptions, K1_SIGMA};
use super::result::{Flagged, Sequence};
use super::solve::covariance;
use super::start::{median, rescue, start, Started, MIN_NOISE, START_ROUND};
use super::system::{image_centre, FrameBlocks, Model, NS};
use crate::camera::{principal_point_from_image_size, Distortion};
use crate::error::Result;
use crate::estimate::default_focal_prior;
use crate::interrupt::{Interrupt, Never};
use crate::observations::View;
use crate::parallel::Workers;
use crate::refine::{Mode, Modes};

/// The most rounds of leaving out the frames whose residuals do not fit.
const MAX_FLAG_ROUNDS: usize = 8;

/// The model of the shared parameters for the options.
fn model_for(opts: &SequenceOptions, size: (f64, f64), pp: &Vector2<f64>) -> Model {
    let mut modes = Modes::FIXED;
    let mut estimated = [true; NS];
    modes.0[1] = opts.alpha.mode();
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
    let workers = Workers::new(opts.threads)?;
    let Started {
        mut state,
        mut active,
        mut flagged,
        mut retry,
        solved_alone,
    } = start(
        &frames,
        image_size,
        opts,
        (&alone_opts, &workers),
        interrupt,
    )?;
    let mut in_fit = vec![false; n];
    let model = model_for(opts, image_size, &pp0);
    let mut sigma = opts.sigma.unwrap_or(1.0);
    let mut iterations = 0;
    let mut warnings = Vec::new();
    let job = Job {
        frames: &frames,
        model: &model,
        workers: &workers,
        interrupt,
    };
    let mut fitted;
    // The frames' pixel blocks at `state` over `active`, when a round changed neither.
    let mut data = None;
    // The fit, the noise from its residuals and the fit again at that noise (the priors weigh
    // against the data by it), then the frames whose residuals do not fit left out.
    let (mut noise_rounds, mut flag_rounds) = (0, 0);
    loop {
        fitted = fit(
            &job,
            &active,
            (state.clone(), data.take()),
            1.0 / (sigma * sigma),
            opts.max_iterations,
            progress,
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
            // The other frames' pixel blocks stand (the state is the fit's).
            let keep: Vec<bool> = active
                .iter()
                .map(|i| !bad.iter().any(|b| b.0 == *i))
                .collect();
            data = fitted.data.take().map(|d| {
                d.into_iter()
                    .zip(&keep)
                    .filter_map(|(fb, &k)| k.then_some(fb))
                    .collect()
            });
            active = active
                .iter()
                .zip(&keep)
                .filter_map(|(&i, &k)| k.then_some(i))
                .collect();
            flag_rounds += 1;
            continue;
        }
        // Then the frames left out tried once against the fitted shared camera.
        if !retry.is_empty() {
            let back = rescue(
                &job,
                &std::mem::take(&mut retry),
                &active,
                &mut state,
                (1.0 / (sigma * sigma), gate),
            )?;
            if !back.is_empty() {
                flagged.retain(|f| !back.contains(&f.frame));
                // The frames back get their pixel blocks; the others' stand (only the frames
                // back moved).
                let joined = fitted
                    .data
                    .take()
                    .zip(frames_data(&job, &back, &state, None));
                let mut rows: Vec<(usize, Option<FrameBlocks>)> = match joined {
                    Some((old, new)) => active
                        .iter()
                        .copied()
                        .zip(old.into_iter().map(Some))
                        .chain(back.iter().copied().zip(new.into_iter().map(Some)))
                        .collect(),
                    None => active.iter().chain(&back).map(|&i| (i, None)).collect(),
                };
                rows.sort_unstable_by_key(|r| r.0);
                active = rows.iter().map(|r| r.0).collect();
                data = rows.into_iter().map(|r| r.1).collect();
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
                    // The same frames at the same state: their pixel blocks stand.
                    data = fitted.data.take();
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
    // The last fit's pixel blocks are at the final state, over the final frames.
    let cov = fitted
        .data
        .as_ref()
        .and_then(|d| covariance(&weighted(d, &active, &state, &model, weight).0));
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
    // Flagged frames solved alone keep their own camera ([`crate::estimate`] of the frame), in
    // rounds on the workers, the interrupt asked between them.
    let alone: Vec<usize> = flagged
        .iter()
        .map(|fl| fl.frame)
        .filter(|&i| out.solved_alone[i] && frames[i].observations() > 0)
        .collect();
    let mut solved = Vec::with_capacity(alone.len());
    for these in alone.chunks(START_ROUND) {
        crate::interrupt::check(interrupt)?;
        let round = workers.map(these.len(), |k| {
            solve_alone(&frames[these[k]], pp0, &alone_opts, &Never)
        });
        for e in round {
            solved.push(e?);
        }
    }
    for (&i, e) in alone.iter().zip(&solved) {
        if let Some(e) = e {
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
