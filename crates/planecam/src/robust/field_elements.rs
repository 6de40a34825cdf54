//! The elements of a field for [`super::field`]: which of them a minimal sample may take, the
//! hypothesis of a sample (its homography and the camera made from it), and every element's
//! squared error under a hypothesis or an estimate (see [`super::field`] for the method).

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::estimate::Estimate;
use crate::homography::apply;
use crate::observations::Elements;
use crate::refine::{curve_rms, Pose};
use crate::solvers::dlt_lines::{homography_points_lines_about, LineMatch};

use super::model::{camera_from_homography, check_sample, Plausible, Rejection};
use super::sampler::SAMPLE_SIZE;
use super::scoring::{Hypothesis, Score};

/// The most Gauss-Newton steps of a circle's foot point under a hypothesis.
const CIRCLE_STEPS: usize = 20;

/// An element that can enter a minimal sample.
#[derive(Debug, Clone, Copy)]
pub(super) enum Sampleable {
    Point(usize),
    Line(usize),
}

/// The observations of one field with what the scoring needs prepared once. Elements are
/// numbered points, lines, circles, points off the plane, in that order.
pub(super) struct Field<'a> {
    pub points: &'a [Vector2<f64>],
    pub image: &'a [Vector2<f64>],
    pub el: &'a Elements,
    pub sampleable: Vec<Sampleable>,
}

impl<'a> Field<'a> {
    pub(super) fn new(
        points: &'a [Vector2<f64>],
        image: &'a [Vector2<f64>],
        el: &'a Elements,
    ) -> Self {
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
            sampleable: (0..points.len())
                .map(Sampleable::Point)
                .chain(on_plane)
                .collect(),
        }
    }

    pub(super) fn len(&self) -> usize {
        self.points.len() + self.el.lines.len() + self.el.circles.len() + self.el.off_plane.len()
    }

    /// The flat index of a sampleable element.
    pub(super) fn flat(&self, s: Sampleable) -> usize {
        match s {
            Sampleable::Point(i) => i,
            Sampleable::Line(i) => self.points.len() + i,
        }
    }

    /// The squared error of every element under a hypothesis, into `out`.
    pub(super) fn errors2(&self, h: &FieldHypothesis, out: &mut Vec<f64>) {
        out.clear();
        let hm = &h.h;
        let map = |p: &Vector2<f64>| hm * Vector3::new(p.x, p.y, 1.0);
        out.extend(self.points.iter().zip(self.image).map(|(p, q)| {
            let x = map(p);
            if x.z > 0.0 {
                (Vector2::new(x.x / x.z, x.y / x.z) - q).norm_squared()
            } else {
                f64::INFINITY
            }
        }));
        let cam = &h.camera;
        let k = cam.intrinsics.k();
        let project = |x: &Vector3<f64>| k * (cam.rotation * x + cam.translation);
        for l in &self.el.lines {
            let m = if l.a.z == 0.0 && l.b.z == 0.0 {
                // The image line H^-T l of the plane line l = A x B.
                let lp = Vector3::new(l.a.x, l.a.y, 1.0).cross(&Vector3::new(l.b.x, l.b.y, 1.0));
                h.h_inv.transpose() * lp
            } else {
                let (xa, xb) = (project(&l.a), project(&l.b));
                if !(xa.z > 0.0 || xb.z > 0.0) {
                    out.push(f64::INFINITY);
                    continue;
                }
                xa.cross(&xb)
            };
            let n2 = m.x * m.x + m.y * m.y;
            let sum: f64 = l
                .pixels
                .iter()
                .map(|q| (m.x * q.x + m.y * q.y + m.z).powi(2))
                .sum();
            let e2 = sum / (n2 * l.pixels.len() as f64);
            out.push(if e2.is_finite() { e2 } else { f64::INFINITY });
        }
        for c in &self.el.circles {
            let sum: f64 = c
                .pixels
                .iter()
                .map(|q| circle_distance2(h, &c.centre, c.radius, q))
                .sum();
            out.push(sum / c.pixels.len() as f64);
        }
        for (x, q) in self.el.off_plane.iter().zip(&self.el.off_plane_image) {
            let p = project(x);
            out.push(if p.z > 0.0 {
                (Vector2::new(p.x / p.z, p.y / p.z) - q).norm_squared()
            } else {
                f64::INFINITY
            });
        }
    }

    /// The squared error of every element under a final estimate (distortion included).
    pub(super) fn errors2_of(&self, e: &Estimate) -> Vec<f64> {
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
    pub(super) fn hypothesis(
        &self,
        chosen: impl Iterator<Item = Sampleable> + Clone,
        plausible: &Plausible,
    ) -> std::result::Result<FieldHypothesis, Rejection> {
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
            // Four points: the orientation and collinearity tests first (as for points).
            let o: [Vector2<f64>; SAMPLE_SIZE] = std::array::from_fn(|k| object[k]);
            let q: [Vector2<f64>; SAMPLE_SIZE] = std::array::from_fn(|k| image[k]);
            if let Some(why) = check_sample(&o, &q) {
                return Err(why);
            }
        }
        let pp = plausible.pp;
        let mut hc = homography_points_lines_about(&object, &image, &lines, &pp)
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
        let camera = camera_from_homography(&hc, &object, plausible)?;
        // The sign of H: seen points at positive depth (the third row is the depth's, up to
        // a positive factor, as for G = K [r1 r2 t]).
        let depth = |p: &Vector2<f64>| hc[(2, 0)] * p.x + hc[(2, 1)] * p.y + hc[(2, 2)];
        if object.iter().map(depth).sum::<f64>() < 0.0 {
            hc = -hc;
        }
        let shift = Matrix3::new(1.0, 0.0, pp.x, 0.0, 1.0, pp.y, 0.0, 0.0, 1.0);
        let h = shift * hc;
        let h_inv = h.try_inverse().ok_or(Rejection::Degenerate)?;
        Ok(FieldHypothesis { h, h_inv, camera })
    }
}

/// A hypothesis of a field: the homography of the sample (plane to pixels, the third
/// coordinate positive in front) and the camera made from it.
#[derive(Debug, Clone, Copy)]
pub(super) struct FieldHypothesis {
    h: Matrix3<f64>,
    h_inv: Matrix3<f64>,
    camera: Hypothesis,
}

/// The squared distance from the pixel `q` to the image under H of the circle (centre `c`,
/// radius `r`) on the plane: the foot point by Gauss-Newton in the circle's angle, from the
/// angle of q mapped back to the plane; infinite where the circle is behind the camera.
fn circle_distance2(h: &FieldHypothesis, c: &Vector2<f64>, r: f64, q: &Vector2<f64>) -> f64 {
    let at = |s: f64| {
        let (sin, cos) = s.sin_cos();
        let x = h.h * Vector3::new(c.x + r * cos, c.y + r * sin, 1.0);
        let dx = h.h * Vector3::new(-r * sin, r * cos, 0.0);
        if !(x.z > 0.0) {
            return None;
        }
        let u = Vector2::new(x.x / x.z, x.y / x.z);
        let du = (Vector2::new(dx.x, dx.y) - u * dx.z) / x.z;
        Some((u, du))
    };
    let back = h.h_inv * Vector3::new(q.x, q.y, 1.0);
    let mut s = (back.y / back.z - c.y).atan2(back.x / back.z - c.x);
    if !s.is_finite() {
        s = 0.0;
    }
    let Some((mut u, mut du)) = at(s).or_else(|| {
        // The back-projection behind the camera: the nearest of a few angles in front.
        (0..16)
            .filter_map(|k| {
                let t = k as f64 * std::f64::consts::TAU / 16.0;
                at(t).map(|v| (t, v))
            })
            .min_by(|a, b| {
                (a.1 .0 - q)
                    .norm_squared()
                    .total_cmp(&(b.1 .0 - q).norm_squared())
            })
            .map(|(t, v)| {
                s = t;
                v
            })
    }) else {
        return f64::INFINITY;
    };
    for _ in 0..CIRCLE_STEPS {
        let g = du.norm_squared();
        if !(g > 0.0) {
            break;
        }
        let mut ds = -(u - q).dot(&du) / g;
        let cost = (u - q).norm_squared();
        let mut moved = false;
        for _ in 0..20 {
            if let Some(next) = at(s + ds).filter(|n| (n.0 - q).norm_squared() <= cost) {
                s += ds;
                (u, du) = next;
                moved = true;
                break;
            }
            ds *= 0.5;
        }
        if !moved || ds.abs() * g.sqrt() < 1e-6 {
            break;
        }
    }
    (u - q).norm_squared()
}

/// The MSAC score of squared errors, and the inliers among the sampleable elements.
pub(super) fn score(field: &Field<'_>, e2: &[f64], t2: f64) -> (Score, usize) {
    let cost = e2.iter().map(|&e| e.min(t2)).sum();
    let inliers = e2.iter().filter(|&&e| e < t2).count();
    let sampleable = field
        .sampleable
        .iter()
        .filter(|&&s| e2[field.flat(s)] < t2)
        .count();
    (Score { cost, inliers }, sampleable)
}
