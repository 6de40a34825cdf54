//! The sampling loop of the robust estimator: minimal samples, early rejection, MSAC scoring,
//! local optimization of every so-far-the-best hypothesis, and the adaptive (and PROSAC)
//! stopping rule (see [`super`] for the whole method).

use nalgebra::Vector2;

use crate::error::{Error, Rejections, Result};
use crate::interrupt::{Interrupt, Throttle};

use super::lo;
use super::model::{self, Plausible, Rejection};
use super::options::{RobustOptions, DEFAULT_F_RANGE_RADII, PROSAC_MIN_SET};
use super::sampler::{Sampler, SAMPLE_SIZE};
use super::scoring::{msac, Hypothesis, Score};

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

/// What the sampling loop found.
pub(crate) struct Search {
    /// The best hypothesis.
    pub best: Hypothesis,
    /// Samples drawn.
    pub samples: usize,
    /// Samples refused by cause, and scored.
    pub rejections: Rejections,
    /// Local optimizations run.
    pub local_optimizations: usize,
    /// The focal range of the plausibility test, pixels.
    pub f_range: (f64, f64),
}

/// Samples needed for `confidence` with `inliers` of `n` points.
pub(super) fn needed(inliers: usize, n: usize, confidence: f64) -> usize {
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

/// The default plausible focal lengths: [`DEFAULT_F_RANGE_RADII`] times the RMS distance of
/// the image points from the principal point (at least 1 px).
pub(super) fn default_f_range(image: &[Vector2<f64>], pp: &Vector2<f64>) -> (f64, f64) {
    let n = image.len() as f64;
    let r = (image.iter().map(|q| (q - pp).norm_squared()).sum::<f64>() / n)
        .sqrt()
        .max(1.0);
    (DEFAULT_F_RANGE_RADII.0 * r, DEFAULT_F_RANGE_RADII.1 * r)
}

/// The sampling loop on plane coordinates.
pub(crate) fn search(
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
        fix_alpha: opts.estimate.alpha.known(),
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
            samples: iterations,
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
