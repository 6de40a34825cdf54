//! The residuals of lines and circles: for each observed pixel q, its signed distance in pixels
//! to the projected curve, distortion included, at the foot point.
//!
//! A curve is P(s) in the world frame: a 3-D line A + s (B - A), or a circle on the plane
//! c + r (cos s, sin s, 0). The foot point s* = argmin |q - pi(P(s))|^2 is found by 1-D
//! Gauss-Newton steps (with step halving) from the back-projection of q: the ray of the
//! undistorted pixel meets the plane (circles) or passes closest to the line (lines). The
//! residual is n . (pi(P(s*)) - q), n the unit normal of the projected curve at s*. By the
//! envelope theorem (q - pi(P(s*)) is normal to the curve there), its derivative by the camera
//! and the pose is n^T times the point Jacobian of pi at the fixed point P(s*): one row per
//! curve pixel (as in TVCalib's point-to-curve distances, Theiner & Ewerth, WACV 2023, with
//! the foot point solved rather than sampled).

use nalgebra::{Vector2, Vector3};

use super::scalar::{add_off_plane, add_row, off_plane_residuals, project, project_point, row_of};
use super::system::ViewSystem;
use super::types::Pose;
use crate::camera::Camera;
use crate::observations::{Circle, Elements, Line};

/// The most Gauss-Newton steps of one foot point (it takes 3 to 6 on pixels within a few
/// pixels of the curve).
const MAX_STEPS: usize = 50;

/// Converged when a step moves the foot by less than this, pixels: the distance is
/// stationary at the foot, so an error of 1e-7 px along the curve (less, after the step)
/// changes the residual at the 1e-14 px level only.
const STEP_TOL: f64 = 1e-4;

/// A curve in the world frame, by its parameter s.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Curve {
    /// A + s d.
    Line { a: Vector3<f64>, d: Vector3<f64> },
    /// c + r (cos s, sin s, 0).
    Circle { c: Vector2<f64>, r: f64 },
}

impl Curve {
    pub fn of_line(l: &Line) -> Curve {
        Curve::Line {
            a: l.a,
            d: l.b - l.a,
        }
    }

    pub fn of_circle(c: &Circle) -> Curve {
        Curve::Circle {
            c: c.centre,
            r: c.radius,
        }
    }

    pub fn at(&self, s: f64) -> Vector3<f64> {
        match *self {
            Curve::Line { a, d } => a + d * s,
            Curve::Circle { c, r } => Vector3::new(c.x + r * s.cos(), c.y + r * s.sin(), 0.0),
        }
    }

    /// dP / ds.
    pub fn tangent(&self, s: f64) -> Vector3<f64> {
        match *self {
            Curve::Line { d, .. } => d,
            Curve::Circle { r, .. } => Vector3::new(-r * s.sin(), r * s.cos(), 0.0),
        }
    }

    /// The parameter where the ray of the pixel `q` (undistorted) meets the curve's plane
    /// (circle) or passes closest to the line; `None` if the ray is parallel to either.
    fn back_projected(&self, camera: &Camera, pose: &Pose, q: &Vector2<f64>) -> Option<f64> {
        let k = &camera.intrinsics;
        let d = Vector2::new((q.x - k.cx) / k.f, (q.y - k.cy) / k.fy());
        // Two fixed-point steps of the radial inversion: a start only (the search does the
        // rest), far cheaper than the full undistortion.
        let dist = &camera.distortion;
        let mut n = d;
        for _ in 0..2 {
            let r2 = n.norm_squared();
            n = d / (1.0 + r2 * (dist.k1 + r2 * (dist.k2 + r2 * dist.k3)));
        }
        let rt = pose.rotation.transpose();
        let centre = -(rt * pose.translation);
        let ray = rt * Vector3::new(n.x, n.y, 1.0);
        match *self {
            Curve::Line { a, d } => {
                // Closest points of a + s d and centre + u ray.
                let w0 = a - centre;
                let (aa, b, c) = (d.dot(&d), d.dot(&ray), ray.dot(&ray));
                let (dd, e) = (d.dot(&w0), ray.dot(&w0));
                let denom = aa * c - b * b;
                (denom > 1e-12 * aa * c).then(|| (b * e - c * dd) / denom)
            }
            Curve::Circle { c, .. } => {
                let u = -centre.z / ray.z;
                let p = centre + ray * u;
                (u > 0.0 && u.is_finite()).then(|| (p.y - c.y).atan2(p.x - c.x))
            }
        }
    }

    /// Coarse starting parameters, when the ray misses.
    fn coarse(&self) -> impl Iterator<Item = f64> {
        let line = matches!(self, Curve::Line { .. });
        (0..16).map(move |k| {
            if line {
                -1.0 + 3.0 * k as f64 / 15.0
            } else {
                k as f64 * std::f64::consts::TAU / 16.0
            }
        })
    }
}

/// The foot point of a pixel on a projected curve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Foot {
    /// R P(s*).
    pub xr: Vector3<f64>,
    /// The unit normal of the projected curve at s*.
    pub normal: Vector2<f64>,
    /// n . (pi(P(s*)) - q), pixels.
    pub residual: f64,
    /// s*.
    pub s: f64,
}

/// The point at s: R P(s), its pixel and the image tangent d pi(P(s)) / ds.
fn evaluate(
    camera: &Camera,
    pose: &Pose,
    curve: &Curve,
    s: f64,
) -> Option<(Vector3<f64>, Vector2<f64>, Vector2<f64>)> {
    let xr = pose.rotation * curve.at(s);
    let (pixel, ju, jv) = project_point(camera, &(xr + pose.translation))?;
    let d = pose.rotation * curve.tangent(s);
    Some((xr, pixel, Vector2::new(ju.dot(&d), jv.dot(&d))))
}

/// The foot point of `q` on the projected `curve` (see the module docs); `None` if no point
/// of the curve near it is in front of the camera.
pub(crate) fn foot(camera: &Camera, pose: &Pose, curve: &Curve, q: &Vector2<f64>) -> Option<Foot> {
    foot_from(camera, pose, curve, q, f64::NAN)
}

/// [`foot`] started at the parameter `warm` when it is finite and in front (the foot of a
/// nearby camera: one or two steps from this one's), else at the back-projection of `q`. Only
/// a line's search takes the warm start: the distance to a projected line has one minimum
/// near the curve, but a pixel near the tip of a flat ellipse (a circle seen at a grazing
/// angle) has two, and the start picks one; a circle's search always starts from the
/// back-projection, so that its foot does not depend on where the previous camera was.
pub(crate) fn foot_from(
    camera: &Camera,
    pose: &Pose,
    curve: &Curve,
    q: &Vector2<f64>,
    warm: f64,
) -> Option<Foot> {
    let dist = |p: &Vector2<f64>| (p - q).norm_squared();
    let warm = match curve {
        Curve::Line { .. } => warm,
        Curve::Circle { .. } => f64::NAN,
    };
    let start = warm
        .is_finite()
        .then(|| evaluate(camera, pose, curve, warm).map(|e| (warm, e)))
        .flatten()
        .or_else(|| {
            curve
                .back_projected(camera, pose, q)
                .and_then(|s| evaluate(camera, pose, curve, s).map(|e| (s, e)))
        });
    let (mut s, (mut xr, mut p, mut tangent)) = match start {
        Some(found) => found,
        None => curve
            .coarse()
            .filter_map(|s| evaluate(camera, pose, curve, s).map(|e| (s, e)))
            .min_by(|a, b| dist(&a.1 .1).total_cmp(&dist(&b.1 .1)))?,
    };
    for _ in 0..MAX_STEPS {
        let e = p - q;
        let h = tangent.norm_squared();
        if !(h > 0.0) {
            break;
        }
        let mut ds = -e.dot(&tangent) / h;
        // Converged: the step would move the foot by less than STEP_TOL, so it is not taken
        // (the distance is stationary there; taking it changes the residual at the 1e-14 px
        // level only, and costs one more evaluation).
        if ds.abs() * h.sqrt() <= STEP_TOL {
            break;
        }
        let cost = e.norm_squared();
        let mut moved = false;
        for _ in 0..30 {
            if let Some(next) = evaluate(camera, pose, curve, s + ds) {
                if dist(&next.1) <= cost {
                    s += ds;
                    (xr, p, tangent) = next;
                    moved = true;
                    break;
                }
            }
            ds *= 0.5;
        }
        if !moved || ds.abs() * h.sqrt() <= STEP_TOL {
            break;
        }
    }
    let len = tangent.norm();
    if !(len > 0.0) {
        return None;
    }
    let normal = Vector2::new(-tangent.y, tangent.x) / len;
    Some(Foot {
        xr,
        normal,
        residual: normal.dot(&(p - q)),
        s,
    })
}

/// Every curve of a view with its pixels.
fn curves(el: &Elements) -> impl Iterator<Item = (Curve, &[Vector2<f64>])> {
    el.lines
        .iter()
        .map(|l| (Curve::of_line(l), l.pixels.as_slice()))
        .chain(
            el.circles
                .iter()
                .map(|c| (Curve::of_circle(c), c.pixels.as_slice())),
        )
}

/// The sum of squared residuals of a view's elements, px^2; `None` if one is not in front.
pub(crate) fn elements_cost(camera: &Camera, pose: &Pose, el: &Elements) -> Option<f64> {
    let mut cost = off_plane_residuals(camera, pose, &el.off_plane, &el.off_plane_image)?;
    for (curve, pixels) in curves(el) {
        for q in pixels {
            cost += foot(camera, pose, &curve, q)?.residual.powi(2);
        }
    }
    Some(cost)
}

/// Adds the rows of a view's elements (compact order, `free` the estimated intrinsics) to its
/// blocks; `None` if one is not in front. `feet`, when given, holds the foot parameters of the
/// curve pixels (lines, then circles, pixel by pixel): the searches start there when it has one
/// per pixel (a nearby camera's, as an LM loop has them), and it is left with this camera's.
pub(crate) fn add_elements(
    s: &mut ViewSystem,
    camera: &Camera,
    pose: &Pose,
    el: &Elements,
    (free, weight): (&[usize], f64),
    feet: Option<&mut Vec<f64>>,
) -> Option<()> {
    add_off_plane(
        s,
        camera,
        pose,
        &el.off_plane,
        &el.off_plane_image,
        free,
        weight,
    )?;
    let mut feet = feet;
    if let Some(v) = feet.as_deref_mut() {
        let count: usize = curves(el).map(|(_, pixels)| pixels.len()).sum();
        if v.len() != count {
            v.clear();
            v.resize(count, f64::NAN);
        }
    }
    let mut k = 0;
    for (curve, pixels) in curves(el) {
        for q in pixels {
            let warm = feet.as_deref().map_or(f64::NAN, |v| v[k]);
            let f = foot_from(camera, pose, &curve, q, warm)?;
            if let Some(v) = feet.as_deref_mut() {
                v[k] = f.s;
            }
            k += 1;
            let p = project(camera, &(f.xr + pose.translation))?;
            let row = row_of(&p, &f.normal, &f.xr, free);
            add_row(s, &row, f.residual, free.len(), weight);
        }
    }
    Some(())
}

/// The signed residuals of each line, then each circle, pixel by pixel (px); `None` if one is
/// not in front.
pub fn curve_residuals(camera: &Camera, pose: &Pose, el: &Elements) -> Option<Vec<Vec<f64>>> {
    curves(el)
        .map(|(curve, pixels)| {
            pixels
                .iter()
                .map(|q| foot(camera, pose, &curve, q).map(|f| f.residual))
                .collect()
        })
        .collect()
}

/// The RMS residual of each line, then each circle (px), for scoring elements one by one (the
/// robust estimator): infinite for a curve with a pixel whose foot point is not in front.
pub fn curve_rms(camera: &Camera, pose: &Pose, el: &Elements) -> Vec<f64> {
    curves(el)
        .map(|(curve, pixels)| {
            let mut sum = 0.0;
            for q in pixels {
                match foot(camera, pose, &curve, q) {
                    Some(f) => sum += f.residual * f.residual,
                    None => return f64::INFINITY,
                }
            }
            (sum / pixels.len().max(1) as f64).sqrt()
        })
        .collect()
}
