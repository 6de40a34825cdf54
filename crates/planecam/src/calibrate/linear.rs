//! The closed-form start of a calibration from all views together.
//!
//! Every view's homography H_v (plane to pixels) satisfies s_v H_v = K (r1 r2 t) (the paper's
//! eqs. 8-9), so with B = K^-T K^-1 (the image of the absolute conic) each view gives two
//! linear equations in B (Zhang 2000, eq. 3-4; the paper's eq. 10 for known principal point):
//!
//!   h1^T B h2 = 0                   (r1 . r2 = 0)
//!   h1^T B h1 - h2^T B h2 = 0       (|r1| = |r2|)
//!
//! With zero skew, B = mu [[1/fx^2, 0, -cx/fx^2], [0, 1/fy^2, -cy/fy^2], [.., .., ..]] has five
//! entries (B11, B22, B13, B23, B33) up to scale.
//!
//! - **Known principal point** ([`StartMethod::Eq10`]): pixels relative to it make B13 = B23 = 0
//!   and the two equations are exactly the paper's eq. (10) in u = 1/f^2, w = 1/(alpha f)^2
//!   (B33 = 1). They are stacked over the views and solved by least squares; with `fix_alpha`,
//!   w = u / alpha^2 leaves the one unknown u. One view suffices.
//! - **Principal point free** ([`StartMethod::Zhang`], three or more views): the stacked
//!   2V x 5 homogeneous system V b = 0 (Zhang 2000, eq. 9, with B12 = 0 for zero skew; with
//!   `fix_alpha` B22 = B11 / alpha^2 leaves four unknowns) is solved for its null vector, the
//!   eigenvector of V^T V with the smallest eigenvalue, and the intrinsics are read off B as in
//!   Zhang's appendix B (with B12 = 0): cy = -B23 / B22, cx = -B13 / B11,
//!   lambda = B33 - B13^2 / B11 - B23^2 / B22, fx = sqrt(lambda / B11), fy = sqrt(lambda / B22).
//!
//! Numerics: pixels are normalized first, q' = (q - c0) / s with c0 the image centre and
//! s = (width + height) / 2 (Hartley's argument: the entries of B then have comparable size),
//! and each view's homography is scaled so that its first two columns have unit Frobenius norm
//! (both equations are homogeneous of degree two in H, so this is the weight of the view).
//! The first equation is doubled, 2 h1^T B h2, as in the conditioning of eq. (11)
//! ([`crate::degeneracy`]).
//!
//! Then each view's pose from its homography and the intrinsics (the paper's eq. 9,
//! [`crate::solvers::planar_pose::pose_from_homography`]). Distortion is not part of this start (it is zero).

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};

use super::PlaneView;
use crate::camera::{principal_point_from_image_size, Intrinsics};
use crate::degeneracy::classify;
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::solvers::eq10::eq10_system;
use crate::solvers::planar_pose::pose_from_homography;

/// Options of [`linear_start`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartOptions {
    /// The known principal point; `None` estimates it (three or more views).
    pub principal_point: Option<Vector2<f64>>,
    /// A known aspect ratio alpha = fy / fx.
    pub fix_alpha: Option<f64>,
    /// Threshold on the conditioning of the stacked system, as
    /// [`crate::SolveOptions::degeneracy_tol`].
    pub degeneracy_tol: f64,
}

impl Default for StartOptions {
    fn default() -> Self {
        StartOptions {
            principal_point: None,
            fix_alpha: None,
            degeneracy_tol: crate::DEFAULT_DEGENERACY_TOL,
        }
    }
}

/// Views needed to estimate the principal point in closed form (Zhang 2000, section 3.1).
pub const MIN_VIEWS_FREE_PRINCIPAL_POINT: usize = 3;

/// Which closed form gave the intrinsics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartMethod {
    /// The paper's eq. (10), stacked over the views (known principal point).
    Eq10,
    /// The image of the absolute conic (Zhang 2000), principal point free.
    Zhang,
    /// The absolute conic had no real solution (noise): eq. (10) stacked with the principal
    /// point at the image centre (and alpha = 1 if that has none either), as OpenCV starts;
    /// the refinement then frees the principal point.
    Eq10Centre,
}

impl StartMethod {
    pub fn name(self) -> &'static str {
        match self {
            StartMethod::Eq10 => "eq10",
            StartMethod::Zhang => "zhang",
            StartMethod::Eq10Centre => "eq10_centre",
        }
    }
}

/// The closed-form start.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    pub intrinsics: Intrinsics,
    pub method: StartMethod,
    /// How far from singular the stacked system is, in [0, 1] (the single view's kappa of
    /// eq. 11 for [`StartMethod::Eq10`] with one view; the ratio of the two smallest singular
    /// values' complement for [`StartMethod::Zhang`], see [`linear_start`]).
    pub conditioning: f64,
    /// Per view: its pose in its plane frame (X_cam = R x_plane + t), `None` if it failed.
    pub poses: Vec<Option<(Matrix3<f64>, Vector3<f64>)>>,
    /// Per view: the pixel homography (unit Frobenius norm), `None` if it failed.
    pub homographies: Vec<Option<Matrix3<f64>>>,
    /// Per view: RMS reprojection error of the start (pinhole, no distortion), NaN if failed.
    pub view_rms: Vec<f64>,
    /// The views that could not be used, with the reason ([`Error::InView`]).
    pub failed: Vec<Error>,
    /// What the caller should know (a fallback start).
    pub warnings: Vec<String>,
}

/// Normalization of pixels: q' = (q - c0) / s.
#[derive(Debug, Clone, Copy)]
struct Norm {
    c0: Vector2<f64>,
    s: f64,
}

impl Norm {
    /// A homography relative to c0 (pixels) into normalized pixels.
    fn apply(&self, hc0: &Matrix3<f64>) -> Matrix3<f64> {
        let mut h = *hc0;
        for j in 0..3 {
            h[(0, j)] /= self.s;
            h[(1, j)] /= self.s;
        }
        h
    }

    /// A normalized homography made relative to a point `pp` (pixels) instead of c0.
    fn relative_to(&self, hn: &Matrix3<f64>, pp: &Vector2<f64>) -> Matrix3<f64> {
        let d = (pp - self.c0) / self.s;
        let mut h = *hn;
        for j in 0..3 {
            h[(0, j)] -= d.x * hn[(2, j)];
            h[(1, j)] -= d.y * hn[(2, j)];
        }
        h
    }
}

fn check_options(opts: &StartOptions) -> Result<()> {
    if let Some(a) = opts.fix_alpha {
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::InvalidValue {
                arg: Arg::Options,
                problem: format!("fix_alpha must be a positive finite number; got {a}"),
            });
        }
    }
    if let Some(pp) = &opts.principal_point {
        crate::camera::check_principal_point(pp)?;
    }
    if !(opts.degeneracy_tol.is_finite() && opts.degeneracy_tol >= 0.0) {
        return Err(Error::InvalidValue {
            arg: Arg::Options,
            problem: format!(
                "degeneracy_tol must be a finite number >= 0; got {}",
                opts.degeneracy_tol
            ),
        });
    }
    Ok(())
}

/// A homography's first two columns scaled to unit Frobenius norm (the weight of the view).
fn unit_first_columns(h: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let n = h.fixed_columns::<2>(0).norm();
    (n > 0.0 && n.is_finite()).then(|| h / n)
}

fn too_few(got: usize, needed: usize, why: &str, failed: &[Error]) -> Error {
    let mut why = why.to_string();
    if let Some(first) = failed.first() {
        why.push_str(&format!(
            " ({} view(s) could not be used; first: {first})",
            failed.len()
        ));
    }
    Error::TooFewViews { got, needed, why }
}

/// The closed-form start from all views (see the module docs). `image_size` is (width,
/// height) in pixels: it sets the normalization and nothing else.
///
/// Errors: [`Error::TooFewViews`] when fewer views than needed are usable (one with a known
/// principal point, [`MIN_VIEWS_FREE_PRINCIPAL_POINT`] without), [`Degeneracy::DependentViews`]
/// (or, for a single view, the degeneracy of eq. 11 it shows) when the stacked system is
/// singular to `degeneracy_tol`, [`Error::NoRealSolution`] when it gives no positive focal
/// lengths. Views that fail alone are listed in [`Start::failed`].
pub fn linear_start(
    views: &[PlaneView],
    image_size: Vector2<f64>,
    opts: &StartOptions,
) -> Result<Start> {
    check_options(opts)?;
    let c0 = principal_point_from_image_size(image_size.x, image_size.y)?;
    let norm = Norm {
        c0,
        s: 0.5 * (image_size.x + image_size.y),
    };
    let mut failed = Vec::new();
    // Step 1: one homography per view, normalized.
    let normalized: Vec<Option<Matrix3<f64>>> = views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            match homography_about(&v.object, &v.image, &c0).and_then(|h| {
                unit_first_columns(&norm.apply(&h)).ok_or(Error::NoRealSolution {
                    u: f64::NAN,
                    w: f64::NAN,
                })
            }) {
                Ok(h) => Some(h),
                Err(e) => {
                    failed.push(e.in_view(i));
                    None
                }
            }
        })
        .collect();
    let usable: Vec<(usize, &Matrix3<f64>)> = normalized
        .iter()
        .enumerate()
        .filter_map(|(i, h)| h.as_ref().map(|h| (i, h)))
        .collect();

    // Step 2: the intrinsics (normalized units: fx' = fx / s, c' = (c - c0) / s).
    let mut warnings = Vec::new();
    let (intrinsics, method, conditioning) = match opts.principal_point {
        Some(pp) => {
            if usable.is_empty() {
                return Err(too_few(0, 1, "to calibrate", &failed));
            }
            let (k, kappa) = eq10_intrinsics(views, &usable, &norm, &pp, opts)?;
            (k, StartMethod::Eq10, kappa)
        }
        None => {
            if usable.len() < MIN_VIEWS_FREE_PRINCIPAL_POINT {
                return Err(too_few(
                    usable.len(),
                    MIN_VIEWS_FREE_PRINCIPAL_POINT,
                    "to estimate the principal point in closed form (Zhang 2000); give \
                     principal_point=(cx, cy) (for example the image centre) to calibrate from \
                     fewer views",
                    &failed,
                ));
            }
            let hs: Vec<Matrix3<f64>> = usable.iter().map(|(_, h)| **h).collect();
            match zhang(&hs, opts.fix_alpha, opts.degeneracy_tol, norm.s) {
                Ok((k, kappa)) => (
                    Intrinsics {
                        f: k.f * norm.s,
                        alpha: k.alpha,
                        cx: c0.x + k.cx * norm.s,
                        cy: c0.y + k.cy * norm.s,
                    },
                    StartMethod::Zhang,
                    kappa,
                ),
                // Noise can leave the conic without a real camera (few, weakly tilted views):
                // start as OpenCV does, from the image centre, then alpha = 1 if need be.
                Err(Error::NoRealSolution { u, w }) => {
                    let centre =
                        eq10_intrinsics(views, &usable, &norm, &c0, opts).or_else(|e| {
                            match (e, opts.fix_alpha) {
                                (Error::NoRealSolution { .. }, None) => {
                                    let one = StartOptions {
                                        fix_alpha: Some(1.0),
                                        ..*opts
                                    };
                                    eq10_intrinsics(views, &usable, &norm, &c0, &one)
                                }
                                (e, _) => Err(e),
                            }
                        })?;
                    warnings.push(format!(
                        "the absolute conic (Zhang 2000) gave no real camera (1/fx^2 = {u:.3e}, \
                         1/fy^2 = {w:.3e}): started from eq. (10) with the principal point at \
                         the image centre{}",
                        if centre.0.alpha == 1.0 && opts.fix_alpha.is_none() {
                            " and alpha = 1"
                        } else {
                            ""
                        }
                    ));
                    (centre.0, StartMethod::Eq10Centre, centre.1)
                }
                Err(e) => return Err(e),
            }
        }
    };
    // Step 3: the poses (eq. 9), in normalized pixels relative to the principal point.
    let pp = intrinsics.principal_point();
    let fx_n = intrinsics.f / norm.s;
    let mut poses = vec![None; views.len()];
    let mut homographies = vec![None; views.len()];
    let mut view_rms = vec![f64::NAN; views.len()];
    for (i, h) in usable {
        let v = &views[i];
        let hc = norm.relative_to(h, &pp);
        match pose_from_homography(&hc, fx_n, intrinsics.alpha, &v.object) {
            Some((r, t)) => {
                let pose = crate::refine::Pose {
                    rotation: r,
                    translation: t,
                };
                let cost = crate::refine::pinhole_cost(&intrinsics, &pose, &v.object, &v.image);
                view_rms[i] = (cost / v.object.len() as f64).sqrt();
                poses[i] = Some((r, t));
                homographies[i] = Some(pixel_homography(&norm, h));
            }
            None => {
                let depth = |p: &Vector2<f64>| hc[(2, 0)] * p.x + hc[(2, 1)] * p.y + hc[(2, 2)];
                let pos = v.object.iter().filter(|p| depth(p) > 0.0).count();
                let count = pos.min(v.object.len() - pos).max(1);
                failed.push(Error::Degenerate(Degeneracy::PointsBehindCamera { count }).in_view(i));
            }
        }
    }
    failed.sort_by_key(|e| match e {
        Error::InView { view, .. } => *view,
        _ => usize::MAX,
    });
    Ok(Start {
        intrinsics,
        method,
        conditioning,
        poses,
        homographies,
        view_rms,
        failed,
        warnings,
    })
}

/// The intrinsics from eq. (10) stacked over the usable views, for the principal point `pp`.
fn eq10_intrinsics(
    views: &[PlaneView],
    usable: &[(usize, &Matrix3<f64>)],
    norm: &Norm,
    pp: &Vector2<f64>,
    opts: &StartOptions,
) -> Result<(Intrinsics, f64)> {
    let hs: Vec<Matrix3<f64>> = usable
        .iter()
        .map(|(_, h)| unit_first_columns(&norm.relative_to(h, pp)).unwrap_or(**h))
        .collect();
    match stacked_eq10(&hs, opts.fix_alpha, opts.degeneracy_tol) {
        Ok((fx, fy, kappa)) => Ok((
            Intrinsics {
                f: fx * norm.s,
                alpha: fy / fx,
                cx: pp.x,
                cy: pp.y,
            },
            kappa,
        )),
        Err(Eq10Failure::Singular(kappa)) => Err(Error::Degenerate(if hs.len() == 1 {
            classify(&hs[0], &views[usable[0].0].object, kappa)
        } else {
            Degeneracy::DependentViews {
                conditioning: kappa,
            }
        })),
        Err(Eq10Failure::NotPositive { u, w }) => {
            let s2 = norm.s * norm.s;
            Err(Error::NoRealSolution {
                u: u / s2,
                w: w / s2,
            })
        }
    }
}

/// The pixel homography of a normalized one, unit Frobenius norm, positive depth.
fn pixel_homography(norm: &Norm, hn: &Matrix3<f64>) -> Matrix3<f64> {
    let mut h = *hn;
    for j in 0..3 {
        h[(0, j)] = hn[(0, j)] * norm.s + norm.c0.x * hn[(2, j)];
        h[(1, j)] = hn[(1, j)] * norm.s + norm.c0.y * hn[(2, j)];
    }
    h / h.norm()
}

/// One row of the stacked eq. (10): coefficients of (u, w) and the right-hand side.
type Row = ([f64; 2], f64);

enum Eq10Failure {
    Singular(f64),
    NotPositive { u: f64, w: f64 },
}

/// Eq. (10) stacked over the views (homographies relative to the principal point, normalized):
/// least squares in (u, w) = (1/fx^2, 1/fy^2), or in u alone with w = u / alpha^2. Returns
/// (fx, fy, conditioning) in normalized units.
fn stacked_eq10(
    hs: &[Matrix3<f64>],
    fix_alpha: Option<f64>,
    tol: f64,
) -> std::result::Result<(f64, f64, f64), Eq10Failure> {
    // Columns m1, m2 of the stacked matrix and the right-hand side, first equations doubled.
    let mut rows: Vec<Row> = Vec::with_capacity(2 * hs.len());
    for h in hs {
        let (a, b) = eq10_system(h);
        rows.push(([2.0 * a[(0, 0)], 2.0 * a[(0, 1)]], 2.0 * b[0]));
        rows.push(([a[(1, 0)], a[(1, 1)]], b[1]));
    }
    let dot = |f: &dyn Fn(&Row) -> f64, g: &dyn Fn(&Row) -> f64| {
        rows.iter().map(|r| f(r) * g(r)).sum::<f64>()
    };
    match fix_alpha {
        Some(alpha) => {
            let ia2 = 1.0 / (alpha * alpha);
            let c = |r: &Row| r.0[0] + r.0[1] * ia2;
            // Scale-free size of the combined column: against the sizes of its terms.
            let size = rows
                .iter()
                .map(|r| (r.0[0].abs() + r.0[1].abs() * ia2).powi(2))
                .sum::<f64>()
                .sqrt();
            let cc = dot(&c, &c);
            let kappa = if size > 0.0 { cc.sqrt() / size } else { 0.0 };
            if !(kappa > tol) {
                return Err(Eq10Failure::Singular(kappa));
            }
            let u = dot(&c, &|r| r.1) / cc;
            if !(u > 0.0 && u.is_finite()) {
                return Err(Eq10Failure::NotPositive { u, w: u * ia2 });
            }
            let fx = 1.0 / u.sqrt();
            Ok((fx, alpha * fx, kappa))
        }
        None => {
            let m1 = |r: &Row| r.0[0];
            let m2 = |r: &Row| r.0[1];
            let (g11, g12, g22) = (dot(&m1, &m1), dot(&m1, &m2), dot(&m2, &m2));
            let det = g11 * g22 - g12 * g12;
            // kappa = |sin| of the angle between the columns (the single view's eq. 11 measure).
            let kappa = if g11 > 0.0 && g22 > 0.0 {
                (det.max(0.0) / (g11 * g22)).sqrt().min(1.0)
            } else {
                0.0
            };
            if !(kappa > tol) {
                return Err(Eq10Failure::Singular(kappa));
            }
            let (r1, r2) = (dot(&m1, &|r| r.1), dot(&m2, &|r| r.1));
            let u = (g22 * r1 - g12 * r2) / det;
            let w = (g11 * r2 - g12 * r1) / det;
            if !(u > 0.0 && w > 0.0 && u.is_finite() && w.is_finite()) {
                return Err(Eq10Failure::NotPositive { u, w });
            }
            Ok((1.0 / u.sqrt(), 1.0 / w.sqrt(), kappa))
        }
    }
}

/// The image of the absolute conic with zero skew from the stacked views (Zhang 2000, eqs. 8-9
/// and appendix B), normalized homographies relative to the normalization centre. Returns the
/// intrinsics in normalized units and the conditioning sqrt(lambda_2 / lambda_max) of V^T V
/// (lambda_2 its second smallest eigenvalue: small when the null space is not one-dimensional).
fn zhang(
    hs: &[Matrix3<f64>],
    fix_alpha: Option<f64>,
    tol: f64,
    s: f64,
) -> Result<(Intrinsics, f64)> {
    // v_ij over (B11, B22, B13, B23, B33), h_i the i-th column of H.
    let v = |h: &Matrix3<f64>, i: usize, j: usize| -> [f64; 5] {
        let (a, b) = (h.column(i), h.column(j));
        [
            a[0] * b[0],
            a[1] * b[1],
            a[0] * b[2] + a[2] * b[0],
            a[1] * b[2] + a[2] * b[1],
            a[2] * b[2],
        ]
    };
    let ia2 = fix_alpha.map(|a| 1.0 / (a * a));
    let n = if ia2.is_some() { 4 } else { 5 };
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut add = |row: [f64; 5]| {
        let r: DVector<f64> = match ia2 {
            // B22 = B11 / alpha^2: the B11 and B22 columns merge.
            Some(k) => DVector::from_vec(vec![row[0] + row[1] * k, row[2], row[3], row[4]]),
            None => DVector::from_row_slice(&row),
        };
        m += &r * r.transpose();
    };
    for h in hs {
        let (v12, v11, v22) = (v(h, 0, 1), v(h, 0, 0), v(h, 1, 1));
        add(std::array::from_fn(|k| 2.0 * v12[k]));
        add(std::array::from_fn(|k| v11[k] - v22[k]));
    }
    let eig = m.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lmax = eig.eigenvalues[order[n - 1]];
    let l2 = eig.eigenvalues[order[1]].max(0.0);
    let kappa = if lmax > 0.0 { (l2 / lmax).sqrt() } else { 0.0 };
    if !(kappa > tol) {
        return Err(Error::Degenerate(Degeneracy::DependentViews {
            conditioning: kappa,
        }));
    }
    let x = eig.eigenvectors.column(order[0]);
    let (b11, b22, b13, b23, b33) = match ia2 {
        Some(k) => (x[0], x[0] * k, x[1], x[2], x[3]),
        None => (x[0], x[1], x[2], x[3], x[4]),
    };
    // B is defined up to scale (and sign): make B11 > 0.
    let sign = if b11 < 0.0 { -1.0 } else { 1.0 };
    let (b11, b22, b13, b23, b33) = (sign * b11, sign * b22, sign * b13, sign * b23, sign * b33);
    // Zhang's appendix B with B12 = 0.
    let lambda = b33 - b13 * b13 / b11 - b23 * b23 / b22;
    let (u, w) = (b11 / lambda, b22 / lambda); // 1/fx^2, 1/fy^2 (normalized)
    if !(b11 > 0.0 && b22 > 0.0 && lambda > 0.0 && u.is_finite() && w.is_finite()) {
        let s2 = s * s;
        return Err(Error::NoRealSolution {
            u: u / s2,
            w: w / s2,
        });
    }
    let (fx, fy) = (1.0 / u.sqrt(), 1.0 / w.sqrt());
    Ok((
        Intrinsics {
            f: fx,
            alpha: fix_alpha.unwrap_or(fy / fx),
            cx: -b13 / b11,
            cy: -b23 / b22,
        },
        kappa,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::{prepare_views, ObjectPoints, View};
    use crate::rotation::rvec_to_rotation;

    fn board() -> Vec<Vector2<f64>> {
        (0..5)
            .flat_map(|r| (0..6).map(move |c| Vector2::new(c as f64, r as f64)))
            .collect()
    }

    fn camera() -> Intrinsics {
        Intrinsics {
            f: 820.0,
            alpha: 1.04,
            cx: 331.0,
            cy: 247.5,
        }
    }

    fn poses() -> Vec<(Matrix3<f64>, Vector3<f64>)> {
        [
            ([0.3, -0.2, 0.1], [-2.5, -2.0, 12.0]),
            ([-0.4, 0.1, -0.2], [-2.0, -1.5, 10.0]),
            ([0.1, 0.45, 1.2], [-1.0, -3.0, 11.0]),
            ([-0.2, -0.5, -0.6], [-3.0, -2.5, 13.0]),
            ([0.5, 0.3, 0.0], [-2.5, -1.0, 9.0]),
        ]
        .iter()
        .map(|(r, t)| {
            (
                rvec_to_rotation(&Vector3::from_row_slice(r)),
                Vector3::from_row_slice(t),
            )
        })
        .collect()
    }

    fn project(
        k: &Intrinsics,
        r: &Matrix3<f64>,
        t: &Vector3<f64>,
        obj: &[Vector2<f64>],
    ) -> Vec<Vector2<f64>> {
        obj.iter()
            .map(|p| k.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap())
            .collect()
    }

    fn views(k: &Intrinsics, poses: &[(Matrix3<f64>, Vector3<f64>)]) -> Vec<PlaneView> {
        let obj = board();
        poses
            .iter()
            .map(|(r, t)| PlaneView {
                image: project(k, r, t, &obj),
                object: obj.clone(),
                frame: None,
            })
            .collect()
    }

    const SIZE: Vector2<f64> = Vector2::new(640.0, 480.0);

    fn assert_exact(s: &Start, k: &Intrinsics, poses: &[(Matrix3<f64>, Vector3<f64>)], tol: f64) {
        let e = &s.intrinsics;
        assert!((e.f - k.f).abs() < tol * k.f, "f {} vs {}", e.f, k.f);
        assert!((e.alpha - k.alpha).abs() < tol, "alpha {}", e.alpha);
        assert!((e.cx - k.cx).abs() < tol * k.f, "cx {}", e.cx);
        assert!((e.cy - k.cy).abs() < tol * k.f, "cy {}", e.cy);
        for (got, (r, t)) in s.poses.iter().zip(poses) {
            let (gr, gt) = got.unwrap();
            assert!((gr - r).norm() < tol, "R {}", (gr - r).norm());
            assert!((gt - t).norm() < tol * t.norm(), "t {}", (gt - t).norm());
        }
        assert!(s.view_rms.iter().all(|&e| e < tol * k.f));
        assert!(s.failed.is_empty());
    }

    #[test]
    fn zhang_is_exact_on_noise_free_views() {
        let k = camera();
        let p = poses();
        for n in [3, 4, 5] {
            let s = linear_start(&views(&k, &p[..n]), SIZE, &StartOptions::default()).unwrap();
            assert_eq!(s.method, StartMethod::Zhang);
            assert_exact(&s, &k, &p[..n], 1e-9);
        }
        let fixed = Intrinsics { alpha: 1.0, ..k };
        let opts = StartOptions {
            fix_alpha: Some(1.0),
            ..Default::default()
        };
        let s = linear_start(&views(&fixed, &p), SIZE, &opts).unwrap();
        assert_eq!(s.intrinsics.alpha, 1.0);
        assert_exact(&s, &fixed, &p, 1e-9);
    }

    #[test]
    fn stacked_eq10_is_exact_with_the_principal_point_known() {
        let k = camera();
        let p = poses();
        let opts = StartOptions {
            principal_point: Some(k.principal_point()),
            ..Default::default()
        };
        for n in [1, 2, 5] {
            let s = linear_start(&views(&k, &p[..n]), SIZE, &opts).unwrap();
            assert_eq!(s.method, StartMethod::Eq10);
            assert_exact(&s, &k, &p[..n], 1e-9);
        }
        // One view: the same answer as the paper's single-view solver.
        let v = views(&k, &p[..1]);
        let one = linear_start(&v, SIZE, &opts).unwrap();
        let paper = crate::solve::solve_p4p(
            &v[0].object,
            &v[0].image,
            k.principal_point(),
            &Default::default(),
            &crate::interrupt::Never,
        )
        .unwrap();
        assert!((one.intrinsics.f - paper.intrinsics.f).abs() < 1e-9 * k.f);
        assert!((one.conditioning - paper.conditioning).abs() < 1e-9);
        let fixed = Intrinsics { alpha: 0.9, ..k };
        let opts = StartOptions {
            fix_alpha: Some(0.9),
            ..opts
        };
        let s = linear_start(&views(&fixed, &p[..2]), SIZE, &opts).unwrap();
        assert_exact(&s, &fixed, &p[..2], 1e-9);
    }

    #[test]
    fn three_d_points_give_poses_in_the_user_frame() {
        let k = camera();
        let p = poses();
        let q = rvec_to_rotation(&Vector3::new(0.7, -0.2, 0.4));
        let o = Vector3::new(1.0, 2.0, -3.0);
        let obj3: Vec<Vector3<f64>> = board()
            .iter()
            .map(|b| q * Vector3::new(b.x, b.y, 0.0) + o)
            .collect();
        let imgs: Vec<Vec<Vector2<f64>>> =
            p.iter().map(|(r, t)| project(&k, r, t, &board())).collect();
        let given: Vec<View> = imgs
            .iter()
            .map(|img| View {
                object: ObjectPoints::Space(&obj3),
                image: img,
            })
            .collect();
        let pv = prepare_views(&given, 1e-4).unwrap();
        let s = linear_start(&pv, SIZE, &StartOptions::default()).unwrap();
        assert!((s.intrinsics.f - k.f).abs() < 1e-9 * k.f);
        for (i, (r, t)) in p.iter().enumerate() {
            let (pr, pt) = s.poses[i].unwrap();
            let (ur, ut) = pv[i].pose_to_user(&pr, &pt);
            // The user's frame: X_cam = R_true (Q^T (X - o)) + t_true.
            let (er, et) = (r * q.transpose(), t - r * q.transpose() * o);
            assert!((ur - er).norm() < 1e-9 && (ut - et).norm() < 1e-8 * et.norm());
        }
    }

    #[test]
    fn a_bad_view_is_listed_and_the_rest_calibrate() {
        let k = camera();
        let p = poses();
        let mut v = views(&k, &p);
        // View 2: all points on one line.
        v[2].object = (0..30)
            .map(|i| Vector2::new(i as f64, 2.0 * i as f64))
            .collect();
        let s = linear_start(&v, SIZE, &StartOptions::default()).unwrap();
        assert_eq!(s.failed.len(), 1);
        assert!(matches!(&s.failed[0], Error::InView { view: 2, .. }));
        assert!(s.poses[2].is_none() && s.view_rms[2].is_nan());
        assert!((s.intrinsics.f - k.f).abs() < 1e-9 * k.f);
        // With only two good views left the principal point cannot be estimated: say how many.
        v[3].object = v[2].object.clone();
        v[4].object = v[2].object.clone();
        let e = linear_start(&v, SIZE, &StartOptions::default()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooFewViews {
                    got: 2,
                    needed: 3,
                    ..
                }
            ),
            "{e}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("principal_point=") && msg.contains("views[2]"),
            "{msg}"
        );
    }

    #[test]
    fn views_with_one_orientation_are_dependent() {
        let k = camera();
        let r = rvec_to_rotation(&Vector3::new(0.3, -0.2, 0.1));
        let same: Vec<_> = (0..4)
            .map(|i| {
                (
                    r,
                    Vector3::new(-2.0 + 0.3 * i as f64, -2.0, 10.0 + i as f64),
                )
            })
            .collect();
        let e = linear_start(&views(&k, &same), SIZE, &StartOptions::default()).unwrap_err();
        assert!(
            matches!(e, Error::Degenerate(Degeneracy::DependentViews { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("tilted about different axes"));
        // Fronto-parallel views with a known principal point: f is not determined.
        let front: Vec<_> = (0..3)
            .map(|i| {
                (
                    rvec_to_rotation(&Vector3::new(0.0, 0.0, 0.2 * i as f64)),
                    Vector3::new(-2.0, -2.0, 10.0),
                )
            })
            .collect();
        let opts = StartOptions {
            principal_point: Some(k.principal_point()),
            ..Default::default()
        };
        let e = linear_start(&views(&k, &front), SIZE, &opts).unwrap_err();
        assert!(
            matches!(e, Error::Degenerate(Degeneracy::DependentViews { .. })),
            "{e}"
        );
        let e = linear_start(&views(&k, &front[..1]), SIZE, &opts).unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::Degenerate);
    }

    #[test]
    fn bad_options_are_refused() {
        let v = views(&camera(), &poses());
        for opts in [
            StartOptions {
                fix_alpha: Some(0.0),
                ..Default::default()
            },
            StartOptions {
                principal_point: Some(Vector2::new(f64::NAN, 1.0)),
                ..Default::default()
            },
        ] {
            assert_eq!(
                linear_start(&v, SIZE, &opts).unwrap_err().kind(),
                crate::error::ErrorKind::InvalidInput
            );
        }
        assert!(matches!(
            linear_start(&v, Vector2::new(0.0, 480.0), &StartOptions::default()),
            Err(Error::InvalidValue {
                arg: Arg::ImageSize,
                ..
            })
        ));
    }
}
