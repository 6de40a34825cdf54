//! The scalar path of the normal equations, for residuals the vectorised point path of
//! `system.rs` does not cover (it assumes plane points, z = 0): the projection of any 3-D point
//! with its derivatives ([`project`]), the rows of points off the plane, and one residual row
//! at a time added into a view's blocks ([`add_row`]). The formulas are those of
//! `system.rs`'s `point_rows` (the derivatives of [`Camera::project`], written out).

// Index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Vector2, Vector3};

use super::system::ViewSystem;
use super::types::Pose;
use crate::camera::Camera;

/// A pixel with its derivatives: `du`, `dv` by the nine intrinsics (log f, log alpha, cx, cy,
/// k1, k2, p1, p2, k3), `ju`, `jv` by the point in the camera frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projection {
    pub pixel: Vector2<f64>,
    pub du: [f64; 9],
    pub dv: [f64; 9],
    pub ju: Vector3<f64>,
    pub jv: Vector3<f64>,
}

/// The projection of a point in the camera frame and its derivatives; `None` unless it is in
/// front (z > 0).
#[inline]
pub(crate) fn project(camera: &Camera, xc: &Vector3<f64>) -> Option<Projection> {
    if !(xc.z > 0.0) {
        return None;
    }
    let k = &camera.intrinsics;
    let (f, fy) = (k.f, k.fy());
    let iz = 1.0 / xc.z;
    let n = Vector2::new(xc.x * iz, xc.y * iz);
    let (d, jn, jk) = camera.distortion.apply_with_jacobians(&n);
    #[rustfmt::skip]
    let du = [
        f * d.x, 0.0, 1.0, 0.0,
        f * jk[(0, 0)], f * jk[(0, 1)], f * jk[(0, 2)], f * jk[(0, 3)], f * jk[(0, 4)],
    ];
    #[rustfmt::skip]
    let dv = [
        fy * d.y, fy * d.y, 0.0, 1.0,
        fy * jk[(1, 0)], fy * jk[(1, 1)], fy * jk[(1, 2)], fy * jk[(1, 3)], fy * jk[(1, 4)],
    ];
    let row = |s: f64, j0: f64, j1: f64| {
        Vector3::new(s * j0 * iz, s * j1 * iz, -s * (j0 * n.x + j1 * n.y) * iz)
    };
    Some(Projection {
        pixel: Vector2::new(k.cx + f * d.x, k.cy + fy * d.y),
        du,
        dv,
        ju: row(f, jn[(0, 0)], jn[(0, 1)]),
        jv: row(fy, jn[(1, 0)], jn[(1, 1)]),
    })
}

/// The pixel of a point in the camera frame and its derivatives by that point only (rows u
/// and v); `None` unless it is in front. The cheap part of [`project`], for searches.
#[inline]
pub(crate) fn project_point(
    camera: &Camera,
    xc: &Vector3<f64>,
) -> Option<(Vector2<f64>, Vector3<f64>, Vector3<f64>)> {
    if !(xc.z > 0.0) {
        return None;
    }
    let k = &camera.intrinsics;
    let (f, fy) = (k.f, k.fy());
    let iz = 1.0 / xc.z;
    let n = Vector2::new(xc.x * iz, xc.y * iz);
    let (d, jn) = if camera.distortion.is_zero() {
        (n, nalgebra::Matrix2::identity())
    } else {
        let (d, jn, _) = camera.distortion.apply_with_jacobians(&n);
        (d, jn)
    };
    let row = |s: f64, j0: f64, j1: f64| {
        Vector3::new(s * j0 * iz, s * j1 * iz, -s * (j0 * n.x + j1 * n.y) * iz)
    };
    Some((
        Vector2::new(k.cx + f * d.x, k.cy + fy * d.y),
        row(f, jn[(0, 0)], jn[(0, 1)]),
        row(fy, jn[(1, 0)], jn[(1, 1)]),
    ))
}

/// The Jacobian row of the residual n . pixel (a weighted sum of the pixel's rows) in the
/// compact order (the estimated intrinsics `free`, then rx, ry, rz, tx, ty, tz), for the world
/// point whose rotated coordinates are `xr` = R X: d X_cam / d rotation increment = -[xr]x,
/// so the rotation part is xr x (n . d pixel / d X_cam).
pub(crate) fn row_of(
    p: &Projection,
    n: &Vector2<f64>,
    xr: &Vector3<f64>,
    free: &[usize],
) -> [f64; 15] {
    let nc = free.len();
    let mut a = [0.0; 15];
    for (k, &i) in free.iter().enumerate() {
        a[k] = n.x * p.du[i] + n.y * p.dv[i];
    }
    let j = p.ju * n.x + p.jv * n.y;
    let r = xr.cross(&j);
    a[nc..nc + 3].copy_from_slice(r.as_slice());
    a[nc + 3..nc + 6].copy_from_slice(j.as_slice());
    a
}

/// Adds one residual `r` with its row `a` (compact order, `nc` estimated intrinsics) into a
/// view's blocks, weighted by `weight` (1 / pixel_sigma^2); the unweighted r^2 into its pixel
/// cost.
pub(crate) fn add_row(s: &mut ViewSystem, a: &[f64; 15], r: f64, nc: usize, weight: f64) {
    let (ac, ap) = (&a[..nc], &a[nc..nc + 6]);
    for i in 0..nc {
        let wi = weight * ac[i];
        for j in 0..nc {
            s.u[(i, j)] += wi * ac[j];
        }
        for j in 0..6 {
            s.w[(i, j)] += wi * ap[j];
        }
        s.g_c[i] += wi * r;
    }
    for i in 0..6 {
        let wi = weight * ap[i];
        for j in 0..6 {
            s.v[(i, j)] += wi * ap[j];
        }
        s.g_p[i] += wi * r;
    }
    s.pixel_cost += r * r;
}

/// The residuals (projected minus observed) of the points off the plane; `None` if one is not
/// in front of the camera.
pub(crate) fn off_plane_residuals(
    camera: &Camera,
    pose: &Pose,
    points: &[Vector3<f64>],
    image: &[Vector2<f64>],
) -> Option<f64> {
    let mut cost = 0.0;
    for (x, q) in points.iter().zip(image) {
        let xc = pose.rotation * x + pose.translation;
        cost += (camera.project(&xc)? - q).norm_squared();
    }
    Some(cost)
}

/// Adds the two rows of each point off the plane; `None` if one is not in front.
pub(crate) fn add_off_plane(
    s: &mut ViewSystem,
    camera: &Camera,
    pose: &Pose,
    points: &[Vector3<f64>],
    image: &[Vector2<f64>],
    free: &[usize],
    weight: f64,
) -> Option<()> {
    for (x, q) in points.iter().zip(image) {
        let xr = pose.rotation * x;
        let p = project(camera, &(xr + pose.translation))?;
        let res = p.pixel - q;
        for (axis, r) in [(Vector2::x(), res.x), (Vector2::y(), res.y)] {
            add_row(s, &row_of(&p, &axis, &xr, free), r, free.len(), weight);
        }
    }
    Some(())
}
