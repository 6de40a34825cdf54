//! [`crate::estimate`] for a sports field ([`ObjectPoints::Field`]): plane points (possibly
//! none) with lines, circles and points off the plane ([`Elements`]).
//!
//! - The checks name the element ("lines[3]: needs at least 2 pixels; got 1").
//! - The start: the homography from the plane points and the plane lines together
//!   ([`crate::solvers::dlt_lines`]); the camera from it as for points ([`super::start`], eq. 10
//!   with alpha known under the square-pixel prior or fixed, or free), through the
//!   correspondences it implies (the points, and the plane lines' end pixels with their plane
//!   points under H^-1). Circles, lines off the plane and points off the plane enter the refinement
//!   only. With known distortion (`DistortionModel::Fixed`) the start is on the distorted
//!   pixels (the refinement, distortion included, does the rest).
//! - The refinement: every residual together (2 per point, 1 per curve pixel: its distance to
//!   the projected curve), the pixel noise estimated from all of them
//!   ([`crate::refine::Problem::with_elements`]); then the residuals per element.
//!
//! The plane coordinates are centred first (the points', the lines' ends' and the circles'
//! centres' centroid), as for points.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::finish::finish;
use super::options::{modes_for, DistortionModel, EstimateOptions};
use super::result::{ElementKind, ElementResidual, Estimate};
use super::start::linear_start;
use crate::camera::{check_principal_point, Camera, Distortion};
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::apply;
use crate::interrupt::Interrupt;
use crate::observations::{Circle, Elements, Line};
use crate::refine::{curve_residuals, Pose};
use crate::solvers::dlt_lines::{homography_points_lines_about, LineMatch};

/// The least pixels of a line and of a circle.
pub const MIN_LINE_PIXELS: usize = 2;
pub const MIN_CIRCLE_PIXELS: usize = 3;

fn element(arg: Arg, index: usize, problem: String) -> Error {
    Error::InvalidElement {
        arg,
        index,
        problem,
    }
}

fn finite<const D: usize>(v: &nalgebra::SVector<f64, D>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The first non-finite pixel of an element, as a problem.
fn pixels_problem(pixels: &[Vector2<f64>]) -> Option<String> {
    pixels.iter().position(|q| !finite(q)).map(|j| {
        let q = pixels[j];
        let what = if q.x.is_nan() || q.y.is_nan() {
            "NaN"
        } else {
            "infinite"
        };
        format!("pixel {j} is {what}")
    })
}

/// Checks the points and the elements of a field, naming the element at fault.
pub fn check_field(points: &[Vector2<f64>], image: &[Vector2<f64>], el: &Elements) -> Result<()> {
    if points.len() != image.len() {
        return Err(Error::LengthMismatch {
            object: points.len(),
            image: image.len(),
        });
    }
    for (arg, set) in [(Arg::ObjectPoints, points), (Arg::ImagePoints, image)] {
        if let Some(index) = set.iter().position(|p| !finite(p)) {
            let what = if set[index].iter().any(|v| v.is_nan()) {
                "NaN"
            } else {
                "infinite"
            };
            return Err(Error::NonFinite { arg, index, what });
        }
    }
    for (i, l) in el.lines.iter().enumerate() {
        if l.pixels.len() < MIN_LINE_PIXELS {
            let got = l.pixels.len();
            return Err(element(
                Arg::Lines,
                i,
                format!("needs at least {MIN_LINE_PIXELS} pixels; got {got}"),
            ));
        }
        if !(finite(&l.a) && finite(&l.b)) {
            return Err(element(
                Arg::Lines,
                i,
                "its segment is not finite (NaN or infinite)".into(),
            ));
        }
        if let Some(p) = pixels_problem(&l.pixels) {
            return Err(element(Arg::Lines, i, p));
        }
        if !((l.b - l.a).norm() > 0.0) {
            return Err(element(
                Arg::Lines,
                i,
                "its segment has zero length: give two distinct points on the line".into(),
            ));
        }
    }
    for (i, c) in el.circles.iter().enumerate() {
        if c.pixels.len() < MIN_CIRCLE_PIXELS {
            let got = c.pixels.len();
            return Err(element(
                Arg::Circles,
                i,
                format!("needs at least {MIN_CIRCLE_PIXELS} pixels; got {got}"),
            ));
        }
        if !finite(&c.centre) {
            return Err(element(
                Arg::Circles,
                i,
                "its centre is not finite (NaN or infinite)".into(),
            ));
        }
        if !(c.radius > 0.0 && c.radius.is_finite()) {
            return Err(element(
                Arg::Circles,
                i,
                format!("needs a positive, finite radius; got {}", c.radius),
            ));
        }
        if let Some(p) = pixels_problem(&c.pixels) {
            return Err(element(Arg::Circles, i, p));
        }
    }
    if el.off_plane.len() != el.off_plane_image.len() {
        return Err(Error::InvalidValue {
            arg: Arg::OffPlane,
            problem: format!(
                "has {} points but {} pixels: give one pixel per point",
                el.off_plane.len(),
                el.off_plane_image.len()
            ),
        });
    }
    if let Some(i) = el.off_plane.iter().position(|x| !finite(x)) {
        return Err(element(
            Arg::OffPlane,
            i,
            "the point is not finite (NaN or infinite)".into(),
        ));
    }
    if let Some(i) = el.off_plane_image.iter().position(|q| !finite(q)) {
        return Err(element(
            Arg::OffPlane,
            i,
            "its pixel is not finite (NaN or infinite)".into(),
        ));
    }
    Ok(())
}

/// The elements moved by -c on the plane.
fn shifted(el: &Elements, c: &Vector2<f64>) -> Elements {
    let c3 = Vector3::new(c.x, c.y, 0.0);
    Elements {
        lines: el
            .lines
            .iter()
            .map(|l| Line {
                a: l.a - c3,
                b: l.b - c3,
                pixels: l.pixels.clone(),
            })
            .collect(),
        circles: el
            .circles
            .iter()
            .map(|k| Circle {
                centre: k.centre - c,
                radius: k.radius,
                pixels: k.pixels.clone(),
            })
            .collect(),
        off_plane: el.off_plane.iter().map(|x| x - c3).collect(),
        off_plane_image: el.off_plane_image.clone(),
    }
}

/// The plane features' positions (points, plane lines' ends, circle centres).
fn anchors(points: &[Vector2<f64>], el: &Elements) -> Vec<Vector2<f64>> {
    let on_plane = el.lines.iter().filter(|l| l.a.z == 0.0 && l.b.z == 0.0);
    points
        .iter()
        .copied()
        .chain(on_plane.flat_map(|l| [l.a.xy(), l.b.xy()]))
        .chain(el.circles.iter().map(|c| c.centre))
        .collect()
}

/// Plane points and their pixels.
pub(crate) type Correspondences = (Vec<Vector2<f64>>, Vec<Vector2<f64>>);

/// Correspondences implied by the homography of the points and plane lines: the points
/// themselves, and for each plane line its first and last pixels with their plane points
/// under H^-1 (points that are seen, so in front of the camera: the sign of eq. 9 is that of
/// the observations; the exact correspondences of H give H back in [`linear_start`]).
fn implied_correspondences(
    points: &[Vector2<f64>],
    image: &[Vector2<f64>],
    el: &Elements,
) -> Result<Correspondences> {
    let plane_lines = || el.lines.iter().filter(|l| l.a.z == 0.0 && l.b.z == 0.0);
    let lines: Vec<LineMatch<'_>> = plane_lines()
        .map(|l| LineMatch {
            a: l.a.xy(),
            b: l.b.xy(),
            pixels: &l.pixels,
        })
        .collect();
    let h: Matrix3<f64> =
        homography_points_lines_about(points, image, &lines, &Vector2::zeros())?.h;
    let degenerate = || Error::Degenerate(Degeneracy::PlaneThroughCentre);
    let inverse = h.try_inverse().ok_or_else(degenerate)?;
    let (mut object, mut pixels) = (points.to_vec(), image.to_vec());
    for l in plane_lines() {
        for q in [l.pixels[0], l.pixels[l.pixels.len() - 1]] {
            if let Some(p) = apply(&inverse, &q).filter(finite) {
                object.push(p);
                pixels.push(q);
            }
        }
    }
    if object.len() < 4 {
        return Err(degenerate());
    }
    Ok((object, pixels))
}

/// The residuals of each element at a camera and pose (in the caller's frame).
fn per_element(
    camera: &Camera,
    pose: &Pose,
    points: &[Vector2<f64>],
    image: &[Vector2<f64>],
    el: &Elements,
) -> Vec<ElementResidual> {
    let rms = |squares: f64, count: usize| (squares / count.max(1) as f64).sqrt();
    let project = |x: &Vector3<f64>| camera.project(&(pose.rotation * x + pose.translation));
    let point_errors = |xs: &[Vector3<f64>], qs: &[Vector2<f64>]| -> f64 {
        xs.iter()
            .zip(qs)
            .map(|(x, q)| project(x).map_or(f64::INFINITY, |p| (p - q).norm_squared()))
            .sum()
    };
    let mut out = Vec::new();
    if !points.is_empty() {
        let lifted: Vec<_> = points.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect();
        let kind = ElementKind::Points;
        out.push(ElementResidual {
            kind,
            index: 0,
            rms: rms(point_errors(&lifted, image), points.len()),
            count: points.len(),
        });
    }
    let curves = curve_residuals(camera, pose, el);
    let lines = el.lines.iter().map(|l| (ElementKind::Line, l.pixels.len()));
    let circles = el
        .circles
        .iter()
        .map(|c| (ElementKind::Circle, c.pixels.len()));
    let mut index = [0usize; 2];
    for (k, (kind, count)) in lines.chain(circles).enumerate() {
        let squares = curves
            .as_ref()
            .map_or(f64::INFINITY, |r| r[k].iter().map(|d| d * d).sum());
        let slot = usize::from(kind == ElementKind::Circle);
        out.push(ElementResidual {
            kind,
            index: index[slot],
            rms: rms(squares, count),
            count,
        });
        index[slot] += 1;
    }
    if !el.off_plane.is_empty() {
        let count = el.off_plane.len();
        let squares = point_errors(&el.off_plane, &el.off_plane_image);
        out.push(ElementResidual {
            kind: ElementKind::OffPlane,
            index: 0,
            rms: rms(squares, count),
            count,
        });
    }
    out
}

/// [`crate::estimate`] of a field (see the module docs).
pub(crate) fn estimate_field(
    points: &[Vector2<f64>],
    image: &[Vector2<f64>],
    el: &Elements,
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Estimate> {
    check_principal_point(&pp)?;
    opts.solve.check()?;
    opts.check()?;
    check_field(points, image, el)?;
    let a = anchors(points, el);
    let c = if a.is_empty() {
        Vector2::zeros()
    } else {
        a.iter().fold(Vector2::zeros(), |s, p| s + p) / a.len() as f64
    };
    let local_points: Vec<Vector2<f64>> = points.iter().map(|p| p - c).collect();
    let local = [shifted(el, &c)];
    let mut warnings = Vec::new();
    let (object4, image4) = implied_correspondences(&local_points, image, &local[0])?;
    let (mut intrinsics, pose, start) = linear_start(&object4, &image4, &pp, opts, &mut warnings)?;
    let all_pixels: Vec<Vector2<f64>> = image
        .iter()
        .chain(el.lines.iter().flat_map(|l| &l.pixels))
        .chain(el.circles.iter().flat_map(|k| &k.pixels))
        .chain(&el.off_plane_image)
        .copied()
        .collect();
    let (modes, covariance_modes, gated) = modes_for(opts, &pp, intrinsics.f, &all_pixels);
    warnings.extend(gated);
    intrinsics.cx = pp.x;
    intrinsics.cy = pp.y;
    let distortion = match opts.distortion {
        DistortionModel::Fixed(d) => d,
        _ => Distortion::ZERO,
    };
    let camera = Camera {
        intrinsics,
        distortion,
    };
    let mut e = finish(
        (camera, pose, start),
        (modes, covariance_modes),
        (&local_points, image, &local),
        opts,
        warnings,
        interrupt,
    )?;
    e.change_frame(&Matrix3::identity(), &Vector3::new(c.x, c.y, 0.0));
    let pose = Pose {
        rotation: e.rotation,
        translation: e.translation,
    };
    e.element_residuals = per_element(&e.camera(), &pose, points, image, el);
    Ok(e)
}

/// The linear start of a field alone, as [`estimate_field`] starts (the homography of its
/// points and plane lines, the implied correspondences, eq. 10), with the principal point at
/// `pp`, in the caller's frame: (intrinsics, pose, the implied correspondences (plane points,
/// pixels)). For estimators that refine many frames together ([`crate::sequence`]); the field
/// is assumed checked ([`check_field`]).
pub(crate) fn field_start(
    points: &[Vector2<f64>],
    image: &[Vector2<f64>],
    el: &Elements,
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Result<(crate::camera::Intrinsics, Pose, Correspondences)> {
    let a = anchors(points, el);
    let c = if a.is_empty() {
        Vector2::zeros()
    } else {
        a.iter().fold(Vector2::zeros(), |s, p| s + p) / a.len() as f64
    };
    let local_points: Vec<Vector2<f64>> = points.iter().map(|p| p - c).collect();
    let local = shifted(el, &c);
    let (object4, image4) = implied_correspondences(&local_points, image, &local)?;
    let mut warnings = Vec::new();
    let (mut intrinsics, pose, _) = linear_start(&object4, &image4, &pp, opts, &mut warnings)?;
    intrinsics.cx = pp.x;
    intrinsics.cy = pp.y;
    // X_cam = R (X - c) + t = R X + (t - R c).
    let translation = pose.translation - pose.rotation * Vector3::new(c.x, c.y, 0.0);
    let object = object4.iter().map(|p| p + c).collect();
    Ok((
        intrinsics,
        Pose {
            rotation: pose.rotation,
            translation,
        },
        (object, image4),
    ))
}
