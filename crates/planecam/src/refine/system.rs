//! The normal equations of the reprojection error, by blocks: one intrinsics block shared by
//! all views and one 6-parameter pose block per view (Triggs et al., "Bundle adjustment: a
//! modern synthesis", 2000, section 6.1: the Schur complement on the pose blocks).

use nalgebra::{Matrix6, SMatrix, SVector, Vector2, Vector3, Vector6};

use super::types::{Mode, Pose, Problem};
use crate::camera::{Camera, Intrinsics};

pub(crate) type Mat9 = SMatrix<f64, 9, 9>;
pub(crate) type Vec9 = SVector<f64, 9>;
pub(crate) type Mat96 = SMatrix<f64, 9, 6>;

/// One view's share of the normal equations, in the compact order (free intrinsics, then the
/// pose): the upper triangle of J^T J and J^T r, weighted by 1 / pixel_sigma^2.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ViewSystem {
    /// Intrinsics-intrinsics block (only the first `free.len()` rows and columns are used).
    pub u: Mat9,
    /// Intrinsics-pose block.
    pub w: Mat96,
    /// Pose-pose block.
    pub v: Matrix6<f64>,
    pub g_c: Vec9,
    pub g_p: Vector6<f64>,
    /// Sum of squared pixel residuals (unweighted), px^2.
    pub pixel_cost: f64,
}

/// The residual of one point and its two Jacobian rows in the compact order (the estimated
/// intrinsics, then rx, ry, rz, tx, ty, tz), for the camera with OpenCV's distortion
/// (the derivatives of [`Camera::project`], written out): `pick` holds the estimated
/// intrinsics' indices in f, alpha, cx, cy, k1, k2, p1, p2, k3. `None` if the point is not in
/// front of the camera.
#[inline(always)]
fn point_rows<const N: usize>(
    camera: &Camera,
    pick: &[usize; 9],
    pose: &Pose,
    p: &Vector2<f64>,
    q: &Vector2<f64>,
) -> Option<Row<N>> {
    let (xr, xc) = in_camera(pose, p)?;
    let k = &camera.intrinsics;
    let (f, fy) = (k.f, k.fy());
    let iz = 1.0 / xc.z;
    let n = Vector2::new(xc.x * iz, xc.y * iz);
    let (d, jn, jk) = camera.distortion.apply_with_jacobians(&n);
    let res = Vector2::new(k.cx + f * d.x - q.x, k.cy + fy * d.y - q.y);
    // d / d (log f, log alpha, cx, cy, k1, k2, p1, p2, k3) of u and of v (f and alpha are
    // optimised in the log: d / d log x = x d / dx).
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
    // d pixel / d X_cam = diag(f, fy) (d distorted / d n) (d n / d X_cam), with
    // d n / d X_cam = [[1/z, 0, -x/z], [0, 1/z, -y/z]].
    let row =
        |s: f64, j0: f64, j1: f64| [s * j0 * iz, s * j1 * iz, -s * (j0 * n.x + j1 * n.y) * iz];
    let (ju, jv) = (
        row(f, jn[(0, 0)], jn[(0, 1)]),
        row(fy, jn[(1, 0)], jn[(1, 1)]),
    );
    let (a, b) = rows_of(&du, &dv, pick, &xr, ju, jv);
    Some((a, b, res))
}

/// R X (plane points have z = 0: x r1 + y r2) and X_cam = R X + t of a plane point; `None`
/// unless it is in front of the camera.
#[inline(always)]
fn in_camera(pose: &Pose, p: &Vector2<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let r = &pose.rotation;
    let xr = r.column(0) * p.x + r.column(1) * p.y;
    let xc = xr + pose.translation;
    (xc.z > 0.0).then_some((xr, xc))
}

/// Both rows from their parts: the estimated intrinsics' entries of `du` and `dv` (the
/// derivatives of u and v by every intrinsic; `pick` holds the estimated ones' indices), then
/// the pose: d X_cam / d rotation increment = -[xr]x, so each rotation part is xr x (the row's
/// d / d X_cam, `ju` or `jv`); the translation part is d / d X_cam itself.
#[inline(always)]
fn rows_of<const N: usize, const M: usize>(
    du: &[f64; M],
    dv: &[f64; M],
    pick: &[usize; 9],
    xr: &Vector3<f64>,
    ju: [f64; 3],
    jv: [f64; 3],
) -> ([f64; N], [f64; N]) {
    let nc = N - 6;
    let mut a = [0.0; N];
    let mut b = [0.0; N];
    for k in 0..nc {
        a[k] = du[pick[k]];
        b[k] = dv[pick[k]];
    }
    let (ju, jv) = (Vector3::from(ju), Vector3::from(jv));
    let (ru, rv) = (xr.cross(&ju), xr.cross(&jv));
    a[nc..nc + 3].copy_from_slice(ru.as_slice());
    a[nc + 3..].copy_from_slice(ju.as_slice());
    b[nc..nc + 3].copy_from_slice(rv.as_slice());
    b[nc + 3..].copy_from_slice(jv.as_slice());
    (a, b)
}

/// [`point_rows`] for a camera without distortion and with no distortion coefficient
/// estimated (the pinhole of eq. (1)): the same rows with the distortion terms left out.
#[inline(always)]
fn pinhole_rows<const N: usize>(
    k: &Intrinsics,
    pick: &[usize; 9],
    pose: &Pose,
    p: &Vector2<f64>,
    q: &Vector2<f64>,
) -> Option<Row<N>> {
    let (xr, xc) = in_camera(pose, p)?;
    let (f, fy) = (k.f, k.fy());
    let iz = 1.0 / xc.z;
    let (nx, ny) = (xc.x * iz, xc.y * iz);
    let res = Vector2::new(k.cx + f * nx - q.x, k.cy + fy * ny - q.y);
    // d / d (log f, log alpha, cx, cy) of u and of v.
    let du = [f * nx, 0.0, 1.0, 0.0];
    let dv = [fy * ny, fy * ny, 0.0, 1.0];
    let (fz, fyz) = (f * iz, fy * iz);
    let (a, b) = rows_of(
        &du,
        &dv,
        pick,
        &xr,
        [fz, 0.0, -fz * nx],
        [0.0, fyz, -fyz * ny],
    );
    Some((a, b, res))
}

/// The normal equations of one view; `None` if a point is not in front of the camera.
pub(crate) fn view_system(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<ViewSystem> {
    // One monomorphized accumulation per block size (6 pose parameters plus the estimated
    // intrinsics), so that the rank-one updates are unrolled and vectorized.
    macro_rules! dispatch {
        ($($n:literal)*) => {
            match problem.free.len() + 6 {
                $($n => accumulate::<$n>(problem, camera, pose, view),)*
                _ => unreachable!("at most 9 intrinsics"),
            }
        };
    }
    dispatch!(6 7 8 9 10 11 12 13 14 15)
}

/// Points are accumulated [`LANES`] at a time, each in its own lane of every sum, so that the
/// rank-one updates of the triangle are vector operations (the lanes are added at the end).
const LANES: usize = 4;

/// The upper triangle of J^T J (by rows), J^T r and the pixel cost, by lanes.
struct Lanes<const N: usize> {
    h: [[[f64; LANES]; N]; N],
    g: [[f64; LANES]; N],
    cost: [f64; LANES],
}

impl<const N: usize> Lanes<N> {
    fn new() -> Self {
        Lanes {
            h: [[[0.0; LANES]; N]; N],
            g: [[0.0; LANES]; N],
            cost: [0.0; LANES],
        }
    }

    /// Adds the rows of [`LANES`] points (zero rows add nothing).
    #[inline(always)]
    fn add(&mut self, lanes: &[Row<N>; LANES]) {
        let a: [[f64; LANES]; N] = std::array::from_fn(|i| std::array::from_fn(|l| lanes[l].0[i]));
        let b: [[f64; LANES]; N] = std::array::from_fn(|i| std::array::from_fn(|l| lanes[l].1[i]));
        let rx: [f64; LANES] = std::array::from_fn(|l| lanes[l].2.x);
        let ry: [f64; LANES] = std::array::from_fn(|l| lanes[l].2.y);
        for l in 0..LANES {
            self.cost[l] += rx[l] * rx[l] + ry[l] * ry[l];
        }
        for i in 0..N {
            let (ai, bi) = (a[i], b[i]);
            for l in 0..LANES {
                self.g[i][l] += ai[l] * rx[l] + bi[l] * ry[l];
            }
            for j in i..N {
                let (aj, bj) = (a[j], b[j]);
                let hij = &mut self.h[i][j];
                for l in 0..LANES {
                    hij[l] += ai[l] * aj[l] + bi[l] * bj[l];
                }
            }
        }
    }

    /// The lanes summed: (the triangle of J^T J, J^T r, pixel cost).
    fn sum(&self) -> ([[f64; N]; N], [f64; N], f64) {
        let total = |x: &[f64; LANES]| (x[0] + x[1]) + (x[2] + x[3]);
        // The lower triangle is never read: summing it too keeps this a plain map.
        let h = self.h.each_ref().map(|row| row.each_ref().map(total));
        (h, self.g.each_ref().map(total), total(&self.cost))
    }
}

/// The residual of one point and its two Jacobian rows (see [`point_rows`]).
type Row<const N: usize> = ([f64; N], [f64; N], Vector2<f64>);

/// How the rows of a point are computed: [`pinhole_rows`] or [`point_rows`].
trait Rows<const N: usize> {
    fn rows(&self, p: &Vector2<f64>, q: &Vector2<f64>) -> Option<Row<N>>;
}

struct Pinhole<'a> {
    intrinsics: &'a Intrinsics,
    pick: [usize; 9],
    pose: &'a Pose,
}

impl<const N: usize> Rows<N> for Pinhole<'_> {
    #[inline(always)]
    fn rows(&self, p: &Vector2<f64>, q: &Vector2<f64>) -> Option<Row<N>> {
        pinhole_rows::<N>(self.intrinsics, &self.pick, self.pose, p, q)
    }
}

struct Distorted<'a> {
    camera: &'a Camera,
    pick: [usize; 9],
    pose: &'a Pose,
}

impl<const N: usize> Rows<N> for Distorted<'_> {
    #[inline(always)]
    fn rows(&self, p: &Vector2<f64>, q: &Vector2<f64>) -> Option<Row<N>> {
        point_rows::<N>(self.camera, &self.pick, self.pose, p, q)
    }
}

/// Adds every point of a view, [`LANES`] at a time; `None` if a point is not in front.
#[inline(always)]
fn add_points<const N: usize, R: Rows<N>>(
    acc: &mut Lanes<N>,
    rows: &R,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> Option<()> {
    let (mut ps, mut qs) = (object.chunks_exact(LANES), image.chunks_exact(LANES));
    for (p, q) in (&mut ps).zip(&mut qs) {
        acc.add(&[
            rows.rows(&p[0], &q[0])?,
            rows.rows(&p[1], &q[1])?,
            rows.rows(&p[2], &q[2])?,
            rows.rows(&p[3], &q[3])?,
        ]);
    }
    let (p, q) = (ps.remainder(), qs.remainder());
    if !p.is_empty() {
        // The last lanes are zero rows.
        let mut last = [([0.0; N], [0.0; N], Vector2::zeros()); LANES];
        for (lane, (p, q)) in last.iter_mut().zip(p.iter().zip(q)) {
            *lane = rows.rows(p, q)?;
        }
        acc.add(&last);
    }
    Some(())
}

/// [`accumulate_with`], compiled for AVX2 and FMA too and run that way where the processor has
/// them (twice the lanes per instruction, and fused multiply-adds, in the rank-one updates; the
/// sums then differ from the baseline build at rounding level only).
fn accumulate<const N: usize>(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<ViewSystem> {
    #[cfg(all(target_arch = "x86_64", not(feature = "baseline")))]
    {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn wide<const N: usize>(
            problem: &Problem<'_>,
            camera: &Camera,
            pose: &Pose,
            view: usize,
        ) -> Option<ViewSystem> {
            accumulate_with::<N>(problem, camera, pose, view)
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor has the features `wide` is compiled for (checked just
            // above); `wide` itself is safe code.
            return unsafe { wide::<N>(problem, camera, pose, view) };
        }
    }
    accumulate_with::<N>(problem, camera, pose, view)
}

#[inline(always)]
fn accumulate_with<const N: usize>(
    problem: &Problem<'_>,
    camera: &Camera,
    pose: &Pose,
    view: usize,
) -> Option<ViewSystem> {
    let free = problem.free.indices();
    let data = &problem.views[view];
    let mut pick = [0; 9];
    pick[..free.len()].copy_from_slice(free);
    let mut acc = Lanes::<N>::new();
    if free.iter().all(|&i| i < 4) && camera.distortion.is_zero() {
        let rows = Pinhole {
            intrinsics: &camera.intrinsics,
            pick,
            pose,
        };
        add_points(&mut acc, &rows, data.object, data.image)?;
    } else {
        let rows = Distorted { camera, pick, pose };
        add_points(&mut acc, &rows, data.object, data.image)?;
    }
    let (h, g, pixel_cost) = acc.sum();
    let wt = problem.weight();
    let nc = N - 6;
    let at = |i: usize, j: usize| if i <= j { h[i][j] } else { h[j][i] } * wt;
    Some(ViewSystem {
        u: Mat9::from_fn(|i, j| if i < nc && j < nc { at(i, j) } else { 0.0 }),
        w: Mat96::from_fn(|i, j| if i < nc { at(i, nc + j) } else { 0.0 }),
        v: Matrix6::from_fn(|i, j| at(nc + i, nc + j)),
        g_c: Vec9::from_fn(|i, _| if i < nc { g[i] * wt } else { 0.0 }),
        g_p: Vector6::from_fn(|i, _| g[nc + i] * wt),
        pixel_cost,
    })
}

/// The sum of squared pixel residuals of one view; `None` if a point is not in front.
pub(crate) fn view_cost(
    camera: &Camera,
    pose: &Pose,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
) -> Option<f64> {
    let r = &pose.rotation;
    let (r1, r2) = (r.column(0), r.column(1));
    let mut cost = 0.0;
    if camera.distortion.is_zero() {
        // The pinhole, without a branch per point.
        let k = &camera.intrinsics;
        let (f, fy) = (k.f, k.fy());
        let mut in_front = true;
        for (p, q) in object.iter().zip(image) {
            let xc = r1 * p.x + r2 * p.y + pose.translation;
            in_front &= xc.z > 0.0;
            let iz = 1.0 / xc.z;
            let (du, dv) = (k.cx + f * (xc.x * iz) - q.x, k.cy + fy * (xc.y * iz) - q.y);
            cost += du * du + dv * dv;
        }
        return in_front.then_some(cost);
    }
    for (p, q) in object.iter().zip(image) {
        let xc = r1 * p.x + r2 * p.y + pose.translation;
        cost += (camera.project(&xc)? - q).norm_squared();
    }
    Some(cost)
}

/// The prior terms: their contribution to the intrinsics block and gradient (compact order,
/// log parametrisation of f and alpha) and their cost sum ((x - mean) / sigma)^2.
pub(crate) fn prior_terms(problem: &Problem<'_>, camera: &Camera) -> (Vec9, Vec9, f64) {
    let params = camera.params();
    let mut diag = Vec9::zeros();
    let mut grad = Vec9::zeros();
    let mut cost = 0.0;
    for (k, &index) in problem.free.indices().iter().enumerate() {
        let (rho, j) = match problem.modes.0[index] {
            Mode::Prior { mean, sigma } => (
                (params[index] - mean) / sigma,
                if index < 2 { params[index] } else { 1.0 } / sigma,
            ),
            // Parameters under a log-normal prior are optimised in the log (f and alpha).
            Mode::LogPrior { median, sigma_log } => {
                ((params[index] / median).ln() / sigma_log, 1.0 / sigma_log)
            }
            _ => continue,
        };
        diag[k] = j * j;
        grad[k] = j * rho;
        cost += rho * rho;
    }
    (diag, grad, cost)
}
