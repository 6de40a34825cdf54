//! The joint fit of a sequence: Levenberg-Marquardt as the engine's ([`crate::refine`]:
//! Marquardt's diagonal damping, Nielsen's update of it, a step accepted when the cost
//! falls), over the per-frame blocks of [`super::system`] eliminated onto the shared block by
//! [`super::solve`].

use nalgebra::{Matrix4, Vector4};

use super::frames::Frame;
use super::solve::{solve, Blocks};
use super::system::{
    focal_prior, frame_blocks, shared_priors, smoothness_cost, smoothness_rows, FrameBlocks, Model,
    State, VecS, NS,
};
use crate::error::Result;
use crate::interrupt::{Interrupt, Throttle};
use crate::parallel::Workers;
use crate::refine::Damping;

/// The fit stops when a step moves the parameters by less than this fraction of their
/// standard deviation (jointly: the step's Mahalanobis length).
const STD_TOLERANCE: f64 = 0.01;

/// The damping below which a step is the Gauss-Newton step for the convergence test (its
/// length is changed by less than this fraction).
const UNDAMPED: f64 = 1e-3;

/// What every fit of a sequence shares: the frames, the model, where the frames' blocks are
/// formed, the interrupt.
pub(crate) struct Job<'a> {
    pub frames: &'a [Frame],
    pub model: &'a Model,
    pub workers: &'a Workers,
    pub interrupt: &'a dyn Interrupt,
}

/// The outcome of [`fit`].
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub state: State,
    /// The pixel blocks of the active frames at `state` (`None` if they could not be formed).
    pub data: Option<Vec<FrameBlocks>>,
    /// Each active frame's pixel cost (px^2).
    pub pixel_costs: Vec<f64>,
    pub iterations: usize,
    pub converged: bool,
}

/// The pixel blocks of the frames of `active` at `state`, in that order, formed on the job's
/// workers (the foot points of the curves are most of a fit's time), their foot searches
/// started at those of `near` (the blocks of a nearby state over the same frames) when given;
/// `None` if a point is not in front.
pub(crate) fn frames_data(
    job: &Job<'_>,
    active: &[usize],
    state: &State,
    near: Option<&[FrameBlocks]>,
) -> Option<Vec<FrameBlocks>> {
    // The interrupt need not be Sync: the pieces see the frames and the model only.
    let (frames, model) = (job.frames, job.model);
    job.workers
        .map(active.len(), |k| {
            let i = active[k];
            let warm = near.map_or(&[][..], |d| d[k].feet.as_slice());
            frame_blocks(&frames[i], state, i, model, warm)
        })
        .into_iter()
        .collect()
}

/// The normal equations of the frames' pixel blocks `data` (at `state`, over `active`)
/// weighted by `weight` (1 / pixel sigma^2), with the priors; and the cost (the weighted
/// pixel cost plus the priors', whitened).
pub(crate) fn weighted(
    data: &[FrameBlocks],
    active: &[usize],
    state: &State,
    model: &Model,
    weight: f64,
) -> (Blocks, f64) {
    let n = active.len();
    let mut blocks = Blocks {
        a: Vec::with_capacity(n),
        e: vec![Matrix4::zeros(); n.saturating_sub(1)],
        b: Vec::with_capacity(n),
        g_l: Vec::with_capacity(n),
        u: Default::default(),
        g_s: VecS::zeros(),
    };
    let (mut pixels, mut priors) = (0.0, 0.0);
    for (fb, &i) in data.iter().zip(active) {
        // The log-normal prior on f (per frame).
        let (cost, info, grad) = focal_prior(state, i, model);
        let mut a = fb.a * weight;
        let mut g_l = fb.g_l * weight;
        a[(3, 3)] += info;
        g_l[3] += grad;
        blocks.a.push(a);
        blocks.b.push(fb.b * weight);
        blocks.g_l.push(g_l);
        blocks.u += fb.u;
        blocks.g_s += fb.g_s;
        pixels += fb.pixel_cost;
        priors += cost;
    }
    blocks.u *= weight;
    blocks.g_s *= weight;
    let (diag, grad, prior_cost) = shared_priors(state, model);
    for k in 0..NS {
        blocks.u[(k, k)] += diag[k];
        if !model.estimated[k] {
            // Not estimated: an identity row, so the step there is zero.
            blocks.u[(k, k)] = 1.0;
        }
    }
    blocks.g_s += grad;
    if model.smooth_log_f.is_some() || model.smooth_rotation.is_some() {
        for k in 0..n.saturating_sub(1) {
            let (r, ja, jb) = smoothness_rows(state, active[k], active[k + 1], model);
            blocks.a[k] += ja.transpose() * ja;
            blocks.a[k + 1] += jb.transpose() * jb;
            blocks.e[k] += ja.transpose() * jb;
            blocks.g_l[k] += ja.transpose() * r;
            blocks.g_l[k + 1] += jb.transpose() * r;
        }
    }
    let cost = pixels * weight + priors + prior_cost + smoothness_cost(state, active, model);
    (blocks, cost)
}

/// Levenberg-Marquardt over the frames of `active` from `state` (`data`: the frames' pixel
/// blocks at `state` when the caller has them, else they are formed); `progress` gets
/// (accepted iteration, cost) after each accepted step; the interrupt is asked between
/// iterations.
pub(crate) fn fit(
    job: &Job<'_>,
    active: &[usize],
    (state, data): (State, Option<Vec<FrameBlocks>>),
    weight: f64,
    max_iterations: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Fitted> {
    let mut throttle = Throttle::new(job.interrupt);
    let mut state = state;
    let Some(mut data) = data.or_else(|| frames_data(job, active, &state, None)) else {
        return Ok(Fitted {
            state,
            data: None,
            pixel_costs: vec![f64::INFINITY; active.len()],
            iterations: 0,
            converged: false,
        });
    };
    let (mut blocks, mut current) = weighted(&data, active, &state, job.model, weight);
    let mut damping = Damping::START;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < max_iterations {
        throttle.check()?;
        let Some((dl, ds)) = solve(&blocks, damping.lambda) else {
            if !damping.refused() {
                converged = true;
                break;
            }
            continue;
        };
        // The predicted decrease of the damped Gauss-Newton model: -g.dx - 1/2 dx^T H dx =
        // 1/2 (-g.dx + lambda dx^T D dx).
        let g_dx: f64 = blocks.g_s.dot(&ds)
            + blocks
                .g_l
                .iter()
                .zip(&dl)
                .map(|(g, d)| g.dot(d))
                .sum::<f64>();
        // Converged before the step is tried when it is (nearly) the Gauss-Newton step and a
        // negligible part of the uncertainty (see below): taking it would move the answer by
        // less than STD_TOLERANCE of its std, and trying it costs a pass over every pixel.
        if damping.lambda <= UNDAMPED && -g_dx <= STD_TOLERANCE * STD_TOLERANCE {
            converged = true;
            break;
        }
        let candidate = state.moved(active, &dl, &ds);
        // The foot points of the curves dominate both the cost and the normal equations: form
        // the candidate's at once, and keep them if it is taken (as the engine's loop does).
        let formed = frames_data(job, active, &candidate, Some(&data))
            .map(|d| {
                let (b, c) = weighted(&d, active, &candidate, job.model, weight);
                (d, b, c)
            })
            .filter(|f| f.2.is_finite());
        match formed {
            Some((d, b, next)) if next <= current => {
                let damped: f64 = (0..NS)
                    .map(|k| blocks.u[(k, k)].max(1e-12) * ds[k] * ds[k])
                    .sum::<f64>()
                    + blocks
                        .a
                        .iter()
                        .zip(&dl)
                        .map(|(a, d): (&Matrix4<f64>, &Vector4<f64>)| {
                            (0..4)
                                .map(|k| a[(k, k)].max(1e-12) * d[k] * d[k])
                                .sum::<f64>()
                        })
                        .sum::<f64>();
                let decrease = current - next;
                damping.taken(decrease, 0.5 * (-g_dx + damping.lambda * damped));
                state = candidate;
                iterations += 1;
                progress(iterations, next);
                let small = step_size(&state, &dl, &ds);
                (data, blocks, current) = (d, b, next);
                // Converged when the step is negligible, or a negligible part of the
                // uncertainty: its squared Mahalanobis length under the Gauss-Newton
                // covariance (-g . dx, in the cost's whitened units) below STD_TOLERANCE^2.
                if small <= 1e-9
                    || decrease <= 1e-12 * next
                    || -g_dx <= STD_TOLERANCE * STD_TOLERANCE
                {
                    converged = true;
                    break;
                }
            }
            _ => {
                if !damping.refused() {
                    converged = true;
                    break;
                }
            }
        }
    }
    Ok(Fitted {
        state,
        pixel_costs: data.iter().map(|fb| fb.pixel_cost).collect(),
        data: Some(data),
        iterations,
        converged,
    })
}

/// The per-frame RMS errors of a fit's frames (their pixel costs over their observations).
pub(crate) fn rms_of(frames: &[Frame], active: &[usize], fitted: &Fitted) -> Vec<f64> {
    active
        .iter()
        .zip(&fitted.pixel_costs)
        .map(|(&i, &c)| frames[i].rms(c))
        .collect()
}

/// The largest step component: ln f, ln alpha, rotations and the distortion as they are, the
/// principal point relative to the median f, the centre relative to the distance of the
/// camera from the origin of the plane.
fn step_size(state: &State, dl: &[Vector4<f64>], ds: &VecS) -> f64 {
    let mut f: Vec<f64> = state.f.iter().copied().filter(|v| v.is_finite()).collect();
    f.sort_by(f64::total_cmp);
    let fm = f.get(f.len() / 2).copied().unwrap_or(1.0).max(1e-300);
    let cn = state.centre.norm().max(1e-300);
    let mut size = (0..3).map(|k| ds[k].abs() / cn).fold(0.0f64, f64::max);
    size = size.max(ds[3].abs());
    size = size.max(ds[4].abs() / fm).max(ds[5].abs() / fm);
    for k in 6..NS {
        size = size.max(ds[k].abs());
    }
    for d in dl {
        size = size.max(d.amax());
    }
    size
}
