//! The damping of every Levenberg-Marquardt loop here (the engine's, [`super::refine`], and
//! the sequences', [`crate::sequence`]): Marquardt's, lambda times the diagonal added to the
//! normal equations, with Nielsen's update (Madsen, Nielsen & Tingleff 2004, eq. 3.16): on a taken step lambda times max(1/3, 1 - (2 rho - 1)^3), rho
//! the actual over the predicted decrease, and nu back to 2; on a refused step lambda times
//! nu, nu doubled.

/// The damping's state (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Damping {
    pub lambda: f64,
    nu: f64,
}

impl Damping {
    /// The starts are close: begin almost as Gauss-Newton, since damping slows the steps
    /// along the long valleys of strongly correlated parameters (f against the distance) by
    /// orders of magnitude.
    pub const START: Damping = Damping {
        lambda: 1e-9,
        nu: 2.0,
    };

    /// A step taken, with its actual and predicted decrease of the cost.
    pub fn taken(&mut self, decrease: f64, predicted: f64) {
        let rho = if predicted > 0.0 {
            decrease / predicted
        } else {
            1.0
        };
        self.lambda =
            (self.lambda * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3))).max(1e-15);
        self.nu = 2.0;
    }

    /// A step refused (or not positive definite); false once lambda has passed 1e16: no
    /// descent direction is left, the loop is at a minimum to rounding.
    #[must_use]
    pub fn refused(&mut self) -> bool {
        self.lambda *= self.nu;
        self.nu *= 2.0;
        self.lambda <= 1e16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * b.abs()
    }

    #[test]
    fn nielsens_update() {
        let mut d = Damping::START;
        // A perfect model (rho = 1): lambda divided by 3.
        d.taken(2.0, 2.0);
        assert!(close(d.lambda, 1e-9 / 3.0), "{}", d.lambda);
        // Refusals multiply by 2, 4, 8, ...; a taken step resets the factor to 2.
        assert!(d.refused() && d.refused());
        assert!(close(d.lambda, 1e-9 / 3.0 * 8.0), "{}", d.lambda);
        d.taken(1.0, 2.0); // rho = 1/2: lambda kept
        assert!(close(d.lambda, 1e-9 / 3.0 * 8.0), "{}", d.lambda);
        assert!(d.refused());
        assert!(close(d.lambda, 1e-9 / 3.0 * 16.0), "{}", d.lambda);
        let mut far = Damping {
            lambda: 1e15,
            nu: 2.0,
        };
        // 2e15, 8e15, then 6.4e16: past 1e16, given up.
        assert!(far.refused() && far.refused() && !far.refused());
    }
}
