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
//!   reweighted refits on its inliers;
//! - [`field`]: the same for a sports field, over elements (points, lines, circles, points off
//!   the plane), each an inlier or an outlier as a whole.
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

pub mod field;
mod field_elements;
pub mod lo;
pub mod model;
pub mod options;
pub mod result;
pub mod sampler;
pub mod scoring;
pub mod search;

use nalgebra::{Vector2, Vector3};

use crate::checks::check_inputs;
pub use crate::error::Rejections;
use crate::error::Result;
use crate::estimate::{estimate, Estimate, EstimateOptions};
use crate::interrupt::Interrupt;
use crate::observations::ObjectPoints;
use crate::plane::PlaneFrame;

pub use options::{
    RobustOptions, DEFAULT_ALPHA_RANGE, DEFAULT_CONFIDENCE, DEFAULT_F_RANGE_RADII,
    DEFAULT_MAX_ITERATIONS, DEFAULT_MIN_INLIERS, DEFAULT_THRESHOLD, FINAL_CHANGE_DIVISOR,
    FINAL_ROUNDS, PROSAC_MIN_SET,
};
pub use result::RobustEstimate;
use sampler::SAMPLE_SIZE;
use scoring::inlier_mask;
use search::{search, Search};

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
                inlier_lines: Vec::new(),
                inlier_circles: Vec::new(),
                inlier_off_plane: Vec::new(),
                samples: found.samples,
                rejections: found.rejections,
                local_optimizations: found.local_optimizations,
                f_range: found.f_range,
            });
        }
        mask = next;
    }
}

/// f, alpha (or f alone with `opts.estimate.alpha` fixed), R and t from N >= 4 correspondences,
/// some of them outliers (see the module docs). `scores` (one per point, higher = more likely
/// correct) switch on PROSAC ordering. `interrupt` is asked during the sampling and the final
/// refinement (pass [`crate::interrupt::Never`] when there is no way to stop).
///
/// - [`ObjectPoints::Plane`]: plane coordinates (the world plane z = 0);
/// - [`ObjectPoints::Space`]: coplanar 3-D points in any frame: the plane is fitted to all
///   object points (they are the known model, so they must be coplanar; outliers are in the
///   correspondences), and the final estimate returns the pose in their frame;
/// - [`ObjectPoints::Field`]: plane points with lines, circles and points off the plane, each
///   one element, an inlier or an outlier as a whole ([`field`]: samples of four points or
///   plane lines, every element scored; the masks in [`RobustEstimate::inlier_lines`],
///   [`RobustEstimate::inlier_circles`], [`RobustEstimate::inlier_off_plane`]; `scores` are
///   refused).
pub fn estimate_robust<'a>(
    object: impl Into<ObjectPoints<'a>>,
    image: &[Vector2<f64>],
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<RobustEstimate> {
    match object.into() {
        ObjectPoints::Field { points, elements } if elements.is_empty() => {
            estimate_robust(points, image, pp, scores, opts, interrupt)
        }
        ObjectPoints::Field { points, elements } => {
            field::estimate_robust_field(points, image, elements, pp, scores, opts, interrupt)
        }
        ObjectPoints::Plane(object) => {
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
                |o, i, pp, opts, interrupt| estimate(o, i, pp, opts, interrupt),
            )
        }
        ObjectPoints::Space(object) => {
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
                |o, i, pp, opts, interrupt| estimate(o, i, pp, opts, interrupt),
            )
        }
    }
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
    .map(|mut r| {
        // Fewer points than min_inliers: the search needed all of them (said, not silent).
        if image.len() < opts.min_inliers {
            r.estimate.warnings.push(format!(
                "only {} points, fewer than min_inliers = {}: a camera was accepted only with                  every point an inlier",
                image.len(),
                opts.min_inliers
            ));
        }
        r
    })
}
