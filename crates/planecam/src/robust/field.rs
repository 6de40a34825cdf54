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
//!   projected curve (a line: the image line through its projected ends; a circle: the foot
//!   points of [`crate::refine::curve_rms`]); an element is an inlier when its error is below
//!   `threshold`, and costs min(e^2, T^2). Circles, lines off the plane and points off the
//!   plane never enter a sample, but are scored and masked like the others.
//! - **Local optimisation** of every so-far-the-best hypothesis: refits of the homography to
//!   all its inlier points and plane lines within shrinking radii
//!   ([`super::lo::LO_THRESHOLD_MULTIPLIERS`]), each kept if it scores better.
//! - **The final estimate** ([`crate::estimate`]) on the inlier elements; they are then
//!   re-selected with its camera (distortion included, curves by their foot points) and the
//!   estimate repeated while more than 1 % of them change (at most [`super::FINAL_ROUNDS`]).
//!
//! The least consensus: `min_inliers` elements, capped at the larger of five (a minimal
//! sample and one more) and half of the elements, and at their number: a frame of six lines
//! with one mislabelled still has a model with the default of eight.

use nalgebra::{Vector2, Vector3};

use crate::camera::{check_principal_point, Camera, Distortion};
use crate::error::{Arg, Error, Rejections, Result};
use crate::estimate::field::check_field;
use crate::estimate::{estimate, Estimate};
use crate::homography::apply;
use crate::interrupt::{Interrupt, Throttle};
use crate::observations::{Elements, ObjectPoints};
use crate::refine::{curve_rms, Pose};
use crate::solvers::dlt_lines::{homography_points_lines_about, LineMatch, MIN_ELEMENTS};

use super::lo::LO_THRESHOLD_MULTIPLIERS;
use super::model::{camera_from_homography, minimal, Plausible, Rejection};
use super::options::RobustOptions;
use super::sampler::{Sampler, SAMPLE_SIZE};
use super::scoring::{Hypothesis, Score};
use super::search::{default_f_range, needed};
use super::{RobustEstimate, FINAL_CHANGE_DIVISOR, FINAL_ROUNDS};

/// Samples between two questions to the interrupt (a field sample costs a few microseconds).
const INTERRUPT_EVERY: usize = 16;

/// An element that can enter a minimal sample.
#[derive(Debug, Clone, Copy)]
enum Sampleable {
    Point(usize),
    Line(usize),
}

/// The observations of one field with what the scoring needs prepared once. Elements are
/// numbered points, lines, circles, points off the plane, in that order.
struct Field<'a> {
    points: &'a [Vector2<f64>],
    image: &'a [Vector2<f64>],
    el: &'a Elements,
    /// The circles alone (their foot points under a hypothesis).
    circles: Elements,
    sampleable: Vec<Sampleable>,
}

impl<'a> Field<'a> {
    fn new(points: &'a [Vector2<f64>], image: &'a [Vector2<f64>], el: &'a Elements) -> Self {
        let on_plane = el
            .lines
            .iter()
            .enumerate()
            .filter(|(_, l)| l.a.z == 0.0 && l.b.z == 0.0)
            .map(|(i, _)| Sampleable::Line(i));
        Field {
            points,
            image,
            el,
            circles: Elements {
                circles: el.circles.clone(),
                ..Elements::default()
            },
            sampleable: (0..points.len())
                .map(Sampleable::Point)
                .chain(on_plane)
                .collect(),
        }
    }

    fn len(&self) -> usize {
        self.points.len() + self.el.lines.len() + self.el.circles.len() + self.el.off_plane.len()
    }

    /// The flat index of a sampleable element.
    fn flat(&self, s: Sampleable) -> usize {
        match s {
            Sampleable::Point(i) => i,
            Sampleable::Line(i) => self.points.len() + i,
        }
    }

    /// The squared error of every element under a pinhole hypothesis, into `out`.
    fn errors2(&self, h: &Hypothesis, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.points
                .iter()
                .zip(self.image)
                .map(|(p, q)| h.error2(p, q)),
        );
        let k = h.intrinsics.k();
        let cam = |x: &Vector3<f64>| k * (h.rotation * x + h.translation);
        for l in &self.el.lines {
            let (xa, xb) = (cam(&l.a), cam(&l.b));
            if !(xa.z > 0.0 || xb.z > 0.0) {
                out.push(f64::INFINITY);
                continue;
            }
            let m = xa.cross(&xb);
            let n2 = m.x * m.x + m.y * m.y;
            let sum: f64 = l
                .pixels
                .iter()
                .map(|q| (m.x * q.x + m.y * q.y + m.z).powi(2))
                .sum();
            let e2 = sum / (n2 * l.pixels.len() as f64);
            out.push(if e2.is_finite() { e2 } else { f64::INFINITY });
        }
        if !self.circles.circles.is_empty() {
            let camera = Camera {
                intrinsics: h.intrinsics,
                distortion: Distortion::ZERO,
            };
            let pose = Pose {
                rotation: h.rotation,
                translation: h.translation,
            };
            out.extend(
                curve_rms(&camera, &pose, &self.circles)
                    .iter()
                    .map(|e| e * e),
            );
        }
        for (x, q) in self.el.off_plane.iter().zip(&self.el.off_plane_image) {
            let p = cam(x);
            out.push(if p.z > 0.0 {
                (Vector2::new(p.x / p.z, p.y / p.z) - q).norm_squared()
            } else {
                f64::INFINITY
            });
        }
    }

    /// The squared error of every element under a final estimate (distortion included).
    fn errors2_of(&self, e: &Estimate) -> Vec<f64> {
        let camera = e.camera();
        let pose = Pose {
            rotation: e.rotation,
            translation: e.translation,
        };
        let project = |x: &Vector3<f64>, q: &Vector2<f64>| {
            camera
                .project(&(e.rotation * x + e.translation))
                .map_or(f64::INFINITY, |p| (p - q).norm_squared())
        };
        let mut out: Vec<f64> = self
            .points
            .iter()
            .zip(self.image)
            .map(|(p, q)| project(&Vector3::new(p.x, p.y, 0.0), q))
            .collect();
        out.extend(curve_rms(&camera, &pose, self.el).iter().map(|e| e * e));
        out.extend(
            self.el
                .off_plane
                .iter()
                .zip(&self.el.off_plane_image)
                .map(|(x, q)| project(x, q)),
        );
        out
    }

    /// The hypothesis of the sampleable elements `chosen`, or why there is none.
    fn hypothesis(
        &self,
        chosen: impl Iterator<Item = Sampleable> + Clone,
        plausible: &Plausible,
    ) -> std::result::Result<Hypothesis, Rejection> {
        let (mut object, mut image, mut lines) = (Vec::new(), Vec::new(), Vec::new());
        for s in chosen.clone() {
            match s {
                Sampleable::Point(i) => {
                    object.push(self.points[i]);
                    image.push(self.image[i]);
                }
                Sampleable::Line(i) => {
                    let l = &self.el.lines[i];
                    lines.push(LineMatch {
                        a: l.a.xy(),
                        b: l.b.xy(),
                        pixels: &l.pixels,
                    });
                }
            }
        }
        if lines.is_empty() && object.len() == SAMPLE_SIZE {
            let o: [Vector2<f64>; SAMPLE_SIZE] = std::array::from_fn(|k| object[k]);
            let q: [Vector2<f64>; SAMPLE_SIZE] = std::array::from_fn(|k| image[k]);
            return minimal(&o, &q, plausible);
        }
        let pp = plausible.pp;
        let hc = homography_points_lines_about(&object, &image, &lines, &pp)
            .map_err(|_| Rejection::Degenerate)?
            .h;
        // The correspondences the homography implies: the points, and each line's end pixels
        // at their plane points (seen, so in front of the camera: the sign of the pose).
        let inverse = hc.try_inverse().ok_or(Rejection::Degenerate)?;
        for l in &lines {
            for q in [l.pixels[0], l.pixels[l.pixels.len() - 1]] {
                if let Some(p) = apply(&inverse, &(q - pp)) {
                    object.push(p);
                }
            }
        }
        camera_from_homography(&hc, &object, plausible)
    }
}

/// The MSAC score of squared errors, and the inliers among the sampleable elements.
fn score(field: &Field<'_>, e2: &[f64], t2: f64) -> (Score, usize) {
    let cost = e2.iter().map(|&e| e.min(t2)).sum();
    let inliers = e2.iter().filter(|&&e| e < t2).count();
    let sampleable = field
        .sampleable
        .iter()
        .filter(|&&s| e2[field.flat(s)] < t2)
        .count();
    (Score { cost, inliers }, sampleable)
}

/// Local optimisation: refits to the inlier points and plane lines within shrinking radii.
fn optimize(
    field: &Field<'_>,
    mut best: (Hypothesis, Score, usize),
    t2: f64,
    plausible: &Plausible,
    e2: &mut Vec<f64>,
) -> (Hypothesis, Score, usize) {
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
    let mut sampler = Sampler::new(opts.seed, n_s, None);
    let mut rejections = Rejections::default();
    let mut best: Option<(Hypothesis, Score, usize)> = None;
    let (mut local_optimizations, mut samples) = (0, 0);
    let mut limit = opts.max_iterations;
    let mut idx = [0usize; SAMPLE_SIZE];
    let mut e2 = Vec::with_capacity(n);
    while samples < limit {
        if samples % INTERRUPT_EVERY == 0 {
            throttle.check()?;
        }
        samples += 1;
        sampler.next(&mut idx);
        let h = match field.hypothesis(idx.iter().map(|&i| field.sampleable[i]), &plausible) {
            Ok(h) => h,
            Err(why) => {
                count(&mut rejections, why);
                continue;
            }
        };
        rejections.scored += 1;
        field.errors2(&h, &mut e2);
        let (s, inl) = score(&field, &e2, t2);
        if !best.as_ref().is_none_or(|b| s.cost < b.1.cost) {
            continue;
        }
        let found = if opts.local_optimization && inl > SAMPLE_SIZE {
            local_optimizations += 1;
            optimize(&field, (h, s, inl), t2, &plausible, &mut e2)
        } else {
            (h, s, inl)
        };
        if found.1.inliers >= min_inliers {
            limit = limit.min(needed(found.2, n_s, opts.confidence));
        }
        best = Some(found);
    }
    let best = match best {
        Some(b) if b.1.inliers >= min_inliers => b.0,
        other => {
            return Err(Error::NoModelFound {
                points: n,
                iterations: samples,
                best_inliers: other.map_or(0, |b| b.1.inliers),
                min_inliers,
                threshold: opts.threshold,
                rejections,
            })
        }
    };
    field.errors2(&best, &mut e2);
    let mut mask: Vec<bool> = e2.iter().map(|&e| e < t2).collect();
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
