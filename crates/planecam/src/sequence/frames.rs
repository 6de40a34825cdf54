//! The frames of a sequence as the joint fit uses them: checked and copied out of the
//! caller's [`View`]s ([`Frame`]), each solved alone with [`crate::estimate`] for the start
//! ([`solve_alone`]), its camera centre C = -R^T t and that centre's covariance from the
//! estimate's ([`centre_of`]), and the robust combination of the centres (a weighted median).

use nalgebra::{Matrix3, Matrix4, SMatrix, Vector2, Vector3, Vector4};

use crate::camera::Camera;
use crate::error::{Arg, Error, Result};
use crate::estimate::field::{check_field, field_start, Correspondences};
use crate::estimate::{estimate, AlphaModel, DistortionModel, Estimate, EstimateOptions};
use crate::interrupt::Interrupt;
use crate::observations::{Elements, ObjectPoints, View};
use crate::refine::{full_view_system, Mode, Modes, Problem, ViewData};
use crate::rotation::{nearest_rotation, rvec_to_rotation};

/// One frame's observations, in the plane's frame (no centring: every frame shares it).
#[derive(Debug, Clone)]
pub(crate) struct Frame {
    pub points: Vec<Vector2<f64>>,
    pub image: Vec<Vector2<f64>>,
    pub elements: Elements,
}

impl Frame {
    /// The number of observations the RMS error is over: points (on the plane or off it) and
    /// curve pixels (as [`crate::estimate`]).
    pub fn observations(&self) -> usize {
        self.points.len() + self.elements.residuals() - self.elements.off_plane.len()
    }

    /// The RMS error (px) of a pixel cost (px^2) over the frame's observations.
    pub fn rms(&self, pixel_cost: f64) -> f64 {
        (pixel_cost / self.observations().max(1) as f64).sqrt()
    }

    /// The number of residuals: 2 per point, 1 per curve pixel.
    pub fn residuals(&self) -> usize {
        2 * self.points.len() + self.elements.residuals()
    }

    pub fn view_data(&self) -> ViewData<'_> {
        ViewData {
            object: &self.points,
            image: &self.image,
        }
    }
}

/// The frames checked and copied: a typed error naming the frame (`frames[i]: ...`) for
/// 3-D object points (a sequence takes plane coordinates), unequal counts or a coordinate
/// that is not finite; an empty sequence is an error too. A frame without observations is
/// not: it is flagged by the caller.
pub(crate) fn read_frames(frames: &[View<'_>]) -> Result<Vec<Frame>> {
    if frames.is_empty() {
        return Err(Error::InvalidValue {
            arg: Arg::Frames,
            problem:
                "is empty: give at least one frame (a list of dicts of estimate's observations)"
                    .into(),
        });
    }
    frames
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let (points, elements) = match v.object {
                ObjectPoints::Plane(p) => (p, Elements::default()),
                ObjectPoints::Field { points, elements } => (points, elements.clone()),
                ObjectPoints::Space(_) => {
                    return Err(Error::InvalidValue {
                        arg: Arg::ObjectPoints,
                        problem: "must be (N, 2) plane coordinates in a sequence (points off the plane go in off_plane)".into(),
                    }
                    .in_frame(i))
                }
            };
            check_field(points, v.image, &elements).map_err(|e| e.in_frame(i))?;
            Ok(Frame {
                points: points.to_vec(),
                image: v.image.to_vec(),
                elements,
            })
        })
        .collect()
}

/// The options of the single-frame estimates: [`crate::estimate`]'s defaults for a photo of
/// `size` with the sequence's alpha, principal point prior and distortion.
pub(crate) fn alone_options(
    size: (f64, f64),
    alpha: AlphaModel,
    pp_sigma: f64,
    distortion: bool,
) -> EstimateOptions {
    EstimateOptions {
        alpha,
        principal_point_sigma: pp_sigma,
        distortion: if distortion {
            DistortionModel::Auto
        } else {
            DistortionModel::None
        },
        ..EstimateOptions::default()
    }
    .with_image_size(Some(size))
}

/// The frame solved alone, `None` if it cannot be (too few elements, degenerate, ...);
/// `Err` only when interrupted.
pub(crate) fn solve_alone(
    frame: &Frame,
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    interrupt: &dyn Interrupt,
) -> Result<Option<Estimate>> {
    if frame.observations() == 0 {
        return Ok(None);
    }
    let object = ObjectPoints::Field {
        points: &frame.points,
        elements: &frame.elements,
    };
    match estimate(object, &frame.image, pp, opts, interrupt) {
        Ok(e) if e.intrinsics.f.is_finite() && e.reprojection_rms.is_finite() => Ok(Some(e)),
        Ok(_) => Ok(None),
        Err(Error::Interrupted) => Err(Error::Interrupted),
        Err(_) => Ok(None),
    }
}

/// A frame's own start: the linear solution of [`crate::estimate`] (no refinement), its
/// camera centre and that centre's covariance.
#[derive(Debug, Clone)]
pub(crate) struct Start {
    pub f: f64,
    pub rotation: Matrix3<f64>,
    pub centre: Vector3<f64>,
    /// From the information of the frame's observations at the start with f and the pose free
    /// (the other intrinsics at the start's: pp at its prior's mean, alpha 1, no distortion),
    /// scaled by the start's residual variance; `None` if there are too few residuals or the
    /// information is singular.
    pub centre_cov: Option<Matrix3<f64>>,
    /// The correspondences the start implies (plane points, pixels: [`field_start`]'s).
    pub implied: Correspondences,
}

/// The frame's linear start (see [`Start`]), `None` if it cannot be started alone (too few
/// elements, degenerate, no real solution, behind the camera).
pub(crate) fn start_alone(
    frame: &Frame,
    pp: Vector2<f64>,
    opts: &EstimateOptions,
) -> Option<Start> {
    if frame.observations() == 0 {
        return None;
    }
    let (intrinsics, pose, implied) =
        field_start(&frame.points, &frame.image, &frame.elements, pp, opts).ok()?;
    if !(intrinsics.f.is_finite() && intrinsics.f > 0.0) {
        return None;
    }
    let centre = -pose.rotation.transpose() * pose.translation;
    let mut modes = Modes::FIXED;
    modes.0[0] = Mode::Free;
    let views = [frame.view_data()];
    let problem =
        Problem::new(&views, modes, 1.0).with_elements(std::slice::from_ref(&frame.elements));
    let camera = Camera::pinhole(intrinsics);
    let dof = frame.residuals() as f64 - 7.0;
    let centre_cov =
        full_view_system(&problem, &camera, &pose, 0, None).and_then(|(h, _, cost)| {
            if !(dof > 0.0) {
                return None;
            }
            let idx = [0, 9, 10, 11, 12, 13, 14];
            let m = SMatrix::<f64, 7, 7>::from_fn(|i, j| h[(idx[i], idx[j])]);
            let inv = m.cholesky()?.inverse() * (cost / dof);
            let pose_cov = inv.fixed_view::<6, 6>(1, 1).into_owned();
            let (_, cov) = centre_and_cov(&pose.rotation, &pose.translation, &pose_cov);
            cov.iter().all(|v| v.is_finite()).then_some(cov)
        });
    Some(Start {
        f: intrinsics.f,
        rotation: pose.rotation,
        centre,
        centre_cov,
        implied,
    })
}

/// The f and rotation of a frame's start moved to a given camera centre: Levenberg-Marquardt
/// over (the rotation's increment on the camera axes, ln f) on the start's implied
/// correspondences, for the pinhole camera of `alpha` and principal point `pp`. The start's
/// centre is off by its noise (by much more when the lens bends the lines or the frame is near
/// eq. 11's degenerate case), so its rotation seen from the shared centre misses the pixels;
/// moved, it misses them by about the start's own residuals, and the joint fit starts near its
/// minimum. Started from the better of the start's own rotation and the rotation that best
/// aligns the rays (Wahba's problem, as [`nearest_rotation`]), at the start's f and at
/// `typical_f` (a start's f can be far off where its centre is). Returns (f, rotation);
/// `None` if every point is behind the camera from every start.
pub(crate) fn start_at_centre(
    start: &Start,
    centre: &Vector3<f64>,
    (alpha, pp): (f64, &Vector2<f64>),
    typical_f: f64,
) -> Option<(f64, Matrix3<f64>)> {
    let (object, pixels) = &start.implied;
    let world: Vec<Vector3<f64>> = object
        .iter()
        .map(|x| Vector3::new(x.x, x.y, 0.0) - centre)
        .collect();
    // The cost (px^2) and the normal equations in (omega, ln f).
    let system = |f: f64, r: &Matrix3<f64>| -> Option<(f64, Matrix4<f64>, Vector4<f64>)> {
        let (mut cost, mut h, mut g) = (0.0, Matrix4::zeros(), Vector4::zeros());
        for (x, q) in world.iter().zip(pixels) {
            let y = r * x;
            if !(y.z > 0.0) {
                return None;
            }
            let (u, v) = (y.x / y.z, y.y / y.z);
            let e = Vector2::new(f * u + pp.x - q.x, alpha * f * v + pp.y - q.y);
            cost += e.norm_squared();
            // d Y / d omega = -[Y]x, then d(u, v) / d Y.
            let dy = -y.cross_matrix();
            let du = Vector3::new(1.0 / y.z, 0.0, -u / y.z).transpose() * dy;
            let dv = Vector3::new(0.0, 1.0 / y.z, -v / y.z).transpose() * dy;
            let af = alpha * f;
            let rows = [
                Vector4::new(f * du[0], f * du[1], f * du[2], f * u),
                Vector4::new(af * dv[0], af * dv[1], af * dv[2], af * v),
            ];
            for (row, ek) in rows.iter().zip([e.x, e.y]) {
                h += row * row.transpose();
                g += row * ek;
            }
        }
        Some((cost, h, g))
    };
    // The rotation taking the world directions onto the pixels' rays at f.
    let aligned = |f: f64| -> Option<Matrix3<f64>> {
        let m = world
            .iter()
            .zip(pixels)
            .fold(Matrix3::zeros(), |m, (x, q)| {
                let ray = Vector3::new((q.x - pp.x) / f, (q.y - pp.y) / (alpha * f), 1.0);
                m + ray.normalize() * x.normalize().transpose()
            });
        nearest_rotation(&m)
    };
    let mut candidates = vec![(start.f, start.rotation)];
    for f in [start.f, typical_f] {
        if f.is_finite() && f > 0.0 {
            candidates.extend(aligned(f).map(|r| (f, r)));
        }
    }
    let ((mut f, mut r), (mut cost, mut h, mut g)) = candidates
        .into_iter()
        .filter_map(|(f, r)| system(f, &r).map(|s| ((f, r), s)))
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))?;
    let mut lambda = 1e-6;
    for _ in 0..50 {
        let mut damped = h;
        for k in 0..4 {
            damped[(k, k)] += lambda * h[(k, k)].max(1e-12);
        }
        let Some(step) = damped.cholesky().map(|c| -c.solve(&g)) else {
            lambda *= 10.0;
            continue;
        };
        let r_next = rvec_to_rotation(&Vector3::new(step[0], step[1], step[2])) * r;
        let f_next = f * step[3].exp();
        match system(f_next, &r_next) {
            Some((c, hn, gn)) if c <= cost => {
                let small = step.amax() < 1e-10 || cost - c <= 1e-10 * cost;
                (f, r, cost, h, g) = (f_next, r_next, c, hn, gn);
                lambda = (lambda * 0.1).max(1e-12);
                if small {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e8 {
                    break;
                }
            }
        }
    }
    (f.is_finite() && f > 0.0).then_some((f, r))
}

/// The camera centre of an estimate and its covariance (from the pose block of the
/// estimate's covariance; see [`centre_and_cov`]).
pub(crate) fn centre_of(e: &Estimate) -> (Vector3<f64>, Matrix3<f64>) {
    centre_and_cov(
        &e.rotation,
        &e.translation,
        &e.covariance.fixed_view::<6, 6>(9, 9).into_owned(),
    )
}

/// The camera centre C = -R^T t of a pose and its covariance from the pose's 6 x 6 (rx, ry,
/// rz, tx, ty, tz; the rotation an increment R <- exp([d]x) R on the camera axes).
pub(crate) fn centre_and_cov(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    pose_cov: &SMatrix<f64, 6, 6>,
) -> (Vector3<f64>, Matrix3<f64>) {
    let c = -r.transpose() * t;
    // C' = -R^T exp(-[d]x) (t + dt) = C + R^T [d]x t - R^T dt = C - R^T [t]x d - R^T dt.
    let mut j = SMatrix::<f64, 3, 6>::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(-r.transpose() * t.cross_matrix()));
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-r.transpose()));
    (c, j * pose_cov * j.transpose())
}

/// The weighted median of `values` (weights > 0): the smallest value whose cumulative weight
/// reaches half the total. `None` if there is none.
pub(crate) fn weighted_median(values: &[(f64, f64)]) -> Option<f64> {
    let mut v: Vec<(f64, f64)> = values
        .iter()
        .copied()
        .filter(|(x, w)| x.is_finite() && w.is_finite() && *w > 0.0)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * v.iter().map(|p| p.1).sum::<f64>();
    let mut acc = 0.0;
    for (x, w) in &v {
        acc += w;
        if acc >= half {
            return Some(*x);
        }
    }
    v.last().map(|p| p.0)
}

/// The robust centre of frames' centres: per coordinate the median, each frame one vote
/// (weights by precision would let a few well-determined frames of another camera outvote
/// the shot), over the frames whose std is within 10 times the median std (a frame that
/// determines its centre badly does not vote).
pub(crate) fn robust_centre(centres: &[(Vector3<f64>, Matrix3<f64>)]) -> Option<Vector3<f64>> {
    let spread: Vec<(f64, f64)> = centres.iter().map(|(_, cov)| (cov.trace(), 1.0)).collect();
    let typical = weighted_median(&spread)?;
    let mut out = Vector3::zeros();
    for k in 0..3 {
        let v: Vec<(f64, f64)> = centres
            .iter()
            .filter(|(_, cov)| cov.trace() <= 100.0 * typical)
            .map(|(c, _)| (c[k], 1.0))
            .collect();
        out[k] = weighted_median(&v)?;
    }
    Some(out)
}

/// The squared Mahalanobis distance of `c` from `centre` under `cov` (infinite if `cov` is
/// not positive definite).
pub(crate) fn mahalanobis2(c: &Vector3<f64>, centre: &Vector3<f64>, cov: &Matrix3<f64>) -> f64 {
    let d = c - centre;
    match cov.cholesky() {
        Some(ch) => d.dot(&ch.solve(&d)),
        None => f64::INFINITY,
    }
}
