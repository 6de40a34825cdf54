//! The parameters of a sequence and its normal equations.
//!
//! Per frame i: the rotation (an increment omega_i on the camera axes, R_i <- exp([omega_i]x)
//! R_i, as the engine's) and ln f_i: 4 parameters. Shared: the centre C (the plane's frame),
//! ln alpha, cx, cy, k1, k2, p1, p2, k3: 11 ([`SHARED_NAMES`]). The translation is not a
//! parameter: t_i = -R_i C.
//!
//! Each frame's normal equations come from the one engine ([`crate::refine`]) in its (9
//! intrinsics | 6 pose) order, and change variables with the constant Jacobian T_i of the
//! map (omega_i, ln f_i | C, ln alpha, cx, cy, dist) -> (intrinsics_i, pose_i):
//! d ln f = d ln f_i, d(other intrinsics) = d(shared), d rotation = omega_i and
//! dt_i = -[t_i]x omega_i - R_i dC (from t_i = -exp([omega_i]x) R_i (C + dC)); then
//! H' = T_i^T H T_i, g' = T_i^T g ([`frame_blocks`]; checked against finite differences in
//! the tests). Priors: alpha, the principal point and k1 as [`crate::estimate`]'s (on the
//! shared block), the default log-normal prior on f per frame ([`focal_prior`]), and the
//! optional smoothness priors between consecutive frames ([`smoothness_rows`]).

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, Vector2, Vector3, Vector4};

use super::frames::Frame;
use crate::camera::{Camera, Distortion, Intrinsics};
use crate::refine::{full_view_system, Mat15, Mode, Modes, Pose, Problem};
use crate::rotation::{rotation_to_rvec, rvec_to_rotation};

/// The number of shared parameters.
pub const NS: usize = 11;
/// The shared parameters, in the order of the shared block.
pub const SHARED_NAMES: [&str; NS] = [
    "Cx", "Cy", "Cz", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3",
];

pub(crate) type MatS = SMatrix<f64, NS, NS>;
pub(crate) type VecS = SVector<f64, NS>;
pub(crate) type Mat4S = SMatrix<f64, 4, NS>;

/// The state of a sequence fit: the shared camera (f unused) and centre, f and R per frame.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct State {
    pub centre: Vector3<f64>,
    /// alpha, cx, cy, k1, k2, p1, p2, k3 (the camera's params without f).
    pub shared: [f64; 8],
    pub f: Vec<f64>,
    pub r: Vec<Matrix3<f64>>,
}

impl State {
    pub fn camera(&self, i: usize) -> Camera {
        let s = &self.shared;
        Camera {
            intrinsics: Intrinsics {
                f: self.f[i],
                alpha: s[0],
                cx: s[1],
                cy: s[2],
            },
            distortion: Distortion {
                k1: s[3],
                k2: s[4],
                p1: s[5],
                p2: s[6],
                k3: s[7],
            },
        }
    }

    pub fn pose(&self, i: usize) -> Pose {
        Pose {
            rotation: self.r[i],
            translation: -self.r[i] * self.centre,
        }
    }

    /// The state moved by a step: per frame (omega, d ln f), shared (dC, d ln alpha, dcx, ...)
    /// for the frames of `active`.
    pub fn moved(&self, active: &[usize], dl: &[Vector4<f64>], ds: &VecS) -> State {
        let mut out = self.clone();
        out.centre += Vector3::new(ds[0], ds[1], ds[2]);
        out.shared[0] *= ds[3].exp();
        for k in 1..8 {
            out.shared[k] += ds[3 + k];
        }
        for (&i, d) in active.iter().zip(dl) {
            out.r[i] = rvec_to_rotation(&Vector3::new(d[0], d[1], d[2])) * self.r[i];
            out.f[i] *= d[3].exp();
        }
        out
    }
}

/// Which shared parameters are estimated, and the priors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Model {
    pub estimated: [bool; NS],
    /// Modes of the shared intrinsics in the engine's order (f's entry unused).
    pub modes: Modes,
    /// The log-normal prior on each f: (median, sigma of ln f).
    pub focal_prior: (f64, f64),
    /// The smoothness priors' sigmas: ln f, rotation (radians per component).
    pub smooth_log_f: Option<f64>,
    pub smooth_rotation: Option<f64>,
}

/// A frame's blocks after the change of variables, of its pixels alone (unweighted: pixel
/// sigma 1, no prior): local (4) x local, local x shared, shared x shared, and the gradients;
/// the pixel cost; the foot parameters of its curve pixels (the next state's searches start
/// there).
#[derive(Debug, Clone)]
pub(crate) struct FrameBlocks {
    pub a: Matrix4<f64>,
    pub b: Mat4S,
    pub u: MatS,
    pub g_l: Vector4<f64>,
    pub g_s: VecS,
    pub pixel_cost: f64,
    pub feet: Vec<f64>,
}

/// The every-intrinsic-free modes of the per-frame problems (so that the engine returns
/// every column; the sequence picks its own).
pub(crate) const ALL_FREE: Modes = Modes([Mode::Free; 9]);

/// The Jacobian T (15 x 15) of the engine's parameters (ln f, ln alpha, cx, cy, k1, k2, p1,
/// p2, k3, rx, ry, rz, tx, ty, tz) by the sequence's (omega (3), ln f | C (3), ln alpha, cx,
/// cy, k1, k2, p1, p2, k3) at a pose (R, t = -R C); columns of shared parameters that are not
/// estimated are zero.
pub(crate) fn change_of_variables(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    estimated: &[bool; NS],
) -> Mat15 {
    let mut j = Mat15::zeros();
    j[(0, 3)] = 1.0;
    for e in 1..9 {
        // engine intrinsic e <- shared 2 + e (alpha is shared 3), combined column 4 + 2 + e.
        if estimated[2 + e] {
            j[(e, 6 + e)] = 1.0;
        }
    }
    let tx = t.cross_matrix();
    for a in 0..3 {
        j[(9 + a, a)] = 1.0;
        for b in 0..3 {
            j[(12 + a, b)] = -tx[(a, b)];
            if estimated[b] {
                j[(12 + a, 4 + b)] = -r[(a, b)];
            }
        }
    }
    j
}

/// The blocks of frame `i`'s pixels (see the module docs and [`FrameBlocks`]), the foot
/// searches started at `warm` (a nearby state's feet; empty: from the pixels'
/// back-projections); `None` if a point is not in front.
pub(crate) fn frame_blocks(
    frame: &Frame,
    state: &State,
    i: usize,
    model: &Model,
    warm: &[f64],
) -> Option<FrameBlocks> {
    let views = [frame.view_data()];
    let problem =
        Problem::new(&views, ALL_FREE, 1.0).with_elements(std::slice::from_ref(&frame.elements));
    let pose = state.pose(i);
    let mut feet = warm.to_vec();
    let (h, g, pixel_cost) =
        full_view_system(&problem, &state.camera(i), &pose, 0, Some(&mut feet))?;
    let t = change_of_variables(&pose.rotation, &pose.translation, &model.estimated);
    let ht = h * t;
    let hh = t.transpose() * ht;
    let gg = t.transpose() * g;
    Some(FrameBlocks {
        a: hh.fixed_view::<4, 4>(0, 0).into_owned(),
        b: hh.fixed_view::<4, NS>(0, 4).into_owned(),
        u: hh.fixed_view::<NS, NS>(4, 4).into_owned(),
        g_l: gg.fixed_rows::<4>(0).into_owned(),
        g_s: gg.fixed_rows::<NS>(4).into_owned(),
        pixel_cost,
        feet,
    })
}

/// The log-normal prior on frame `i`'s f: ((ln f - ln median) / sigma)^2, with its
/// information and gradient in ln f: (cost, information, gradient).
pub(crate) fn focal_prior(state: &State, i: usize, model: &Model) -> (f64, f64, f64) {
    let (median, sl) = model.focal_prior;
    let rho = (state.f[i] / median).ln() / sl;
    (rho * rho, 1.0 / (sl * sl), rho / sl)
}

/// The pixel cost of frame `i` (px^2); `None` if a point is not in front.
pub(crate) fn frame_pixel_cost(frame: &Frame, state: &State, i: usize) -> Option<f64> {
    let views = [frame.view_data()];
    let problem =
        Problem::new(&views, ALL_FREE, 1.0).with_elements(std::slice::from_ref(&frame.elements));
    problem.pixel_cost(&state.camera(i), &[state.pose(i)])
}

/// The cost of the priors on the shared intrinsics (whitened, summed squares) and their
/// diagonal information and gradient in the shared block (alpha in the log).
pub(crate) fn shared_priors(state: &State, model: &Model) -> (VecS, VecS, f64) {
    let mut diag = VecS::zeros();
    let mut grad = VecS::zeros();
    let mut cost = 0.0;
    for e in 1..9 {
        let s = 2 + e;
        if !model.estimated[s] {
            continue;
        }
        let x = state.shared[e - 1];
        let (rho, j) = match model.modes.0[e] {
            Mode::Prior { mean, sigma } => ((x - mean) / sigma, 1.0 / sigma),
            Mode::LogPrior { median, sigma_log } => {
                ((x / median).ln() / sigma_log, 1.0 / sigma_log)
            }
            _ => continue,
        };
        diag[s] = j * j;
        grad[s] = j * rho;
        cost += rho * rho;
    }
    (diag, grad, cost)
}

/// The inverse of the left Jacobian of SO(3) at phi: exp(delta) exp([phi]x) =
/// exp([phi + J_l^-1(phi) delta]x) to first order in delta.
fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = phi.cross_matrix();
    if theta < 1e-6 {
        return Matrix3::identity() - 0.5 * k + k * k / 12.0;
    }
    let c = 1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin());
    Matrix3::identity() - 0.5 * k + c * k * k
}

/// The residuals of the smoothness priors between frames a and b (b after a): ln(f_b / f_a) /
/// sigma_f and the rotation vector of R_b R_a^T / sigma_r (when on; over a gap of g frames
/// the sigmas are times sqrt(g)), with their rows by
/// (local a, local b): r (4), J_a (4 x 4), J_b (4 x 4), rows not used zero.
pub(crate) fn smoothness_rows(
    state: &State,
    a: usize,
    b: usize,
    model: &Model,
) -> (Vector4<f64>, Matrix4<f64>, Matrix4<f64>) {
    let mut r = Vector4::zeros();
    let mut ja = Matrix4::zeros();
    let mut jb = Matrix4::zeros();
    if let Some(s) = model.smooth_rotation {
        // Q = R_b R_a^T; Q' = exp(omega_b) Q exp(-omega_a) = exp(omega_b - Q omega_a) Q, so
        // d phi = J_l^-1(phi) (omega_b - Q omega_a).
        let q = state.r[b] * state.r[a].transpose();
        let phi = rotation_to_rvec(&q);
        let jl = left_jacobian_inverse(&phi) / s;
        let jq = -jl * q;
        for i in 0..3 {
            r[i] = phi[i] / s;
            for k in 0..3 {
                jb[(i, k)] = jl[(i, k)];
                ja[(i, k)] = jq[(i, k)];
            }
        }
    }
    if let Some(s) = model.smooth_log_f {
        r[3] = (state.f[b] / state.f[a]).ln() / s;
        jb[(3, 3)] = 1.0 / s;
        ja[(3, 3)] = -1.0 / s;
    }
    // A random walk: over a gap of frames left out (flagged), the variance grows with it.
    let scale = 1.0 / ((b - a) as f64).sqrt();
    (r * scale, ja * scale, jb * scale)
}

/// The cost of the smoothness priors between consecutive frames of `active`.
pub(crate) fn smoothness_cost(state: &State, active: &[usize], model: &Model) -> f64 {
    if model.smooth_log_f.is_none() && model.smooth_rotation.is_none() {
        return 0.0;
    }
    active
        .windows(2)
        .map(|w| smoothness_rows(state, w[0], w[1], model).0.norm_squared())
        .sum()
}

/// The image-centre principal point of a `w` x `h` image.
pub(crate) fn image_centre((w, h): (f64, f64)) -> Vector2<f64> {
    Vector2::new((w - 1.0) / 2.0, (h - 1.0) / 2.0)
}
