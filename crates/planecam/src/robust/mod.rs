//! Robust estimation (beyond the paper): f, alpha, R and t from correspondences with outliers.
//!
//! LO-MSAC around the paper's four-point solver, in small pieces (as PoseLib's and
//! kornia-rs's RANSAC):
//!
//! - [`sampler`]: minimal samples of four points, uniform or PROSAC-ordered by caller scores;
//! - [`model`]: the camera of a sample, with **early rejection** before any point is scored:
//!   collinear samples and samples whose points cannot all lie in front of one camera (an
//!   orientation test before the homography), then a degenerate eq. (11), no real solution of
//!   eq. (10), f or alpha outside a plausible range;
//! - [`scoring`]: MSAC, the truncated quadratic cost of the reprojection errors in pixels;
//! - [`lo`]: local optimization of every so-far-the-best hypothesis by iteratively
//!   reweighted refits on its inliers.
//!
//! The loop stops when the probability of having drawn at least one all-inlier sample reaches
//! `confidence` (the standard bound k = log(1 - confidence) / log(1 - w^4), w the best inlier
//! ratio so far; Fischler & Bolles 1981) or at `max_iterations`. The final model is the
//! maximum-likelihood estimate ([`crate::estimate`]) on the inliers, with its covariance; the
//! inliers are then re-selected with that model and the estimate repeated while more than 1 %
//! of them change (at most [`FINAL_ROUNDS`] times); the reported inliers are the points the
//! final estimate used. With PROSAC the loop also stops when the
//! same bound holds within the set of best-ranked points the samples are drawn from (PROSAC's
//! maximality criterion; the non-randomness test is replaced by `min_inliers` and
//! [`PROSAC_MIN_SET`]).
//!
//! Deterministic: one seed, the crate's portable generator, one thread; the same input and
//! seed give the same bits.

pub mod lo;
pub mod model;
pub mod sampler;
pub mod scoring;

use nalgebra::{Vector2, Vector3};

use crate::checks::check_inputs;
pub use crate::error::Rejections;
use crate::error::{Arg, Error, Result};
use crate::estimate::{
    estimate_3d_interruptible, estimate_interruptible, Estimate, EstimateOptions,
};
use crate::interrupt::{Interrupt, Never, Throttle};
use crate::plane::PlaneFrame;

use model::{Plausible, Rejection};
use sampler::{Sampler, SAMPLE_SIZE};
use scoring::{inlier_mask, msac, Hypothesis, Score};

/// Default inlier threshold on the reprojection error, pixels (OpenCV's default
/// `ransacReprojThreshold`; about 3 sigma for 1 px Gaussian noise).
pub const DEFAULT_THRESHOLD: f64 = 3.0;
/// Default success probability of the adaptive stopping.
pub const DEFAULT_CONFIDENCE: f64 = 0.9999;
/// Default sample limit: enough for 90 % outliers at the default confidence (which needs
/// about 92 000 samples).
pub const DEFAULT_MAX_ITERATIONS: usize = 100_000;
/// Default plausible aspect ratios alpha = fy / fx.
pub const DEFAULT_ALPHA_RANGE: (f64, f64) = (0.5, 2.0);
/// The default plausible focal lengths, in units of the RMS distance of the image points from
/// the principal point: from a 170 degree to a 1.1 degree field of view over that radius.
pub const DEFAULT_F_RANGE_RADII: (f64, f64) = (0.1, 100.0);
/// Default least number of inliers of a model (at most the number of points).
pub const DEFAULT_MIN_INLIERS: usize = 8;
/// PROSAC's own stopping rule applies once the samples are drawn from at least this many
/// best-ranked points (or all): a handful of top-ranked points agreeing with a model is no
/// evidence against a wrong ranking (a stand-in for the paper's non-randomness test).
pub const PROSAC_MIN_SET: usize = 50;
/// At most this many final estimates with re-selected inliers.
pub const FINAL_ROUNDS: usize = 3;
/// The inliers are re-selected with the final estimate and it is repeated only when more
/// than 1 / FINAL_CHANGE_DIVISOR of them change: a few points at the threshold move the
/// maximum-likelihood estimate by far less than its standard deviation, and each round costs
/// a full estimate.
pub const FINAL_CHANGE_DIVISOR: usize = 100;

/// Options of [`estimate_robust`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    /// Inlier threshold on the reprojection error, pixels (> 0).
    pub threshold: f64,
    /// Success probability of the adaptive stopping, in (0, 1).
    pub confidence: f64,
    /// The largest number of samples drawn (>= 1).
    pub max_iterations: usize,
    /// The seed of the sampler.
    pub seed: u64,
    /// Plausible focal lengths [lo, hi] in pixels; `None`: [`DEFAULT_F_RANGE_RADII`] times the
    /// RMS distance of the image points from the principal point.
    pub f_range: Option<(f64, f64)>,
    /// Plausible aspect ratios (ignored with `estimate.fix_alpha`).
    pub alpha_range: (f64, f64),
    /// The least number of inliers a model must have (capped at the number of points).
    pub min_inliers: usize,
    /// Local optimization of each so-far-the-best hypothesis.
    pub local_optimization: bool,
    /// Options of the final maximum-likelihood estimate (fix_alpha, sigma, iterations,
    /// tolerances); `fix_alpha` applies to the samples too.
    pub estimate: EstimateOptions,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            threshold: DEFAULT_THRESHOLD,
            confidence: DEFAULT_CONFIDENCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            seed: 0,
            f_range: None,
            alpha_range: DEFAULT_ALPHA_RANGE,
            min_inliers: DEFAULT_MIN_INLIERS,
            local_optimization: true,
            estimate: EstimateOptions::default(),
        }
    }
}

fn check_finite_scores(scores: &[f64]) -> Result<()> {
    match scores.iter().position(|s| !s.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            arg: Arg::Scores,
            index,
            what: if scores[index].is_nan() {
                "NaN"
            } else {
                "infinite"
            },
        }),
    }
}

fn invalid(arg: Arg, problem: String) -> Error {
    Error::InvalidValue { arg, problem }
}

fn check_range(arg: Arg, (lo, hi): (f64, f64)) -> Result<()> {
    if lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi {
        Ok(())
    } else {
        Err(invalid(
            arg,
            format!("must be two finite numbers 0 < lo <= hi; got ({lo}, {hi})"),
        ))
    }
}

impl RobustOptions {
    fn check(&self, n: usize, scores: Option<&[f64]>) -> Result<()> {
        let t = self.threshold;
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                Arg::Threshold,
                format!("must be a positive finite number of pixels; got {t}"),
            ));
        }
        let c = self.confidence;
        if !(c > 0.0 && c < 1.0) {
            return Err(invalid(
                Arg::Confidence,
                format!("must be a probability strictly between 0 and 1; got {c}"),
            ));
        }
        if self.max_iterations == 0 {
            return Err(invalid(Arg::MaxIterations, "must be at least 1".into()));
        }
        if self.min_inliers < SAMPLE_SIZE {
            return Err(invalid(
                Arg::MinInliers,
                format!("must be at least 4; got {}", self.min_inliers),
            ));
        }
        if let Some(r) = self.f_range {
            check_range(Arg::FRange, r)?;
        }
        check_range(Arg::AlphaRange, self.alpha_range)?;
        if let Some(s) = scores {
            if s.len() != n {
                return Err(invalid(
                    Arg::Scores,
                    format!("must have one score per point ({n}); got {}", s.len()),
                ));
            }
            check_finite_scores(s)?;
        }
        Ok(())
    }
}

/// Counts one refused sample by its cause.
impl Rejections {
    fn count(&mut self, r: Rejection) {
        match r {
            Rejection::Collinear => self.collinear += 1,
            Rejection::BehindCamera => self.behind_camera += 1,
            Rejection::Degenerate => self.degenerate += 1,
            Rejection::NoRealSolution => self.no_real_solution += 1,
            Rejection::FocalRange => self.f_range += 1,
            Rejection::AspectRange => self.alpha_range += 1,
        }
    }
}

/// The result of [`estimate_robust`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustEstimate {
    /// The maximum-likelihood estimate on the inliers (its reprojection error and covariance
    /// are over the inliers).
    pub estimate: Estimate,
    /// Per input point: the points the final estimate used (within the threshold of the
    /// local-optimized model, or of the previous estimate when more than 1 % changed).
    pub inliers: Vec<bool>,
    pub n_inliers: usize,
    /// Samples drawn.
    pub iterations: usize,
    /// Samples refused by cause, and scored.
    pub rejections: Rejections,
    /// Local optimizations run.
    pub local_optimizations: usize,
    /// The focal range used for the plausibility test, pixels.
    pub f_range: (f64, f64),
}

/// What the sampling loop found.
struct Search {
    best: Hypothesis,
    iterations: usize,
    rejections: Rejections,
    local_optimizations: usize,
    f_range: (f64, f64),
}

/// Samples needed for `confidence` with `inliers` of `n` points.
fn needed(inliers: usize, n: usize, confidence: f64) -> usize {
    let w = inliers as f64 / n as f64;
    let p = w.powi(SAMPLE_SIZE as i32);
    if p >= 1.0 {
        return 0;
    }
    let k = (1.0 - confidence).ln() / (-p).ln_1p();
    if k.is_finite() && k >= 0.0 {
        k.ceil().min(usize::MAX as f64 / 2.0) as usize
    } else {
        usize::MAX
    }
}

fn default_f_range(image: &[Vector2<f64>], pp: &Vector2<f64>) -> (f64, f64) {
    let n = image.len() as f64;
    let r = (image.iter().map(|q| (q - pp).norm_squared()).sum::<f64>() / n)
        .sqrt()
        .max(1.0);
    (DEFAULT_F_RANGE_RADII.0 * r, DEFAULT_F_RANGE_RADII.1 * r)
}

/// The sampling loop on plane coordinates.
fn search(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<Search> {
    let mut throttle = Throttle::new(interrupt);
    let n = object.len();
    let f_range = opts.f_range.unwrap_or_else(|| default_f_range(image, &pp));
    let plausible = Plausible {
        pp,
        f_range,
        alpha_range: opts.alpha_range,
        fix_alpha: opts.estimate.fix_alpha,
        degeneracy_tol: opts.estimate.solve.degeneracy_tol,
    };
    let t2 = opts.threshold * opts.threshold;
    let min_inliers = opts.min_inliers.min(n);
    let mut sampler = Sampler::new(opts.seed, n, scores);
    let mut rejections = Rejections::default();
    let mut best: Option<(Hypothesis, Score)> = None;
    let mut ws = lo::Workspace::default();
    let mut local_optimizations = 0;
    let mut limit = opts.max_iterations;
    let mut idx = [0usize; SAMPLE_SIZE];
    let mut iterations = 0;
    // PROSAC's maximality: the best model's inliers among the n best-ranked points, which the
    // samples are drawn from (Chum & Matas 2005, section 2.2).
    let mut ranked_inliers: Vec<bool> = Vec::new();
    let (mut counted, mut inliers_in_set) = (0usize, 0usize);
    while iterations < limit {
        // Ctrl-C: asked every 256 samples (a clock read per sample would cost a few percent).
        if iterations % 256 == 0 {
            throttle.check()?;
        }
        if let (Some((_, set)), false) = (sampler.drawing_set(), ranked_inliers.is_empty()) {
            while counted < set {
                inliers_in_set += usize::from(ranked_inliers[counted]);
                counted += 1;
            }
            if inliers_in_set >= min_inliers
                && set >= PROSAC_MIN_SET.min(n)
                && iterations >= needed(inliers_in_set, set, opts.confidence)
            {
                break;
            }
        }
        iterations += 1;
        sampler.next(&mut idx);
        let o = idx.map(|i| object[i]);
        let q = idx.map(|i| image[i]);
        let h = match model::minimal(&o, &q, &plausible) {
            Ok(h) => h,
            Err(r) => {
                rejections.count(r);
                continue;
            }
        };
        rejections.scored += 1;
        let bound = best.as_ref().map_or(f64::INFINITY, |(_, s)| s.cost);
        let Some(score) = msac(&h, object, image, t2, bound) else {
            continue;
        };
        if !(score.cost < bound) {
            continue;
        }
        let (h, score) = if opts.local_optimization && score.inliers > SAMPLE_SIZE {
            local_optimizations += 1;
            lo::optimize(h, score, object, image, opts.threshold, &plausible, &mut ws)
        } else {
            (h, score)
        };
        best = Some((h, score));
        if let Some((order, _)) = sampler.drawing_set() {
            ranked_inliers.clear();
            ranked_inliers.extend(order.iter().map(|&i| h.error2(&object[i], &image[i]) < t2));
            (counted, inliers_in_set) = (0, 0);
        }
        if score.inliers >= min_inliers {
            limit = limit.min(needed(score.inliers, n, opts.confidence));
        }
    }
    match best {
        Some((h, s)) if s.inliers >= min_inliers => Ok(Search {
            best: h,
            iterations,
            rejections,
            local_optimizations,
            f_range,
        }),
        other => Err(Error::NoModelFound {
            points: n,
            iterations,
            best_inliers: other.map_or(0, |(_, s)| s.inliers),
            min_inliers,
            threshold: opts.threshold,
            rejections,
        }),
    }
}

/// The final maximum-likelihood estimate on the inliers, re-selecting them with its model
/// until they are stable. `err2(e, i)` is the squared error of point i under estimate e.
fn finish(
    found: Search,
    object_plane: &[Vector2<f64>],
    image: &[Vector2<f64>],
    t2: f64,
    mut run: impl FnMut(&[usize]) -> Result<Estimate>,
    err2: impl Fn(&Estimate, usize) -> f64,
) -> Result<RobustEstimate> {
    let mut mask = Vec::with_capacity(image.len());
    inlier_mask(&found.best, object_plane, image, t2, &mut mask);
    let mut round = 0;
    loop {
        round += 1;
        let selected: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
        let e = run(&selected)?;
        let next: Vec<bool> = (0..image.len()).map(|i| err2(&e, i) < t2).collect();
        let count = next.iter().filter(|&&b| b).count();
        let changed = next.iter().zip(&mask).filter(|(a, b)| a != b).count();
        if changed * FINAL_CHANGE_DIVISOR <= selected.len()
            || round >= FINAL_ROUNDS
            || count < SAMPLE_SIZE
        {
            return Ok(RobustEstimate {
                estimate: e,
                n_inliers: selected.len(),
                inliers: mask,
                iterations: found.iterations,
                rejections: found.rejections,
                local_optimizations: found.local_optimizations,
                f_range: found.f_range,
            });
        }
        mask = next;
    }
}

/// f, alpha (or f alone with `opts.estimate.fix_alpha`), R and t from N >= 4 correspondences
/// of plane points, some of them outliers (see the module docs). `scores` (one per point,
/// higher = more likely correct) switch on PROSAC ordering.
pub fn estimate_robust(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
) -> Result<RobustEstimate> {
    estimate_robust_interruptible(object, image, pp, scores, opts, &Never)
}

/// [`estimate_robust`], asking `interrupt` during the sampling and the final refinement.
pub fn estimate_robust_interruptible(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<RobustEstimate> {
    check_inputs(object, image, &pp)?;
    opts.estimate.solve.check()?;
    opts.check(object.len(), scores)?;
    let world = |p: &Vector2<f64>| Vector3::new(p.x, p.y, 0.0);
    sample_and_finish(
        object,
        object,
        image,
        pp,
        scores,
        opts,
        interrupt,
        world,
        estimate_interruptible,
    )
}

/// [`estimate_robust`] for coplanar 3-D object points in any frame: the plane is fitted to all
/// object points (they are the known model, so they must be coplanar; outliers are in the
/// correspondences), and the final estimate ([`estimate_3d`]) returns the pose in their frame.
pub fn estimate_robust_3d(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
) -> Result<RobustEstimate> {
    estimate_robust_3d_interruptible(object, image, pp, scores, opts, &Never)
}

/// [`estimate_robust_3d`], asking `interrupt` during the sampling and the final refinement.
pub fn estimate_robust_3d_interruptible(
    object: &[Vector3<f64>],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<RobustEstimate> {
    check_inputs(object, image, &pp)?;
    opts.estimate.solve.check()?;
    opts.check(object.len(), scores)?;
    let frame = PlaneFrame::fit(object, opts.estimate.solve.planarity_tol)?;
    let plane: Vec<Vector2<f64>> = object.iter().map(|p| frame.to_plane(p)).collect();
    let world = |p: &Vector3<f64>| *p;
    sample_and_finish(
        &plane,
        object,
        image,
        pp,
        scores,
        opts,
        interrupt,
        world,
        estimate_3d_interruptible,
    )
}

/// The sampling on plane coordinates `plane`, then the final estimate on the inliers of the
/// points as given (`object`, through `final_estimate`), re-selecting the inliers with the
/// final camera (distortion included) at the points' world positions (`world`).
#[allow(clippy::too_many_arguments)]
fn sample_and_finish<P: Copy>(
    plane: &[Vector2<f64>],
    object: &[P],
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
    world: impl Fn(&P) -> Vector3<f64>,
    final_estimate: impl Fn(
        &[P],
        &[Vector2<f64>],
        Vector2<f64>,
        &EstimateOptions,
        &dyn Interrupt,
    ) -> Result<Estimate>,
) -> Result<RobustEstimate> {
    let found = search(plane, image, pp, scores, opts, interrupt)?;
    let t2 = opts.threshold * opts.threshold;
    let (mut so, mut si) = (Vec::new(), Vec::new());
    finish(
        found,
        plane,
        image,
        t2,
        |sel| {
            so.clear();
            si.clear();
            so.extend(sel.iter().map(|&i| object[i]));
            si.extend(sel.iter().map(|&i| image[i]));
            final_estimate(&so, &si, pp, &opts.estimate, interrupt)
        },
        |e, i| {
            e.camera()
                .project(&(e.rotation * world(&object[i]) + e.translation))
                .map_or(f64::INFINITY, |uv| (uv - image[i]).norm_squared())
        },
    )
}
