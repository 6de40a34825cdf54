//! The fit of a single view from its start: maximum likelihood with the parameters under a
//! prior held (pass 1), then, where some are under a prior, maximum a posteriori re-estimating
//! the pixel noise that weighs the data against the priors until it settles; and the fallback
//! to the start when the refinement runs out of valid cameras.

use super::noise::{noise, NOISE_FLOOR};
use super::options::EstimateOptions;
use crate::camera::Camera;
use crate::error::{Degeneracy, Error, Result};
use crate::interrupt::Interrupt;
use crate::observations::Elements;
use crate::refine::{
    covariance, refine_interruptible, Mode, Modes, Pose, Problem, Refined, ViewData,
};

/// With lines or circles, each pass stops when its step is below this part of the parameters'
/// standard deviation ([`Problem::with_std_tolerance`], as the calibration does): far below
/// what the data resolve, and it saves the last few steps of each pass, each a pass over the
/// foot points (on pitch frames the answer moves by at most 1.3e-3 of its std). Points alone
/// converge to rounding as before: there a step costs little, and on a slowly converging
/// fit (unmodelled distortion) the tolerance moved f by up to 0.035 of its std.
const STD_TOLERANCE: f64 = 1e-3;

/// What the fit found.
pub(crate) struct Fitted {
    /// The camera at the solution.
    pub camera: Camera,
    /// The pose at the solution.
    pub pose: Pose,
    /// The pixel cost at the solution, px^2.
    pub cost: f64,
    /// The pixel noise: given, or estimated (`None` without a degree of freedom).
    pub sigma: Option<f64>,
    /// Accepted refinement steps, over all passes.
    pub iterations: usize,
    /// Whether the last refinement converged.
    pub converged: bool,
    /// The last refinement, whose normal equations give the covariance when nothing is under
    /// a prior.
    pub last: Option<Refined>,
    /// The modes of pass 1 (the parameters under a prior held).
    pub held: Modes,
}

/// Refines from `camera` and `pose` with `modes` (see the module docs).
pub(crate) fn fit(
    views: &[ViewData<'_>],
    elements: &[Elements],
    (camera, pose): (Camera, Pose),
    modes: Modes,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Fitted> {
    let has_prior = modes.0.iter().any(Mode::has_prior);
    let mut camera = camera;
    let mut pose = pose;
    let (mut iterations, mut converged) = (0, true);
    let mut last: Option<Refined> = None;
    // Refines (unless told not to) and returns the pixel cost at the result and whether `last`
    // is now this refinement.
    let mut run = |problem: &Problem<'_>,
                   camera: &mut Camera,
                   pose: &mut Pose,
                   last: &mut Option<Refined>|
     -> Result<(f64, bool)> {
        if opts.refine {
            let r =
                refine_interruptible(problem, camera, &[*pose], opts.max_iterations, interrupt)?;
            iterations += r.iterations;
            converged = r.converged;
            if r.pixel_cost.is_finite() {
                *camera = r.camera;
                *pose = r.poses[0];
                let cost = r.pixel_cost;
                *last = Some(r);
                return Ok((cost, true));
            }
        }
        let cost = problem
            .pixel_cost(camera, &[*pose])
            .unwrap_or(f64::INFINITY);
        Ok((cost, false))
    };
    // Pass 1: the parameters under a prior held at their means (the paper's camera when the
    // principal point is known and there is no distortion to estimate). The broad prior on f
    // only keeps f finite: f is free here. alpha under the square-pixel prior starts at its
    // median (1) and is held there, as a free alpha would run off along eq. (11)'s degenerate
    // direction on views of a plane parallel to a camera axis.
    let mut held = Modes(modes.0.map(|m| match m {
        Mode::Prior { .. } => Mode::Fixed,
        Mode::LogPrior { .. } => Mode::Free,
        other => other,
    }));
    if modes.0[1].has_prior() {
        held.0[1] = Mode::Fixed;
    }
    let tolerance = if elements.iter().any(|e| !e.is_empty()) {
        STD_TOLERANCE
    } else {
        0.0
    };
    let first = Problem::new(views, held, 1.0)
        .with_elements(elements)
        .with_std_tolerance(tolerance);
    let mut cost = run(&first, &mut camera, &mut pose, &mut last)?.0;
    // The pixel noise that weighs the data against the priors: given, or estimated.
    let mut sigma = opts.sigma.or_else(|| noise(&first, &camera, cost, None));
    let floor = NOISE_FLOOR;
    if has_prior {
        // Pass 2 and on: maximum a posteriori, re-estimating the noise until it settles.
        for _ in 0..6 {
            // Without a noise estimate (no degree of freedom) the data must win: a negligible
            // pixel noise (1e-3 px) leaves the priors only what the points do not fix.
            let weight = sigma.unwrap_or(1e-3).max(floor);
            let problem = Problem::new(views, modes, weight)
                .with_elements(elements)
                .with_std_tolerance(tolerance);
            let fresh;
            (cost, fresh) = run(&problem, &mut camera, &mut pose, &mut last)?;
            if opts.sigma.is_some() {
                break;
            }
            // From the normal equations this refinement already formed (at the solution, or
            // at the point before its last step, less than `tolerance` of the std away):
            // no pass over the foot points.
            let cov = last
                .as_ref()
                .filter(|_| fresh)
                .and_then(|r| r.covariance(&problem))
                .or_else(|| covariance(&problem, &camera, &[pose]));
            let next = noise(&problem, &camera, cost, cov.as_ref());
            let settled = match (next, sigma) {
                (Some(a), Some(b)) => (a.max(floor) / b.max(floor) - 1.0).abs() < 0.01,
                (None, None) => true,
                _ => false,
            };
            sigma = next;
            if settled {
                break;
            }
        }
    }
    Ok(Fitted {
        camera,
        pose,
        cost,
        sigma,
        iterations,
        converged,
        last,
        held,
    })
}

/// How far the refinement may move f from its start (as a factor either way) before its
/// answer counts as diverged ([`keep_valid`]): far beyond any start's error (the linear
/// starts are within a few per cent on consistent data, a factor 2 to 5 on poor data).
pub(crate) const MAX_F_RATIO: f64 = 100.0;

/// Either a valid camera or a typed error, never garbage: on correspondences that fit no
/// camera the refinement can run to alpha or f at 0 or infinity, or lose points behind the
/// camera. Then the start (`initial`) is returned if it is valid (with a warning), else the
/// error. Returns whether the start was returned (then `converged` is false).
pub(crate) fn keep_valid(
    fitted: &mut Fitted,
    initial: (Camera, Pose),
    views: &[ViewData<'_>],
    elements: &[Elements],
    modes: Modes,
    warnings: &mut Vec<String>,
) -> Result<bool> {
    // A fit that ran f (and with it the distance) off by more than MAX_F_RATIO from its start
    // has walked towards the affine limit of a camera at infinity: inconsistent observations
    // (a mislabelled line) fit there better than anywhere, and the numbers are garbage.
    let f0 = initial.0.intrinsics.f;
    let valid = |camera: &Camera, pose: &Pose, cost: f64| {
        let k = &camera.intrinsics;
        cost.is_finite()
            && k.f.is_normal()
            && k.f > 0.0
            && (f0 <= 0.0 || !f0.is_finite() || (k.f / f0 < MAX_F_RATIO && f0 / k.f < MAX_F_RATIO))
            && k.alpha.is_normal()
            && (1e-6..=1e6).contains(&k.alpha)
            && pose.translation.iter().all(|v| v.is_finite())
            && camera.params().iter().all(|v| v.is_finite())
    };
    if !valid(&fitted.camera, &fitted.pose, fitted.cost) {
        let (c0, p0) = initial;
        let cost0 = Problem::new(views, modes, 1.0)
            .with_elements(elements)
            .pixel_cost(&c0, &[p0])
            .unwrap_or(f64::INFINITY);
        if !valid(&c0, &p0, cost0) {
            return Err(Error::Degenerate(Degeneracy::NoConsistentCamera));
        }
        warnings.push(
            "the refinement ran out of valid cameras (f or alpha at 0 or infinity, f moved more than 100 times from its start, or points behind the camera): the start is returned, unrefined; the correspondences may not come from one camera (a mislabelled element? try estimate_robust)".into(),
        );
        (fitted.camera, fitted.pose, fitted.cost) = (c0, p0, cost0);
        fitted.converged = false;
        return Ok(true);
    }
    Ok(false)
}
