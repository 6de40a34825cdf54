//! The closed form with the principal point free: the image of the absolute conic with zero
//! skew from three or more views (Zhang 2000, "A flexible new technique for camera
//! calibration", IEEE TPAMI 22(11), eqs. 8-9 and appendix B).

use nalgebra::{DMatrix, DVector, Matrix3};

use crate::camera::Intrinsics;
use crate::error::{Degeneracy, Error, Result};

/// The image of the absolute conic with zero skew from the stacked views (Zhang 2000, eqs. 8-9
/// and appendix B), normalized homographies relative to the normalization centre. Returns the
/// intrinsics in normalized units and the conditioning sqrt(lambda_2 / lambda_max) of V^T V
/// (lambda_2 its second smallest eigenvalue: small when the null space is not one-dimensional).
pub(crate) fn zhang(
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
