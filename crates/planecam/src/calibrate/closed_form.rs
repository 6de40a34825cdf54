//! The paper's eq. (10) stacked over the views (known principal point): least squares in
//! (u, w) = (1/fx^2, 1/fy^2), or in u alone with a fixed alpha, with the conditioning of the
//! stacked system (eq. 11's measure for one view).

use nalgebra::{Matrix3, Vector2};

use super::normalization::{unit_first_columns, Norm};
use super::views::PlaneView;
use crate::camera::Intrinsics;
use crate::degeneracy::classify;
use crate::error::{Degeneracy, Error, Result};
use crate::solvers::eq10::eq10_system;

/// The intrinsics from eq. (10) stacked over the usable views, for the principal point `pp`
/// (`fix_alpha` and `degeneracy_tol` as in [`super::start::StartOptions`]).
pub(crate) fn eq10_intrinsics(
    views: &[PlaneView],
    usable: &[(usize, &Matrix3<f64>)],
    norm: &Norm,
    pp: &Vector2<f64>,
    fix_alpha: Option<f64>,
    degeneracy_tol: f64,
) -> Result<(Intrinsics, f64)> {
    let hs: Vec<Matrix3<f64>> = usable
        .iter()
        .map(|(_, h)| unit_first_columns(&norm.relative_to(h, pp)).unwrap_or(**h))
        .collect();
    match stacked_eq10(&hs, fix_alpha, degeneracy_tol) {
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

/// One row of the stacked eq. (10): coefficients of (u, w) and the right-hand side.
type Row = ([f64; 2], f64);

/// Why the stacked eq. (10) gave no camera.
enum Eq10Failure {
    /// The stacked system is singular to the tolerance (its conditioning).
    Singular(f64),
    /// The solution has no positive u and w.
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
