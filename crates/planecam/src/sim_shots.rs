//! Seeded simulated broadcast shots for the tests and benchmarks of [`crate::sequence`]: a
//! camera at a fixed centre with one principal point and k1, panning along a 105 x 68 m pitch
//! and zooming, each frame's visible lines and centre circle sampled with Gaussian pixel
//! noise. Beside [`crate::sim`]; used by nothing in the estimators.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::{Camera, Distortion, Intrinsics};
use crate::observations::{Circle, Elements, Line};
use crate::rng::Rng;

/// A segment on the plane: its two ends.
pub type Segment = (Vector2<f64>, Vector2<f64>);

/// The image size of the simulated shots (width, height), px.
pub const SHOT_IMAGE_SIZE: (f64, f64) = (1280.0, 720.0);

/// The world-to-camera rotation of a camera at `c` looking at `aim`, image y towards +z (the
/// camera is at z < 0, above the plane of a pitch frame whose z points down).
pub fn look_at(c: &Vector3<f64>, aim: &Vector3<f64>) -> Matrix3<f64> {
    let z = (aim - c).normalize();
    let down = Vector3::new(0.0, 0.0, 1.0);
    let y = (down - z * down.dot(&z)).normalize();
    let x = y.cross(&z);
    Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()])
}

/// The lines of a 105 x 68 m pitch (touch lines, goal lines, the halfway line, the penalty
/// areas) and its centre circle.
pub fn pitch() -> (Vec<Segment>, Vec<(Vector2<f64>, f64)>) {
    let v = Vector2::new;
    let mut lines = vec![
        (v(-52.5, -34.0), v(52.5, -34.0)),
        (v(-52.5, 34.0), v(52.5, 34.0)),
        (v(-52.5, -34.0), v(-52.5, 34.0)),
        (v(52.5, -34.0), v(52.5, 34.0)),
        (v(0.0, -34.0), v(0.0, 34.0)),
    ];
    for s in [-1.0, 1.0] {
        lines.push((v(s * 36.0, -20.16), v(s * 36.0, 20.16)));
        lines.push((v(s * 36.0, -20.16), v(s * 52.5, -20.16)));
        lines.push((v(s * 36.0, 20.16), v(s * 52.5, 20.16)));
    }
    (lines, vec![(v(0.0, 0.0), 9.15)])
}

/// What a camera sees of the pitch: each line's and the circle's pixels inside the image
/// (`per` samples along each, those inside kept), with Gaussian noise of std `noise`.
pub fn observe(
    camera: &Camera,
    r: &Matrix3<f64>,
    c: &Vector3<f64>,
    noise: f64,
    rng: &mut Rng,
) -> Elements {
    let t = -r * c;
    let inside = |q: &Vector2<f64>| {
        q.x >= 0.0 && q.y >= 0.0 && q.x <= SHOT_IMAGE_SIZE.0 - 1.0 && q.y <= SHOT_IMAGE_SIZE.1 - 1.0
    };
    let see = |p: Vector3<f64>| {
        let xc = r * p + t;
        camera.project(&xc).filter(|q| inside(q) && xc.z > 1.0)
    };
    let mut noisy = |q: Vector2<f64>| q + Vector2::new(rng.normal(), rng.normal()) * noise;
    let (lines, circles) = pitch();
    let mut el = Elements::default();
    for (a, b) in lines {
        let px: Vec<Vector2<f64>> = (0..=40)
            .filter_map(|k| {
                let s = k as f64 / 40.0;
                see(Vector3::new(
                    a.x + s * (b.x - a.x),
                    a.y + s * (b.y - a.y),
                    0.0,
                ))
            })
            .collect();
        if px.len() >= 4 {
            let step = (px.len() / 4).max(1);
            let pixels = px.iter().step_by(step).map(|q| noisy(*q)).collect();
            el.lines.push(Line {
                a: Vector3::new(a.x, a.y, 0.0),
                b: Vector3::new(b.x, b.y, 0.0),
                pixels,
            });
        }
    }
    for (centre, radius) in circles {
        let px: Vec<Vector2<f64>> = (0..36)
            .filter_map(|k| {
                let s = k as f64 / 36.0 * std::f64::consts::TAU;
                see(Vector3::new(
                    centre.x + radius * s.cos(),
                    centre.y + radius * s.sin(),
                    0.0,
                ))
            })
            .collect();
        if px.len() >= 4 {
            el.circles.push(Circle {
                centre,
                radius,
                pixels: px.iter().step_by(3).map(|q| noisy(*q)).collect(),
            });
        }
    }
    el
}

/// A simulated shot: one camera, f and R per frame, what each frame sees.
pub struct Shot {
    pub centre: Vector3<f64>,
    /// The camera (f is per frame, in `f`).
    pub camera: Camera,
    pub f: Vec<f64>,
    pub r: Vec<Matrix3<f64>>,
    pub elements: Vec<Elements>,
}

/// A shot of `n` frames from `centre` (principal point (650, 350), k1 = -0.08, square pixels): the aim pans along the pitch, f zooms in and out.
pub fn shot(n: usize, centre: Vector3<f64>, noise: f64, seed: u64) -> Shot {
    let mut rng = Rng::new(seed);
    let base = Camera {
        intrinsics: Intrinsics {
            f: 1.0,
            alpha: 1.0,
            cx: 650.0,
            cy: 350.0,
        },
        distortion: Distortion {
            k1: -0.08,
            ..Distortion::ZERO
        },
    };
    let mut out = Shot {
        centre,
        camera: base,
        f: Vec::new(),
        r: Vec::new(),
        elements: Vec::new(),
    };
    for i in 0..n {
        let s = i as f64 / n.max(2) as f64;
        let aim = Vector3::new(-30.0 + 60.0 * s, 5.0 * (3.0 * s).sin(), 0.0);
        let f = 1500.0 + 600.0 * (2.0 * std::f64::consts::PI * s).sin().abs();
        let r = look_at(&centre, &aim);
        let mut cam = base;
        cam.intrinsics.f = f;
        out.elements
            .push(observe(&cam, &r, &centre, noise, &mut rng));
        out.f.push(f);
        out.r.push(r);
    }
    out
}
