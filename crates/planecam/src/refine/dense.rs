//! Cholesky factorisation and solves of the small symmetric positive definite systems of the
//! engine (the 6 x 6 pose blocks, the reduced intrinsics system), written out for their fixed
//! sizes: the generic routines cost more than the arithmetic at these sizes.

// Index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector};

/// The lower Cholesky factor L (A = L L^T) of the leading `n` x `n` block of a symmetric
/// M x M matrix; only the lower triangle of that block is read.
pub(crate) struct Cholesky<const M: usize> {
    l: [[f64; M]; M],
    inv_diag: [f64; M],
    n: usize,
}

impl<const M: usize> Cholesky<M> {
    /// `None` unless the block is positive definite (a pivot that is not positive and finite).
    #[inline]
    pub(crate) fn new(a: &SMatrix<f64, M, M>, n: usize) -> Option<Self> {
        debug_assert!(n <= M);
        let mut l = [[0.0; M]; M];
        let mut inv_diag = [0.0; M];
        for j in 0..n {
            let mut d = a[(j, j)];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let s = d.sqrt();
            l[j][j] = s;
            inv_diag[j] = 1.0 / s;
            for i in j + 1..n {
                let mut v = a[(i, j)];
                for k in 0..j {
                    v -= l[i][k] * l[j][k];
                }
                l[i][j] = v * inv_diag[j];
            }
        }
        Some(Cholesky { l, inv_diag, n })
    }

    /// The solution x of A x = b over the leading block (entries beyond it are zero).
    #[inline]
    pub(crate) fn solve(&self, b: &SVector<f64, M>) -> SVector<f64, M> {
        self.backward(&self.forward(b))
    }

    /// L^-1 b over the leading block (entries beyond it are zero).
    #[inline(always)]
    pub(crate) fn forward(&self, b: &SVector<f64, M>) -> SVector<f64, M> {
        // The full size as a constant, so that the loops unroll.
        if self.n == M {
            self.forward_upto(b, M)
        } else {
            self.forward_upto(b, self.n)
        }
    }

    /// L^-T y over the leading block (entries beyond it are zero).
    #[inline(always)]
    pub(crate) fn backward(&self, y: &SVector<f64, M>) -> SVector<f64, M> {
        if self.n == M {
            self.backward_upto(y, M)
        } else {
            self.backward_upto(y, self.n)
        }
    }

    #[inline(always)]
    fn forward_upto(&self, b: &SVector<f64, M>, n: usize) -> SVector<f64, M> {
        let l = &self.l;
        let mut x = SVector::<f64, M>::zeros();
        for i in 0..n {
            let mut v = b[i];
            for k in 0..i {
                v -= l[i][k] * x[k];
            }
            x[i] = v * self.inv_diag[i];
        }
        x
    }

    #[inline(always)]
    fn backward_upto(&self, y: &SVector<f64, M>, n: usize) -> SVector<f64, M> {
        let l = &self.l;
        let mut x = SVector::<f64, M>::zeros();
        for i in (0..n).rev() {
            let mut v = y[i];
            for k in i + 1..n {
                v -= l[k][i] * x[k];
            }
            x[i] = v * self.inv_diag[i];
        }
        x
    }

    /// The inverse of the leading block (zero beyond it).
    pub(crate) fn inverse(&self) -> SMatrix<f64, M, M> {
        let mut inv = SMatrix::<f64, M, M>::zeros();
        for j in 0..self.n {
            let mut e = SVector::<f64, M>::zeros();
            e[j] = 1.0;
            inv.set_column(j, &self.solve(&e));
        }
        inv
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    #[test]
    fn solves_and_inverts_like_nalgebra() {
        let b = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.7 + (i == j) as u8 as f64);
        let a = b * b.transpose() + Matrix6::identity() * 0.1;
        let c = Cholesky::<6>::new(&a, 6).unwrap();
        let rhs = SVector::<f64, 6>::from_fn(|i, _| i as f64 - 2.5);
        let x = c.solve(&rhs);
        assert!((a * x - rhs).norm() < 1e-10 * rhs.norm());
        let inv = c.inverse();
        let reference = a.cholesky().unwrap().inverse();
        assert!((inv - reference).norm() < 1e-10 * reference.norm());
        // The leading block only, the rest ignored.
        let mut padded = SMatrix::<f64, 9, 9>::from_element(f64::NAN);
        padded.fixed_view_mut::<6, 6>(0, 0).copy_from(&a);
        let c9 = Cholesky::<9>::new(&padded, 6).unwrap();
        let x9 = c9.solve(&SVector::<f64, 9>::from_fn(|i, _| {
            if i < 6 {
                rhs[i]
            } else {
                1.0
            }
        }));
        assert!((x9.fixed_rows::<6>(0) - x).norm() < 1e-12 * x.norm());
        assert!(x9.fixed_rows::<3>(6).iter().all(|&v| v == 0.0));
        assert!(Cholesky::<9>::new(&padded, 0).is_some());
        // Not positive definite.
        assert!(Cholesky::<6>::new(&(-a), 6).is_none());
        assert!(Cholesky::<6>::new(&Matrix6::from_element(f64::NAN), 6).is_none());
    }
}
