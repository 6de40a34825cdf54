//! The closed-form start of a calibration from all views together ([`calibration_start`]):
//! one homography per view (paper eq. 8), the intrinsics in closed form (the paper's eq. 10
//! stacked over the views, [`super::closed_form`], or Zhang's image of the absolute conic with
//! the principal point free, [`super::zhang`]), then each view's pose (eq. 9).
//!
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
//! [`crate::solvers::planar_pose::pose_from_homography`]). Distortion is not part of this
//! start (it is zero).

use nalgebra::{Matrix3, Vector2, Vector3};

use super::closed_form::eq10_intrinsics;
use super::normalization::{pixel_homography, unit_first_columns, Norm};
use super::views::PlaneView;
use super::zhang::zhang;
use crate::camera::{principal_point_from_image_size, Intrinsics};
use crate::degeneracy::DEFAULT_DEGENERACY_TOL;
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::solvers::planar_pose::pose_from_homography;

/// Options of [`calibration_start`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartOptions {
    /// The known principal point; `None` estimates it (three or more views).
    pub principal_point: Option<Vector2<f64>>,
    /// A known aspect ratio alpha = fy / fx.
    pub fix_alpha: Option<f64>,
    /// Threshold on the conditioning of the stacked system, as
    /// [`crate::solve::SolveOptions::degeneracy_tol`].
    pub degeneracy_tol: f64,
}

impl Default for StartOptions {
    fn default() -> Self {
        StartOptions {
            principal_point: None,
            fix_alpha: None,
            degeneracy_tol: DEFAULT_DEGENERACY_TOL,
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
    /// The method's name as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            StartMethod::Eq10 => "eq10",
            StartMethod::Zhang => "zhang",
            StartMethod::Eq10Centre => "eq10_centre",
        }
    }
}

/// The closed-form start of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationStart {
    pub intrinsics: Intrinsics,
    pub method: StartMethod,
    /// How far from singular the stacked system is, in [0, 1] (the single view's kappa of
    /// eq. 11 for [`StartMethod::Eq10`] with one view; the ratio of the two smallest singular
    /// values' complement for [`StartMethod::Zhang`], see [`calibration_start`]).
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
    /// With Zhang's closed form: the f that eq. (10) gives with the principal point at the image
    /// centre, px (a second opinion; [`super::calibrate`] refines from it too where the two
    /// disagree).
    pub centre_f: Option<f64>,
}

/// Checks the options of the start.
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

/// [`Error::TooFewViews`], naming the first view that could not be used.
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
/// lengths. Views that fail alone are listed in [`CalibrationStart::failed`].
pub fn calibration_start(
    views: &[PlaneView],
    image_size: Vector2<f64>,
    opts: &StartOptions,
) -> Result<CalibrationStart> {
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
    let mut centre_f = None;
    let (intrinsics, method, conditioning) = match opts.principal_point {
        Some(pp) => {
            if usable.is_empty() {
                return Err(too_few(0, 1, "to calibrate", &failed));
            }
            let (k, kappa) = eq10_intrinsics(
                views,
                &usable,
                &norm,
                &pp,
                opts.fix_alpha,
                opts.degeneracy_tol,
            )?;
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
                Ok((k, kappa)) => {
                    centre_f = eq10_intrinsics(
                        views,
                        &usable,
                        &norm,
                        &c0,
                        opts.fix_alpha,
                        opts.degeneracy_tol,
                    )
                    .ok()
                    .map(|(k, _)| k.f);
                    (
                        Intrinsics {
                            f: k.f * norm.s,
                            alpha: k.alpha,
                            cx: c0.x + k.cx * norm.s,
                            cy: c0.y + k.cy * norm.s,
                        },
                        StartMethod::Zhang,
                        kappa,
                    )
                }
                // Noise can leave the conic without a real camera (few, weakly tilted views):
                // start as OpenCV does, from the image centre, then alpha = 1 if need be.
                Err(Error::NoRealSolution { u, w }) => {
                    let centre = eq10_intrinsics(
                        views,
                        &usable,
                        &norm,
                        &c0,
                        opts.fix_alpha,
                        opts.degeneracy_tol,
                    )
                    .or_else(|e| match (e, opts.fix_alpha) {
                        (Error::NoRealSolution { .. }, None) => {
                            let one = StartOptions {
                                fix_alpha: Some(1.0),
                                ..*opts
                            };
                            eq10_intrinsics(
                                views,
                                &usable,
                                &norm,
                                &c0,
                                one.fix_alpha,
                                one.degeneracy_tol,
                            )
                        }
                        (e, _) => Err(e),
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
    Ok(CalibrationStart {
        intrinsics,
        method,
        conditioning,
        poses,
        homographies,
        view_rms,
        failed,
        warnings,
        centre_f,
    })
}

#[cfg(test)]
mod tests;
