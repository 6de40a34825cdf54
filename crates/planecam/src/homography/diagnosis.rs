//! Why correspondences fix no unique homography, for the error message: repeated points, a
//! collinear triple (four points), collinear sets, or collinear images of a general plane (the
//! plane passes through the camera centre); and the principal spread of a point set.

use nalgebra::Vector2;

use super::normalization::{hartley, COLLINEAR_TOL};
use crate::error::{Arg, Degeneracy};

/// Explains why a point set cannot fix a homography: a repeated point, a collinear triple
/// (four points) or collinearity of the whole set. Slow path, only called on failure.
pub(crate) fn diagnose_point_set(arg: Arg, points: &[Vector2<f64>]) -> Option<Degeneracy> {
    let Some((c, s)) = hartley(points) else {
        return Some(if points.len() > 1 {
            Degeneracy::RepeatedPoints {
                arg,
                first: 0,
                second: 1,
            }
        } else {
            Degeneracy::AllCollinear { arg }
        });
    };
    let q: Vec<Vector2<f64>> = points.iter().map(|p| (p - c) * s).collect();
    if let Some((first, second)) = first_repeat(&q, REPEAT_TOL) {
        return Some(Degeneracy::RepeatedPoints { arg, first, second });
    }
    if is_collinear(&q) {
        return Some(Degeneracy::AllCollinear { arg });
    }
    if q.len() == 4 {
        for omit in (0..4).rev() {
            let idx: Vec<usize> = (0..4).filter(|&k| k != omit).collect();
            let (a, b, c) = (q[idx[0]], q[idx[1]], q[idx[2]]);
            let area2 = (b - a).perp(&(c - a));
            if area2.abs() <= COLLINEAR_TOL {
                return Some(Degeneracy::CollinearTriple {
                    arg,
                    indices: [idx[0], idx[1], idx[2]],
                });
            }
        }
    }
    None
}

/// Distance (in Hartley-normalized units) below which two points count as the same point.
const REPEAT_TOL: f64 = 1e-12;

/// The first repeated point: the smallest `second` such that an earlier point lies within
/// `tol` of it, and the smallest such `first`. Expected O(N): the points are hashed into a grid
/// of cells `tol` wide, and each is compared with the points of its cell and the 8 around it (a
/// cell holds at most 4 points more than `tol` apart). Finite coordinates of moderate size (as
/// normalized points have) are assumed.
pub(crate) fn first_repeat(q: &[Vector2<f64>], tol: f64) -> Option<(usize, usize)> {
    use std::collections::HashMap;
    let cell = |p: &Vector2<f64>| ((p.x / tol).floor() as i64, (p.y / tol).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::with_capacity(q.len());
    for (j, p) in q.iter().enumerate() {
        let (cx, cy) = cell(p);
        let mut first: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(members) = grid.get(&(cx.saturating_add(dx), cy.saturating_add(dy)))
                else {
                    continue;
                };
                for &i in members {
                    if (q[i] - p).norm() <= tol && first.is_none_or(|f| i < f) {
                        first = Some(i);
                    }
                }
            }
        }
        if let Some(i) = first {
            return Some((i, j));
        }
        grid.entry((cx, cy)).or_default().push(j);
    }
    None
}

/// The variances of a point set along its two principal axes, (thinner, thicker) (O(N), no
/// allocation).
pub fn principal_spread(points: &[Vector2<f64>]) -> (f64, f64) {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let half_tr = 0.5 * (sxx + syy);
    let disc = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    ((half_tr - disc).max(0.0), half_tr + disc)
}

/// Whether a point set lies on one line: its thinner principal axis is below
/// sqrt([`COLLINEAR_TOL`]) of the thicker one.
pub(crate) fn is_collinear(points: &[Vector2<f64>]) -> bool {
    let (lmin, lmax) = principal_spread(points);
    !(lmin > COLLINEAR_TOL * lmax)
}

/// Why the correspondences fix no unique homography, for the error message.
pub(crate) fn diagnose(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Degeneracy {
    if let Some(d) = diagnose_point_set(Arg::ObjectPoints, object) {
        return d;
    }
    match diagnose_point_set(Arg::ImagePoints, image) {
        Some(Degeneracy::AllCollinear { .. }) => Degeneracy::PlaneThroughCentre,
        Some(d) => d,
        None => Degeneracy::AllCollinear {
            arg: Arg::ObjectPoints,
        },
    }
}
