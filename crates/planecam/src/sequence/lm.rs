//! The joint fit of a sequence: Levenberg-Marquardt as the engine's ([`crate::refine`]:
//! Marquardt's diagonal damping, Nielsen's update of it, a step accepted when the cost
//! falls), over the per-frame blocks of [`super::system`] eliminated onto the shared block by
//! [`super::solve`].

use nalgebra::{Matrix4, Vector4};

use super::frames::Frame;
use super::solve::{solve, Blocks};
use super::system::{
    focal_prior_cost, frame_blocks, shared_priors, smoothness_cost, smoothness_rows, Model, State,
    VecS, NS,
};
use crate::error::Result;
use crate::interrupt::{Interrupt, Throttle};

/// The fit stops when a step moves the parameters by less than this fraction of their
/// standard deviation (jointly: the step's Mahalanobis length).
const STD_TOLERANCE: f64 = 0.01;

/// The outcome of [`fit`].
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub state: State,
    /// Each active frame's pixel cost (px^2).
    pub pixel_costs: Vec<f64>,
    pub iterations: usize,
    pub converged: bool,
}

/// The normal equations over the frames of `active` at `state`, with the priors; the
/// weighted cost and each frame's pixel cost. `None` if a point is not in front.
pub(crate) fn assemble(
    frames: &[Frame],
    active: &[usize],
    state: &State,
    model: &Model,
    weight: f64,
) -> Option<(Blocks, f64, Vec<f64>)> {
    let n = active.len();
    let mut blocks = Blocks {
        a: Vec::with_capacity(n),
        e: vec![Matrix4::zeros(); n.saturating_sub(1)],
        b: Vec::with_capacity(n),
        g_l: Vec::with_capacity(n),
        u: Default::default(),
        g_s: VecS::zeros(),
    };
    let mut pixel_costs = Vec::with_capacity(n);
    for &i in active {
        let fb = frame_blocks(&frames[i], state, i, model, weight)?;
        blocks.a.push(fb.a);
        blocks.b.push(fb.b);
        blocks.g_l.push(fb.g_l);
        blocks.u += fb.u;
        blocks.g_s += fb.g_s;
        pixel_costs.push(fb.pixel_cost);
    }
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
    let cost = pixel_costs.iter().sum::<f64>() * weight
        + prior_cost
        + focal_prior_cost(state, active, model)
        + smoothness_cost(state, active, model);
    Some((blocks, cost, pixel_costs))
}

/// Levenberg-Marquardt over the frames of `active` from `state`; `progress` gets (accepted
/// iteration, cost) after each accepted step; `interrupt` is asked between iterations.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit(
    frames: &[Frame],
    active: &[usize],
    state: State,
    model: &Model,
    weight: f64,
    max_iterations: usize,
    progress: &mut dyn FnMut(usize, f64),
    interrupt: &dyn Interrupt,
) -> Result<Fitted> {
    let mut throttle = Throttle::new(interrupt);
    let mut state = state;
    let Some((mut blocks, mut current, mut pixel_costs)) =
        assemble(frames, active, &state, model, weight)
    else {
        return Ok(Fitted {
            state,
            pixel_costs: vec![f64::INFINITY; active.len()],
            iterations: 0,
            converged: false,
        });
    };
    let mut lambda = 1e-9;
    let mut nu = 2.0;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < max_iterations {
        throttle.check()?;
        let Some((dl, ds)) = solve(&blocks, lambda) else {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e16 {
                converged = true;
                break;
            }
            continue;
        };
        let candidate = state.moved(active, &dl, &ds);
        // The foot points of the curves dominate both the cost and the normal equations: form
        // the candidate's at once, and keep them if it is taken (as the engine's loop does).
        let assembled = assemble(frames, active, &candidate, model, weight);
        let next = assembled.as_ref().map(|a| a.1);
        // The predicted decrease of the damped Gauss-Newton model: -g.dx - 1/2 dx^T H dx =
        // 1/2 (-g.dx + lambda dx^T D dx).
        let g_dx: f64 = blocks.g_s.dot(&ds)
            + blocks
                .g_l
                .iter()
                .zip(&dl)
                .map(|(g, d)| g.dot(d))
                .sum::<f64>();
        match next {
            Some(next) if next.is_finite() && next <= current => {
                let damping: f64 = (0..NS)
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
                let predicted = 0.5 * (-g_dx + lambda * damping);
                let decrease = current - next;
                let rho = if predicted > 0.0 {
                    decrease / predicted
                } else {
                    1.0
                };
                lambda = (lambda * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3))).max(1e-15);
                nu = 2.0;
                state = candidate;
                iterations += 1;
                progress(iterations, next);
                let small = step_size(&state, &dl, &ds);
                let Some((b, c, p)) = assembled else {
                    break;
                };
                blocks = b;
                current = c;
                pixel_costs = p;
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
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e16 {
                    converged = true;
                    break;
                }
            }
        }
    }
    Ok(Fitted {
        state,
        pixel_costs,
        iterations,
        converged,
    })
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
