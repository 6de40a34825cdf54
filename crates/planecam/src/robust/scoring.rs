//! MSAC scoring (Torr & Zisserman, "MLESAC: a new robust estimator with application to
//! estimating image geometry", CVIU 78, 2000): the truncated quadratic cost
//! sum_i min(e_i^2, T^2) of the reprojection errors e_i in pixels, with threshold T.
//!
//! A camera maps plane points (x, y, 0) to pixels through G = K [r1 r2 t] (paper eqs. 3-4 and
//! 8): the third coordinate of G (x, y, 1) is the point's depth, so a point behind the camera
//! (depth <= 0) counts as an outlier whatever its pixel distance.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::Intrinsics;

/// A camera hypothesis: intrinsics, pose and its plane-to-pixel map G = K [r1 r2 t].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    pub intrinsics: Intrinsics,
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
    /// G = K [r1 r2 t]: (u w, v w, w) = G (x, y, 1), w the depth.
    pub g: Matrix3<f64>,
}

impl Hypothesis {
    pub fn new(intrinsics: Intrinsics, rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        let p = Matrix3::from_columns(&[
            rotation.column(0).into(),
            rotation.column(1).into(),
            translation,
        ]);
        Hypothesis {
            intrinsics,
            rotation,
            translation,
            g: intrinsics.k() * p,
        }
    }

    /// The squared reprojection error of one correspondence; infinite behind the camera.
    #[inline]
    pub fn error2(&self, p: &Vector2<f64>, q: &Vector2<f64>) -> f64 {
        let g = &self.g;
        let w = g[(2, 0)] * p.x + g[(2, 1)] * p.y + g[(2, 2)];
        if !(w > 0.0) {
            return f64::INFINITY;
        }
        let iw = 1.0 / w;
        let du = (g[(0, 0)] * p.x + g[(0, 1)] * p.y + g[(0, 2)]) * iw - q.x;
        let dv = (g[(1, 0)] * p.x + g[(1, 1)] * p.y + g[(1, 2)]) * iw - q.y;
        du * du + dv * dv
    }
}

/// The MSAC score of a hypothesis: truncated cost and inlier count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// sum_i min(e_i^2, T^2), px^2.
    pub cost: f64,
    /// The number of points with e_i^2 < T^2 (in front of the camera).
    pub inliers: usize,
}

impl Score {
    /// The worst possible score (no hypothesis yet).
    pub fn worst() -> Self {
        Score {
            cost: f64::INFINITY,
            inliers: 0,
        }
    }
}

/// The MSAC score of `h` on all correspondences with squared threshold `t2`. Scoring stops as
/// soon as the partial cost exceeds `bound` (the best cost so far: the hypothesis cannot win),
/// and then returns `None`. The cost only grows, so this changes no decision.
pub fn msac(
    h: &Hypothesis,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    t2: f64,
    bound: f64,
) -> Option<Score> {
    let mut cost = 0.0;
    let mut inliers = 0;
    let g = &h.g;
    // Check the bound every 16 points: the comparison is cheap, but not free. The inlier test
    // is |(a, b) - q w|^2 < T^2 w^2 with (a, b, w) = G (x, y, 1), w > 0: no division for the
    // outliers.
    for (chunk_o, chunk_i) in object.chunks(16).zip(image.chunks(16)) {
        for (p, q) in chunk_o.iter().zip(chunk_i) {
            let w = g[(2, 0)] * p.x + g[(2, 1)] * p.y + g[(2, 2)];
            let du = g[(0, 0)] * p.x + g[(0, 1)] * p.y + g[(0, 2)] - q.x * w;
            let dv = g[(1, 0)] * p.x + g[(1, 1)] * p.y + g[(1, 2)] - q.y * w;
            let (d2, w2) = (du * du + dv * dv, w * w);
            if w > 0.0 && d2 < t2 * w2 {
                cost += d2 / w2;
                inliers += 1;
            } else {
                cost += t2;
            }
        }
        if cost > bound {
            return None;
        }
    }
    Some(Score { cost, inliers })
}

/// The inlier mask of `h`: e_i^2 < t2 and in front of the camera.
pub fn inlier_mask(
    h: &Hypothesis,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    t2: f64,
    mask: &mut Vec<bool>,
) {
    mask.clear();
    mask.extend(object.iter().zip(image).map(|(p, q)| h.error2(p, q) < t2));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rvec_to_rotation;

    #[test]
    fn error_is_the_camera_projection_and_behind_is_infinite() {
        let k = Intrinsics {
            f: 800.0,
            alpha: 1.2,
            cx: 320.0,
            cy: 240.0,
        };
        let r = rvec_to_rotation(&Vector3::new(0.3, -0.2, 0.1));
        let t = Vector3::new(0.1, 0.2, 5.0);
        let h = Hypothesis::new(k, r, t);
        let p = Vector2::new(0.4, -0.3);
        let uv = k.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap();
        assert!(h.error2(&p, &uv) < 1e-20);
        assert!((h.error2(&p, &(uv + Vector2::new(3.0, 4.0))) - 25.0).abs() < 1e-9);
        let behind = Hypothesis::new(k, r, -t);
        assert_eq!(behind.error2(&p, &uv), f64::INFINITY);
        let obj = vec![p; 40];
        let mut img = vec![uv; 40];
        img[3].x += 10.0;
        let s = msac(&h, &obj, &img, 4.0, f64::INFINITY).unwrap();
        assert_eq!(s.inliers, 39);
        assert!((s.cost - 4.0).abs() < 1e-9);
        // Bounded scoring gives up once the bound is passed.
        let mut far = img.clone();
        for q in far.iter_mut().take(20) {
            q.y += 50.0;
        }
        assert!(msac(&h, &obj, &far, 4.0, 30.0).is_none());
    }
}
