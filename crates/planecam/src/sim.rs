//! Seeded synthetic scenes: a plane seen by a pinhole camera.
//!
//! The random numbers come from a small generator defined here (SplitMix64 seeding a
//! xoshiro256++ state) so that a seed gives the same scene on every platform and with every
//! version of every dependency.

use nalgebra::{Matrix3, Unit, UnitQuaternion, Vector2, Vector3};

use crate::camera::Intrinsics;

/// xoshiro256++ seeded by SplitMix64: fast, portable, reproducible.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator from a 64-bit seed.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut split = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng {
            s: [split(), split(), split(), split()],
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }

    /// Uniform in [0, 1), 53 random bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit(); // (0, 1]
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A rotation drawn uniformly from SO(3) (a normalized Gaussian quaternion).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        loop {
            let q = nalgebra::Quaternion::new(
                self.normal(),
                self.normal(),
                self.normal(),
                self.normal(),
            );
            if q.norm() > 1e-6 {
                return UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner();
            }
        }
    }
}

/// A synthetic view of points on the plane z = 0 of the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub intrinsics: Intrinsics,
    /// World to camera rotation.
    pub rotation: Matrix3<f64>,
    /// World to camera translation.
    pub translation: Vector3<f64>,
    /// Plane coordinates of the points.
    pub object: Vec<Vector2<f64>>,
    /// Their exact pixels.
    pub image: Vec<Vector2<f64>>,
}

impl Scene {
    /// Projects plane points through a camera. `None` if a point is not in front of it.
    pub fn new(
        intrinsics: Intrinsics,
        rotation: Matrix3<f64>,
        translation: Vector3<f64>,
        object: Vec<Vector2<f64>>,
    ) -> Option<Self> {
        let image = object
            .iter()
            .map(|p| {
                let xc = rotation * Vector3::new(p.x, p.y, 0.0) + translation;
                if xc.z > 0.0 {
                    intrinsics.project(&xc)
                } else {
                    None
                }
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Scene {
            intrinsics,
            rotation,
            translation,
            object,
            image,
        })
    }

    /// The plane normal in the camera frame, R e3 = (r13, r23, r33).
    pub fn normal(&self) -> Vector3<f64> {
        self.rotation.column(2).into()
    }

    /// The conditioning kappa of eq. (11) that this geometry has
    /// (2 |n_x n_y n_z| / ((1 - n_x^2)(1 - n_y^2)); see [`crate::degeneracy`]).
    pub fn true_conditioning(&self) -> f64 {
        let n = self.normal();
        2.0 * (n.x * n.y * n.z).abs() / ((1.0 - n.x * n.x) * (1.0 - n.y * n.y))
    }
}

/// Parameters of [`general_scene`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralSceneSpec {
    pub intrinsics: Intrinsics,
    /// Number of points.
    pub points: usize,
    /// Range of the angle between the plane normal and the optical axis, radians.
    pub tilt: (f64, f64),
}

/// A random plane in front of a camera: `points` points uniform in the square [-1, 1]^2 of the
/// plane, the plane tilted by an angle drawn from `tilt` about a random axis orthogonal to the
/// optical axis and spun by a random angle about its normal, its centre at a depth uniform in
/// [3, 8] and at most 0.3 of the depth off the optical axis. Points that would lie behind the
/// camera are redrawn (the scene is redrawn as a whole).
pub fn general_scene(rng: &mut Rng, spec: &GeneralSceneSpec) -> Scene {
    loop {
        let theta = rng.uniform(spec.tilt.0, spec.tilt.1);
        let phi = rng.uniform(0.0, std::f64::consts::TAU);
        let spin = rng.uniform(0.0, std::f64::consts::TAU);
        let axis = Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0));
        let tilt = nalgebra::Rotation3::from_axis_angle(&axis, theta);
        let spin = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), spin);
        let rotation = (tilt * spin).into_inner();
        let depth = rng.uniform(3.0, 8.0);
        let centre = Vector3::new(
            rng.uniform(-0.3, 0.3) * depth,
            rng.uniform(-0.3, 0.3) * depth,
            depth,
        );
        let object: Vec<Vector2<f64>> = (0..spec.points)
            .map(|_| Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)))
            .collect();
        if let Some(scene) = Scene::new(spec.intrinsics, rotation, centre, object) {
            return scene;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generator_is_reproducible_and_roughly_uniform() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        let xs: Vec<u64> = (0..5).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..5).map(|_| b.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(Rng::new(8).next_u64(), xs[0]);
        let mut r = Rng::new(1);
        let n = 20000;
        let mean = (0..n).map(|_| r.unit()).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let m2 = (0..n).map(|_| r.normal().powi(2)).sum::<f64>() / n as f64;
        assert!((m2 - 1.0).abs() < 0.05, "{m2}");
        let q = r.rotation();
        assert!((q.transpose() * q - Matrix3::identity()).norm() < 1e-12);
    }
}
