//! The normal equations of a refinement summed over the views (with the priors' terms), the
//! elimination of the pose blocks (the Schur complement, Triggs et al. 2000, section 6.1), the
//! damped step and the parameter update: what the LM loop ([`super::refine_interruptible`]) and
//! the covariance ([`super::covariance`]) share.

use nalgebra::{Matrix6, Vector3, Vector6};

use super::curves::add_elements;
use super::dense::Cholesky;
use super::system::{prior_terms, view_system, Mat9, Mat96, Vec9, ViewSystem};
use super::types::{Pose, Problem};
use crate::camera::Camera;
use crate::rotation::rvec_to_rotation;

/// The normal equations summed over views, with the prior terms: the reduced (Schur) system
/// needs them all.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct System {
    pub(super) u: Mat9,
    pub(super) g_c: Vec9,
    pub(super) views: Vec<ViewSystem>,
    pub(super) cost: f64,
}

pub(super) fn assemble(problem: &Problem<'_>, camera: &Camera, poses: &[Pose]) -> Option<System> {
    let mut u = Mat9::zeros();
    let mut g_c = Vec9::zeros();
    let mut views = Vec::with_capacity(poses.len());
    let mut pixel_cost = 0.0;
    for (i, pose) in poses.iter().enumerate() {
        let s = view_block(problem, camera, pose, i, None)?;
        u += s.u;
        g_c += s.g_c;
        pixel_cost += s.pixel_cost;
        views.push(s);
    }
    let (diag, grad, prior_cost) = prior_terms(problem, camera);
    for k in 0..problem.free.len() {
        u[(k, k)] += diag[k];
    }
    g_c += grad;
    Some(System {
        u,
        g_c,
        views,
        cost: pixel_cost * problem.weight() + prior_cost,
    })
}

/// One view's normal equations: its points by the vectorised path, then its other elements
/// (lines, circles, points off the plane) by the scalar one, into the same blocks; `feet` the
/// foot parameters of its curve pixels (see [`add_elements`]).
pub(super) fn view_block(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
    feet: Option<&mut Vec<f64>>,
) -> Option<ViewSystem> {
    let mut s = view_system(problem, camera, pose, view)?;
    if let Some(el) = problem.elements.get(view).filter(|el| !el.is_empty()) {
        add_elements(
            &mut s,
            camera,
            pose,
            el,
            (problem.free.indices(), problem.weight()),
            feet,
        )?;
    }
    Some(s)
}

/// One view's normal equations in the full order (the nine intrinsics of
/// [`crate::camera::INTRINSIC_NAMES`], f and alpha in the log, then rx, ry, rz, tx, ty, tz),
/// zero rows and columns for the intrinsics the problem keeps fixed: the same rows as
/// [`view_block`] (the vectorised points, then the elements), for estimators that change
/// variables per view before eliminating (the sequences of [`crate::sequence`]). Weighted by
/// 1 / pixel_sigma^2; with the unweighted pixel cost; `feet` as [`view_block`]'s. `None` if a
/// point is not in front.
pub(crate) fn full_view_system(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
    feet: Option<&mut Vec<f64>>,
) -> Option<(Mat15, Vec15, f64)> {
    let s = view_block(problem, camera, pose, view, feet)?;
    let free = problem.free.indices();
    let nc = free.len();
    let mut h = Mat15::zeros();
    let mut g = Vec15::zeros();
    for (a, &ia) in free.iter().enumerate() {
        for (b, &ib) in free.iter().enumerate() {
            h[(ia, ib)] = s.u[(a, b)];
        }
        for j in 0..6 {
            h[(ia, 9 + j)] = s.w[(a, j)];
            h[(9 + j, ia)] = s.w[(a, j)];
        }
        g[ia] = s.g_c[a];
    }
    debug_assert!(nc <= 9);
    for i in 0..6 {
        for j in 0..6 {
            h[(9 + i, 9 + j)] = s.v[(i, j)];
        }
        g[9 + i] = s.g_p[i];
    }
    Some((h, g, s.pixel_cost))
}

/// A 15 x 15 matrix of [`full_view_system`].
pub(crate) type Mat15 = nalgebra::SMatrix<f64, 15, 15>;
/// A 15-vector of [`full_view_system`].
pub(crate) type Vec15 = nalgebra::SVector<f64, 15>;

/// Eliminates one view's pose block V (positive definite, else `None`) from the reduced
/// system over the first `nc` rows (the rows of fixed intrinsics are zero: skipping them saves
/// most of the work when few intrinsics are free). With V = L L^T, y = L^-1 W^T (one column
/// per free intrinsic) and z = L^-1 g_p: S -= y^T y (= W V^-1 W^T) and b += y^T z
/// (= W V^-1 g_p). Returns (L, y, z).
pub(super) fn eliminate(
    s: &mut Mat9,
    b: &mut Vec9,
    v: &Matrix6<f64>,
    w: &Mat96,
    g_p: &Vector6<f64>,
    nc: usize,
) -> Option<(Cholesky<6>, [Vector6<f64>; 9], Vector6<f64>)> {
    let c = Cholesky::<6>::new(v, 6)?;
    let z = c.forward(g_p);
    let mut y = [Vector6::zeros(); 9];
    for (a, ya) in y.iter_mut().enumerate().take(nc) {
        *ya = c.forward(&Vector6::from_fn(|l, _| w[(a, l)]));
    }
    for a in 0..nc {
        for cc in 0..=a {
            let d = y[a].dot(&y[cc]);
            s[(a, cc)] -= d;
            if cc != a {
                s[(cc, a)] -= d;
            }
        }
        b[a] += y[a].dot(&z);
    }
    Some((c, y, z))
}

/// One damped step: (intrinsics step in the compact order, pose steps); `None` if the damped
/// system is not positive definite.
pub(super) fn step(system: &System, nc: usize, lambda: f64) -> Option<(Vec9, Vec<Vector6<f64>>)> {
    let damp = |d: f64| lambda * d.max(1e-12);
    let mut s = system.u;
    for k in 0..nc {
        s[(k, k)] += damp(system.u[(k, k)]);
    }
    let mut b = -system.g_c;
    // Each view's damped pose block eliminated; its pose step is then -L^-T (z + y dc).
    let mut parts = Vec::with_capacity(system.views.len());
    for v in &system.views {
        let mut vd = v.v;
        for k in 0..6 {
            vd[(k, k)] += damp(v.v[(k, k)]);
        }
        parts.push(eliminate(&mut s, &mut b, &vd, &v.w, &v.g_p, nc)?);
    }
    let dc = Cholesky::<9>::new(&s, nc)?.solve(&b);
    let dp = parts
        .iter()
        .map(|(c, y, z)| -c.backward(&(0..nc).fold(*z, |acc, a| acc + y[a] * dc[a])))
        .collect();
    Some((dc, dp))
}

/// The camera moved by an intrinsics step (compact order).
pub(super) fn apply_intrinsics(problem: &Problem<'_>, camera: &Camera, dc: &Vec9) -> Camera {
    let mut params = camera.params();
    for (k, &index) in problem.free.indices().iter().enumerate() {
        if index < 2 {
            params[index] *= dc[k].exp();
        } else {
            params[index] += dc[k];
        }
    }
    Camera::from_params(&params)
}

/// The camera and poses moved by a step (compact intrinsics order).
pub(super) fn apply(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    dc: &Vec9,
    dp: &[Vector6<f64>],
) -> (Camera, Vec<Pose>) {
    let poses = poses
        .iter()
        .zip(dp)
        .map(|(pose, d)| Pose {
            rotation: rvec_to_rotation(&Vector3::new(d[0], d[1], d[2])) * pose.rotation,
            translation: pose.translation + Vector3::new(d[3], d[4], d[5]),
        })
        .collect();
    (apply_intrinsics(problem, camera, dc), poses)
}

/// The largest step component, relative where the parameter has a scale: log f and log alpha
/// as they are, cx, cy relative to f, distortion as it is, rotation in radians, t relative to
/// |t|.
pub(super) fn step_size(
    problem: &Problem<'_>,
    camera: &Camera,
    poses: &[Pose],
    dc: &Vec9,
    dp: &[Vector6<f64>],
) -> f64 {
    let f = camera.intrinsics.f;
    let mut size = 0.0f64;
    for (k, &index) in problem.free.indices().iter().enumerate() {
        let s = if index == 2 || index == 3 {
            dc[k] / f
        } else {
            dc[k]
        };
        size = size.max(s.abs());
    }
    for (pose, d) in poses.iter().zip(dp) {
        let tnorm = pose.translation.norm().max(1e-300);
        size = size
            .max(d[0].abs().max(d[1].abs()).max(d[2].abs()))
            .max(d.fixed_rows::<3>(3).norm() / tnorm);
    }
    size
}
