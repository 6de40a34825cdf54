//! [`super::estimate_robust`] for a sports field ([`ObjectPoints::Field`]): each plane point,
//! each line, each circle and each point off the plane is one **element**, an inlier or an
//! outlier as a whole (a mislabelled line is wrong in all of its pixels at once).
//!
//! - **Minimal samples** of four elements among those that constrain the plane's homography
//!   by two rows each: the plane points and the lines on the plane (l_image ~ H^-T l_plane,
//!   the image line fitted to the line's pixels). A sample of four points goes through the
//!   four-point path of [`super::model::minimal`] (with its orientation test); any other
//!   through the joint normalised DLT of points and lines
//!   ([`crate::solvers::dlt_lines::homography_points_lines_about`]; Dubrofsky & Woodham 2008).
//!   The camera from H as for points ([`super::model::camera_from_homography`]: eq. 10, or f
//!   alone with alpha known under the square-pixel prior or fixed; the principal point at its
//!   prior mean), through the correspondences the sample implies (its points, and each line's
//!   end pixels with their plane points under H^-1), and the same plausibility tests.
//! - **Scoring** (MSAC over elements, Torr & Zisserman 2000): the error of a point is its
//!   reprojection error, that of a line or a circle the RMS distance of its pixels to the
//!   projected curve; an element is an inlier when its error is below `threshold`, and costs
//!   min(e^2, T^2). Everything on the plane (points, lines, circles) is projected by the
//!   sample's homography H itself (eight parameters, exact for an exact sample), not by the
//!   camera made from it: with the principal point at its prior mean and square pixels that
//!   camera has seven, and where the true principal point is off the centre by tens of pixels
//!   (broadcast zooms, f of thousands of pixels) its image of the plane misses by more than
//!   the threshold. A line's image is H^-T l, a circle's point c + r (cos s, sin s) maps by H
//!   and its foot point is found by Gauss-Newton in s. Lines and points off the plane need
//!   the camera (as for points, the camera of H). Circles, lines off the plane and points off
//!   the plane never enter a sample, but are scored and masked like the others.
//! - **Local optimisation** of every so-far-the-best hypothesis: refits of the homography to
//!   all its inlier points and plane lines within shrinking radii
//!   ([`super::lo::LO_THRESHOLD_MULTIPLIERS`]), each kept if it scores better; then the full
//!   estimate on the elements within the widest radius, scored with its camera (distortion
//!   included), kept if better (LO with the full model, as Lebeda, Matas & Chum 2012 suggest
//!   for non-minimal models).
//! - **The final estimate** ([`crate::estimate`]) on the inlier elements; they are then
//!   re-selected with its camera (distortion included, curves by their foot points) and the
//!   estimate repeated while more than 1 % of them change (at most [`super::FINAL_ROUNDS`]).
//!
//! The least consensus: `min_inliers` elements, capped at the larger of five (a minimal
//! sample and one more) and half of the elements, and at their number: a frame of six lines
//! with one mislabelled still has a model with the default of eight.

use nalgebra::Vector2;

use crate::camera::check_principal_point;
use crate::error::{Arg, Error, Rejections, Result};
use crate::estimate::estimate;
use crate::estimate::field::check_field;
use crate::interrupt::{Interrupt, Throttle};
use crate::observations::{Elements, ObjectPoints};
use crate::solvers::dlt_lines::MIN_ELEMENTS;

use super::field_elements::{score, Field, FieldHypothesis};
use super::lo::LO_THRESHOLD_MULTIPLIERS;
use super::model::{Plausible, Rejection};
use super::options::RobustOptions;
use super::options::{FINAL_CHANGE_DIVISOR, FINAL_ROUNDS};
use super::result::RobustEstimate;
use super::sampler::{every_sample, Sampler, SAMPLE_SIZE};
use super::scoring::Score;
use super::search::{default_f_range, needed};

/// Samples between two questions to the interrupt (a field sample costs a few microseconds).
const INTERRUPT_EVERY: usize = 16;

/// With at most this many samples of four (25 elements give 12 650), each is tried once
/// in a seeded order rather than drawn at random.
pub const EVERY_SAMPLE_LIMIT: usize = 20_000;

/// Local optimisation: refits to the inlier points and plane lines within shrinking radii.
fn optimize(
    field: &Field<'_>,
    mut best: (FieldHypothesis, Score, usize),
    t2: f64,
    plausible: &Plausible,
    e2: &mut Vec<f64>,
) -> (FieldHypothesis, Score, usize) {
    let mut current = best.0;
    for mult in LO_THRESHOLD_MULTIPLIERS {
        let c2 = t2 * mult * mult;
        field.errors2(&current, e2);
        let within = field.sampleable.iter().filter(|&&s| e2[field.flat(s)] < c2);
        if within.clone().count() <= SAMPLE_SIZE {
            break;
        }
        let Ok(h) = field.hypothesis(within.copied(), plausible) else {
            continue;
        };
        current = h;
        field.errors2(&h, e2);
        let (s, n) = score(field, e2, t2);
        if s.cost < best.1.cost {
            best = (h, s, n);
        }
    }
    best
}

/// The last step of the local optimisation: the full estimate (distortion and the principal
/// point as the options say) on the elements within the widest radius of the local
/// optimisation of the best hypothesis (squared errors `e2`), repeated on those within it of
/// the new camera while they grow (at most [`FINAL_ROUNDS`] estimates), and every element's
/// squared error under the last; `None` when there are too few of them or the estimate fails. A pinhole
/// homography misses a line near the border of a zoomed, distorted frame by several pixels,
/// so that its consensus alone may stay below `min_inliers`; the estimate, with the lens,
/// fits it.
fn refit(
    field: &Field<'_>,
    e2: &[f64],
    t2: f64,
    pp: Vector2<f64>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<Option<Vec<f64>>> {
    let c2 = t2 * LO_THRESHOLD_MULTIPLIERS[0].powi(2);
    let mut mask: Vec<bool> = e2.iter().map(|&e| e < c2).collect();
    let mut out = None;
    for _ in 0..FINAL_ROUNDS {
        let usable = field.sampleable.iter().filter(|&&s| mask[field.flat(s)]);
        if usable.count() < SAMPLE_SIZE {
            break;
        }
        let (p, q, sel) = selected(field, &mask);
        let object = ObjectPoints::Field {
            points: &p,
            elements: &sel,
        };
        let errors = match estimate(object, &q, pp, &opts.estimate, interrupt) {
            Ok(e) => field.errors2_of(&e),
            Err(Error::Interrupted) => return Err(Error::Interrupted),
            Err(_) => break,
        };
        // Again while the radius takes in more (an element the homography's extrapolation
        // missed, fitted once the lens is).
        let next: Vec<bool> = errors.iter().map(|&e| e < c2).collect();
        let grew = next.iter().zip(&mask).any(|(&a, &b)| a && !b);
        out = Some(errors);
        if !grew {
            break;
        }
        mask = next;
    }
    Ok(out)
}

/// The elements whose flag in `mask` (flat order) is set: plane points, their pixels and the
/// other elements.
fn selected(field: &Field<'_>, mask: &[bool]) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>, Elements) {
    let np = field.points.len();
    let (nl, nc) = (field.el.lines.len(), field.el.circles.len());
    let pick = |offset: usize, n: usize| (0..n).filter(move |&i| mask[offset + i]);
    let el = field.el;
    (
        pick(0, np).map(|i| field.points[i]).collect(),
        pick(0, np).map(|i| field.image[i]).collect(),
        Elements {
            lines: pick(np, nl).map(|i| el.lines[i].clone()).collect(),
            circles: pick(np + nl, nc).map(|i| el.circles[i].clone()).collect(),
            off_plane: pick(np + nl + nc, el.off_plane.len())
                .map(|i| el.off_plane[i])
                .collect(),
            off_plane_image: pick(np + nl + nc, el.off_plane.len())
                .map(|i| el.off_plane_image[i])
                .collect(),
        },
    )
}

/// Counts one refused sample by its cause.
fn count(r: &mut Rejections, why: Rejection) {
    match why {
        Rejection::Collinear => r.collinear += 1,
        Rejection::BehindCamera => r.behind_camera += 1,
        Rejection::Degenerate => r.degenerate += 1,
        Rejection::NoRealSolution => r.no_real_solution += 1,
        Rejection::FocalRange => r.f_range += 1,
        Rejection::AspectRange => r.alpha_range += 1,
    }
}

/// [`super::estimate_robust`] of a field (see the module docs).
pub(crate) fn estimate_robust_field(
    points: &[Vector2<f64>],
    image: &[Vector2<f64>],
    el: &Elements,
    pp: Vector2<f64>,
    scores: Option<&[f64]>,
    opts: &RobustOptions,
    interrupt: &dyn Interrupt,
) -> Result<RobustEstimate> {
    check_principal_point(&pp)?;
    opts.estimate.solve.check()?;
    opts.estimate.check()?;
    check_field(points, image, el)?;
    if scores.is_some() {
        return Err(Error::InvalidValue {
            arg: Arg::Scores,
            problem: "are taken for points only: leave scores out with lines, circles or \
                      off_plane"
                .into(),
        });
    }
    let field = Field::new(points, image, el);
    let n = field.len();
    opts.check(n, None)?;
    let n_s = field.sampleable.len();
    if n_s < MIN_ELEMENTS {
        return Err(Error::TooFewElements {
            points: points.len(),
            lines: n_s - points.len(),
            needed: MIN_ELEMENTS,
        });
    }
    let all_pixels: Vec<Vector2<f64>> = image
        .iter()
        .chain(el.lines.iter().flat_map(|l| &l.pixels))
        .chain(el.circles.iter().flat_map(|c| &c.pixels))
        .chain(&el.off_plane_image)
        .copied()
        .collect();
    let f_range = opts
        .f_range
        .unwrap_or_else(|| default_f_range(&all_pixels, &pp));
    let plausible = Plausible {
        pp,
        f_range,
        alpha_range: opts.alpha_range,
        fix_alpha: opts.estimate.alpha.known(),
        degeneracy_tol: opts.estimate.solve.degeneracy_tol,
    };
    let t2 = opts.threshold * opts.threshold;
    let min_inliers = opts
        .min_inliers
        .min((SAMPLE_SIZE + 1).max(n.div_ceil(2)))
        .min(n);
    let mut throttle = Throttle::new(interrupt);
    // Few elements: every sample once, in a seeded order; else uniform draws.
    let listed = every_sample(opts.seed, n_s, EVERY_SAMPLE_LIMIT.min(opts.max_iterations));
    let mut sampler = Sampler::new(opts.seed, n_s, None);
    let mut rejections = Rejections::default();
    // The best so far: its score, inliers among the sampleable elements, and every
    // element's squared error.
    let mut best: Option<(Score, usize, Vec<f64>)> = None;
    let mut best_sample = f64::INFINITY;
    let t2_wide = t2 * LO_THRESHOLD_MULTIPLIERS[0].powi(2);
    let (mut local_optimizations, mut samples) = (0, 0);
    let total = listed.as_ref().map_or(opts.max_iterations, Vec::len);
    // The adaptive bound counts the samples that made a hypothesis or were refused as
    // implausible: a degenerate sample (three parallel pitch lines, common) says nothing of
    // the inlier ratio, and counting it would stop the search before an all-inlier sample in
    // general position was likely drawn.
    let mut limit = total;
    let mut idx = [0usize; SAMPLE_SIZE];
    let mut e2 = Vec::with_capacity(n);
    let informative = |r: &Rejections, samples: usize| samples - r.degenerate - r.collinear;
    while samples < total && informative(&rejections, samples) < limit {
        if samples % INTERRUPT_EVERY == 0 {
            throttle.check()?;
        }
        match &listed {
            Some(all) => idx = all[samples],
            None => sampler.next(&mut idx),
        }
        samples += 1;
        let h = match field.hypothesis(idx.iter().map(|&i| field.sampleable[i]), &plausible) {
            Ok(h) => h,
            Err(why) => {
                count(&mut rejections, why);
                continue;
            }
        };
        rejections.scored += 1;
        field.errors2(&h, &mut e2);
        // The local optimisation runs on every so-far-the-best sample, by the sample's own
        // score within the local optimisation's widest radius: a pinhole homography misses
        // correct elements of a distorted frame by up to several thresholds, so its score at
        // the threshold ranks samples poorly; and a refit, lens included, scores better than
        // any sample, so that comparing samples with it would shut out a better sample found
        // after a wrong refit.
        let (wide, _) = score(&field, &e2, t2_wide);
        if !(wide.cost < best_sample) {
            continue;
        }
        best_sample = wide.cost;
        let (s, inl) = score(&field, &e2, t2);
        let mut found = (s, inl, e2.clone());
        if opts.local_optimization {
            local_optimizations += 1;
            if inl > SAMPLE_SIZE {
                let (h, s, inl) = optimize(&field, (h, s, inl), t2, &plausible, &mut e2);
                field.errors2(&h, &mut e2);
                found = (s, inl, e2.clone());
            }
            if let Some(full) = refit(&field, &found.2, t2, pp, opts, interrupt)? {
                let (s, inl) = score(&field, &full, t2);
                if s.cost < found.0.cost {
                    found = (s, inl, full);
                }
            }
        }
        if best.as_ref().is_some_and(|b| b.0.cost <= found.0.cost) {
            continue;
        }
        if found.0.inliers >= min_inliers {
            limit = limit.min(needed(found.1, n_s, opts.confidence));
        }
        best = Some(found);
    }
    let mut mask: Vec<bool> = match best {
        Some(b) if b.0.inliers >= min_inliers => b.2.iter().map(|&e| e < t2).collect(),
        other => {
            return Err(Error::NoModelFound {
                points: n,
                iterations: samples,
                best_inliers: other.map_or(0, |b| b.0.inliers),
                min_inliers,
                threshold: opts.threshold,
                rejections,
            })
        }
    };
    let mut round = 0;
    loop {
        round += 1;
        let (p, q, sel) = selected(&field, &mask);
        let object = ObjectPoints::Field {
            points: &p,
            elements: &sel,
        };
        let e = estimate(object, &q, pp, &opts.estimate, interrupt)?;
        let next: Vec<bool> = field.errors2_of(&e).iter().map(|&e| e < t2).collect();
        let used = mask.iter().filter(|&&b| b).count();
        let changed = next.iter().zip(&mask).filter(|(a, b)| a != b).count();
        let sampleable = field.sampleable.iter().filter(|&&s| next[field.flat(s)]);
        if changed * FINAL_CHANGE_DIVISOR <= used
            || round >= FINAL_ROUNDS
            || sampleable.count() < SAMPLE_SIZE
        {
            let np = points.len();
            let (nl, nc) = (el.lines.len(), el.circles.len());
            return Ok(RobustEstimate {
                estimate: e,
                inliers: mask[..np].to_vec(),
                inlier_lines: mask[np..np + nl].to_vec(),
                inlier_circles: mask[np + nl..np + nl + nc].to_vec(),
                inlier_off_plane: mask[np + nl + nc..].to_vec(),
                n_inliers: used,
                samples,
                rejections,
                local_optimizations,
                f_range,
            });
        }
        mask = next;
    }
}
