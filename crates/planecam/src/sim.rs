//! Seeded synthetic scenes: a plane seen by a pinhole camera.
//!
//! The random numbers come from the crate's portable generator ([`crate::rng::Rng`]), so that
//! a seed gives the same scene on every platform and with every version of every dependency.
//!
//! Two generators: [`general_scene`] (the property tests' wide range of cameras) and
//! [`paper_scene`], the scenes of the paper's experiment (section 5), with the [`NoiseModel`]
//! that perturbs their pixels.

use nalgebra::{Matrix3, Unit, Vector2, Vector3};

use crate::camera::Intrinsics;
use crate::error::{Arg, Error, Result};
pub use crate::rng::Rng;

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

// ---------------------------------------------------------------------------------------------
// The paper's experiment (section 5).

/// Focal length of the paper's experiment (section 5), pixels.
pub const PAPER_F: f64 = 1000.0;
/// Pixel aspect ratio alpha = fy / fx of the paper's experiment (section 5).
pub const PAPER_ALPHA: f64 = 0.8;
/// Image width and height of the paper's experiment (section 5), pixels. The principal point is
/// the image centre, ((w - 1) / 2, (h - 1) / 2) = (255.5, 255.5).
pub const PAPER_IMAGE_SIZE: (u32, u32) = (512, 512);
/// Random points generated on the plane in each trial (section 5).
pub const PAPER_PLANE_POINTS: usize = 100;

/// Largest angle between the optical axis and the plane normal (our choice; the paper does not
/// say): 80 degrees. Views closer to grazing squeeze the visible points onto a few lines.
pub const MAX_VIEW_ANGLE_DEG: f64 = 80.0;
/// Range of the distance from the camera centre to the plane along the optical axis, in units
/// of the half-side of the square holding the points (our choice). At distance 4 a
/// fronto-parallel view of the square just fills the 512-pixel width at f = 1000.
pub const DISTANCE_RANGE: (f64, f64) = (2.0, 6.0);
/// The optical axis meets the plane at a point uniform in [-AIM_RANGE, AIM_RANGE]^2 (our choice).
pub const AIM_RANGE: f64 = 0.5;
/// A chosen quadrilateral is "tiny" if the RMS distance of its four pixels from their centroid
/// is below this many pixels (our choice).
pub const MIN_QUAD_RADIUS_PX: f64 = 25.0;
/// A chosen quadrilateral is "nearly collinear" if its smallest triangle (three of the four
/// pixels) has an area below this fraction of the squared RMS radius (our choice; a square
/// scores 1, three exactly collinear points 0).
pub const MIN_QUAD_SHAPE: f64 = 0.05;
/// Scene draws allowed before [`paper_scene`] gives up (only reachable when asking for nearly
/// all of the plane's points to be inside the image).
pub const MAX_SCENE_ATTEMPTS: u32 = 10_000;

/// Parameters of [`paper_scene`]; [`Default`] is the paper's experiment with four points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperSceneSpec {
    /// Focal length, pixels.
    pub f: f64,
    /// Aspect ratio fy / fx.
    pub alpha: f64,
    /// Image width and height, pixels.
    pub image_size: (u32, u32),
    /// Points drawn on the plane.
    pub plane_points: usize,
    /// Points kept per view (4 in the paper; more to go beyond it).
    pub points: usize,
}

impl Default for PaperSceneSpec {
    fn default() -> Self {
        PaperSceneSpec {
            f: PAPER_F,
            alpha: PAPER_ALPHA,
            image_size: PAPER_IMAGE_SIZE,
            plane_points: PAPER_PLANE_POINTS,
            points: 4,
        }
    }
}

impl PaperSceneSpec {
    /// The camera: f, alpha and the principal point at the image centre.
    pub fn intrinsics(&self) -> Intrinsics {
        let (w, h) = self.image_size;
        Intrinsics {
            f: self.f,
            alpha: self.alpha,
            cx: (f64::from(w) - 1.0) / 2.0,
            cy: (f64::from(h) - 1.0) / 2.0,
        }
    }

    /// Checks the parameters; errors name the argument.
    pub fn check(&self) -> Result<()> {
        let invalid = |arg, problem: String| Err(Error::InvalidValue { arg, problem });
        if !(self.f.is_finite() && self.f > 0.0 && self.alpha.is_finite() && self.alpha > 0.0) {
            return invalid(
                Arg::Options,
                format!(
                    "f and alpha must be finite and > 0; got f = {}, alpha = {}",
                    self.f, self.alpha
                ),
            );
        }
        if self.image_size.0 == 0 || self.image_size.1 == 0 {
            return invalid(
                Arg::ImageSize,
                format!("must be positive; got {:?}", self.image_size),
            );
        }
        if self.points < 4 || self.points > self.plane_points {
            return invalid(
                Arg::Points,
                format!(
                    "must be between 4 (the paper's minimum) and {} (the points on the plane); \
                     got {}",
                    self.plane_points, self.points
                ),
            );
        }
        Ok(())
    }

    fn inside(&self, p: &Vector2<f64>) -> bool {
        // The image covers [-0.5, w - 0.5] x [-0.5, h - 0.5] (pixel centres at integers).
        let (w, h) = (f64::from(self.image_size.0), f64::from(self.image_size.1));
        (-0.5..=w - 0.5).contains(&p.x) && (-0.5..=h - 0.5).contains(&p.y)
    }
}

/// A view of the paper's experiment: the chosen points and the number of scene draws it took.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperScene {
    /// The camera, the pose and the chosen points with their exact pixels.
    pub scene: Scene,
    /// How many scenes were drawn (1 if the first was usable).
    pub attempts: u32,
}

/// Whether four pixels make a usable quadrilateral: not tiny (RMS radius at least
/// [`MIN_QUAD_RADIUS_PX`]) and not nearly collinear (smallest triangle at least
/// [`MIN_QUAD_SHAPE`] times the squared RMS radius).
pub fn usable_quadrilateral(p: &[Vector2<f64>; 4]) -> bool {
    let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
    let r2 = p.iter().map(|q| (q - c).norm_squared()).sum::<f64>() / 4.0;
    let area = |a: usize, b: usize, d: usize| 0.5 * (p[b] - p[a]).perp(&(p[d] - p[a])).abs();
    let smallest = [area(1, 2, 3), area(0, 2, 3), area(0, 1, 3), area(0, 1, 2)]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    r2 >= MIN_QUAD_RADIUS_PX * MIN_QUAD_RADIUS_PX && smallest >= MIN_QUAD_SHAPE * r2
}

/// One scene of the paper's experiment (section 5: "pick a random plane, generate 100 random
/// points on it, a random camera rotation and translation, and keep 4 object points whose
/// images fall inside the 512 x 512 image"). The choices the paper leaves open are ours:
///
/// - **Plane and points**: the plane is the world plane z = 0 (paper eq. 4) and its points are
///   uniform in the square [-1, 1]^2; a random plane relative to the camera comes from the
///   random camera pose.
/// - **Rotation**: uniform on SO(3), kept if the camera sees the plane **from its front** (the
///   camera centre on the side z > 0, the optical axis pointing into the plane) at an angle of
///   at most [`MAX_VIEW_ANGLE_DEG`] between the optical axis and the normal. So the normal is
///   uniform over a spherical cap of the camera's view directions, and the roll is uniform.
/// - **Translation**: the optical axis meets the plane at a point uniform in
///   [-[`AIM_RANGE`], [`AIM_RANGE`]]^2, the camera centre at a distance uniform in
///   [`DISTANCE_RANGE`] from it along the axis; t = -R C.
/// - **Which points**: the first `points` of the `plane_points` (in the order drawn, so a
///   uniform random choice among those that project inside the image, in front of the
///   camera); the image covers [-0.5, w - 0.5] x [-0.5, h - 0.5].
/// - **Rejection**: if fewer than `points` project inside, or the first four of them form a
///   tiny or nearly collinear quadrilateral ([`usable_quadrilateral`]), the whole scene is
///   drawn again from the same generator. Orientations near the degenerate set of eq. (11)
///   (plane nearly parallel to a camera axis) are **not** rejected: they are part of the
///   random experiment and show up as outliers in the means.
///
/// Fails only if [`PaperSceneSpec::check`] does, or after [`MAX_SCENE_ATTEMPTS`] draws.
pub fn paper_scene(rng: &mut Rng, spec: &PaperSceneSpec) -> Result<PaperScene> {
    spec.check()?;
    let intrinsics = spec.intrinsics();
    let min_cos = MAX_VIEW_ANGLE_DEG.to_radians().cos();
    for attempts in 1..=MAX_SCENE_ATTEMPTS {
        // The optical axis in the world frame is the third row of R; its z component is r33.
        let rotation = loop {
            let r = rng.rotation();
            if -r[(2, 2)] >= min_cos {
                break r;
            }
        };
        let axis = Vector3::new(rotation[(2, 0)], rotation[(2, 1)], rotation[(2, 2)]);
        let aim = Vector3::new(
            rng.uniform(-AIM_RANGE, AIM_RANGE),
            rng.uniform(-AIM_RANGE, AIM_RANGE),
            0.0,
        );
        let centre = aim - axis * rng.uniform(DISTANCE_RANGE.0, DISTANCE_RANGE.1);
        let translation = -(rotation * centre);
        let mut object = Vec::with_capacity(spec.points);
        let mut image = Vec::with_capacity(spec.points);
        for _ in 0..spec.plane_points {
            let p = Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            if object.len() == spec.points {
                continue; // keep drawing: the generator's state must not depend on `points`
            }
            let xc = rotation * Vector3::new(p.x, p.y, 0.0) + translation;
            if xc.z <= 0.0 {
                continue;
            }
            if let Some(uv) = intrinsics.project(&xc).filter(|uv| spec.inside(uv)) {
                object.push(p);
                image.push(uv);
            }
        }
        if object.len() == spec.points
            && usable_quadrilateral(&[image[0], image[1], image[2], image[3]])
        {
            let scene = Scene {
                intrinsics,
                rotation,
                translation,
                object,
                image,
            };
            return Ok(PaperScene { scene, attempts });
        }
    }
    Err(Error::InvalidValue {
        arg: Arg::Points,
        problem: format!(
            "is too large: {MAX_SCENE_ATTEMPTS} random scenes gave fewer than {} of the {} plane \
             points inside the image; ask for fewer points",
            spec.points, spec.plane_points
        ),
    })
}

/// The noise added to each pixel coordinate in the experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NoiseModel {
    /// Uniform in [-a, a] for a level a (the paper's section 5).
    Uniform,
    /// Gaussian with standard deviation sigma = the level (beyond the paper).
    Gaussian,
}

impl NoiseModel {
    /// All models, in the order of their names.
    pub const ALL: [NoiseModel; 2] = [NoiseModel::Uniform, NoiseModel::Gaussian];

    /// The model's name: `uniform` or `gaussian`.
    pub fn name(self) -> &'static str {
        match self {
            NoiseModel::Uniform => "uniform",
            NoiseModel::Gaussian => "gaussian",
        }
    }

    /// The model of a name (`uniform` or `gaussian`).
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| Error::InvalidValue {
                arg: Arg::Noise,
                problem: format!("must be 'uniform' or 'gaussian'; got '{name}'"),
            })
    }

    /// A noise pattern of unit level for `n` points: multiply it by the level. One draw per
    /// coordinate (u then v, point by point), from `rng`.
    pub fn unit_pattern(self, rng: &mut Rng, n: usize) -> Vec<Vector2<f64>> {
        let mut draw = || match self {
            NoiseModel::Uniform => rng.uniform(-1.0, 1.0),
            NoiseModel::Gaussian => rng.normal(),
        };
        (0..n)
            .map(|_| {
                let u = draw();
                Vector2::new(u, draw())
            })
            .collect()
    }
}

/// The largest noise level (pixels): a million times the paper's largest, far beyond the
/// 512-pixel image, and small enough that noisy pixels stay in the solvers' range.
pub const MAX_NOISE_LEVEL: f64 = 1e6;

/// Checks a noise level (amplitude or sigma, pixels): in [0, [`MAX_NOISE_LEVEL`]].
pub fn check_noise_level(level: f64) -> Result<()> {
    if (0.0..=MAX_NOISE_LEVEL).contains(&level) {
        Ok(())
    } else {
        Err(Error::InvalidValue {
            arg: Arg::NoiseLevels,
            problem: format!(
                "must be finite and in [0, {MAX_NOISE_LEVEL:e}] (pixels); got {level}"
            ),
        })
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

    #[test]
    fn paper_scenes_follow_the_documented_choices() {
        let spec = PaperSceneSpec::default();
        let min_cos = MAX_VIEW_ANGLE_DEG.to_radians().cos();
        let mut rng = Rng::new(3);
        let mut attempts = 0;
        for _ in 0..500 {
            let p = paper_scene(&mut rng, &spec).unwrap();
            attempts += p.attempts;
            let s = &p.scene;
            assert_eq!((s.object.len(), s.image.len()), (4, 4));
            assert_eq!(s.intrinsics.principal_point(), Vector2::new(255.5, 255.5));
            assert!((s.rotation.determinant() - 1.0).abs() < 1e-12);
            // The camera centre is on the front side z > 0, looking into the plane.
            let centre = -(s.rotation.transpose() * s.translation);
            assert!(centre.z > 0.0 && -s.rotation[(2, 2)] >= min_cos);
            for (o, i) in s.object.iter().zip(&s.image) {
                assert!(o.x.abs() <= 1.0 && o.y.abs() <= 1.0);
                assert!(spec.inside(i));
                let xc = s.rotation * Vector3::new(o.x, o.y, 0.0) + s.translation;
                assert!(xc.z > 0.0);
                assert!((s.intrinsics.project(&xc).unwrap() - i).norm() < 1e-9);
            }
            assert!(usable_quadrilateral(&[
                s.image[0], s.image[1], s.image[2], s.image[3]
            ]));
        }
        // Rejections are rare with four points.
        assert!(attempts < 700, "{attempts}");
    }

    #[test]
    fn more_points_extend_the_same_scene() {
        let four = paper_scene(&mut Rng::new(9), &PaperSceneSpec::default()).unwrap();
        let spec = PaperSceneSpec {
            points: 10,
            ..PaperSceneSpec::default()
        };
        let ten = paper_scene(&mut Rng::new(9), &spec).unwrap();
        if ten.attempts == four.attempts {
            assert_eq!(ten.scene.object[..4], four.scene.object[..]);
            assert_eq!(ten.scene.rotation, four.scene.rotation);
        }
        assert_eq!(ten.scene.object.len(), 10);
    }

    #[test]
    fn bad_specs_and_levels_name_the_argument() {
        for points in [3, 101] {
            let spec = PaperSceneSpec {
                points,
                ..PaperSceneSpec::default()
            };
            let e = paper_scene(&mut Rng::new(0), &spec).unwrap_err();
            assert!(e.to_string().starts_with("points must be between 4"), "{e}");
        }
        let e = check_noise_level(-0.1).unwrap_err();
        assert!(
            e.to_string().starts_with("noise_levels must be finite"),
            "{e}"
        );
        assert!(check_noise_level(f64::NAN).is_err());
        assert!(NoiseModel::from_name("laplace")
            .unwrap_err()
            .to_string()
            .starts_with("noise must be"));
        assert_eq!(
            NoiseModel::from_name("gaussian").unwrap(),
            NoiseModel::Gaussian
        );
    }

    #[test]
    fn unit_noise_patterns_have_the_right_spread() {
        let mut rng = Rng::new(5);
        let u = NoiseModel::Uniform.unit_pattern(&mut rng, 20000);
        assert!(u.iter().all(|p| p.x.abs() <= 1.0 && p.y.abs() <= 1.0));
        let var = u.iter().map(|p| p.x * p.x).sum::<f64>() / u.len() as f64;
        assert!((var - 1.0 / 3.0).abs() < 0.01, "{var}");
        let g = NoiseModel::Gaussian.unit_pattern(&mut rng, 20000);
        let var = g.iter().map(|p| p.y * p.y).sum::<f64>() / g.len() as f64;
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }
}
