//! Lines, circles and points off the plane as observations of `estimate`
//! (`ObjectPoints::Field`): exact recovery on a broadcast-like view of a soccer pitch, alone
//! and with points, and the typed errors of too little or bad input.

use nalgebra::{Matrix3, Vector2, Vector3};
use planecam::interrupt::Never;
use planecam::{
    estimate, AlphaModel, Circle, DistortionModel, Elements, Error, EstimateOptions, Intrinsics,
    Line, ObjectPoints,
};

const SIZE: (f64, f64) = (1920.0, 1080.0);

fn truth() -> (Intrinsics, Matrix3<f64>, Vector3<f64>) {
    let k = Intrinsics {
        f: 900.0,
        alpha: 1.0,
        cx: 959.5,
        cy: 539.5,
    };
    // Behind the touch line, 18 m up, looking at the centre circle (z up = x cross y).
    let centre = Vector3::new(-5.0, -55.0, 18.0);
    let z = (Vector3::new(5.0, 0.0, 0.0) - centre).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
    (k, r, -(r * centre))
}

fn pixel(x: &Vector3<f64>) -> Option<Vector2<f64>> {
    let (k, r, t) = truth();
    let q = k.project(&(r * x + t))?;
    let inside = (0.0..SIZE.0).contains(&q.x) && (0.0..SIZE.1).contains(&q.y);
    ((r * x + t).z > 0.0 && inside).then_some(q)
}

fn v3(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// The pitch's lines (visible parts sampled at 6 pixels), the centre circle, goal-area
/// crossbar-like bar and posts off the plane.
fn field() -> Elements {
    let segments = [
        (v3(-52.5, -34.0, 0.0), v3(52.5, -34.0, 0.0)),
        (v3(-52.5, 34.0, 0.0), v3(52.5, 34.0, 0.0)),
        (v3(0.0, -34.0, 0.0), v3(0.0, 34.0, 0.0)),
        (v3(-36.0, -20.16, 0.0), v3(-36.0, 20.16, 0.0)),
        (v3(36.0, -20.16, 0.0), v3(36.0, 20.16, 0.0)),
        (v3(-52.5, -20.16, 0.0), v3(-36.0, -20.16, 0.0)),
        (v3(36.0, -20.16, 0.0), v3(52.5, -20.16, 0.0)),
    ];
    let lines = segments
        .iter()
        .filter_map(|&(a, b)| {
            let pixels: Vec<_> = (0..=200)
                .filter_map(|i| pixel(&(a + (b - a) * (i as f64 / 200.0))))
                .collect();
            (pixels.len() >= 2).then(|| Line {
                a,
                b,
                pixels: (0..6).map(|k| pixels[k * (pixels.len() - 1) / 5]).collect(),
            })
        })
        .collect();
    let circle = Circle {
        centre: Vector2::zeros(),
        radius: 9.15,
        pixels: (0..12)
            .filter_map(|k| {
                let s = k as f64 * std::f64::consts::TAU / 12.0;
                pixel(&v3(9.15 * s.cos(), 9.15 * s.sin(), 0.0))
            })
            .collect(),
    };
    let off_plane = vec![v3(5.0, 0.0, 2.0), v3(12.0, -6.0, 3.0), v3(-3.0, 4.0, 2.44)];
    let off_plane_image = off_plane.iter().map(|x| pixel(x).unwrap()).collect();
    Elements {
        lines,
        circles: vec![circle],
        off_plane,
        off_plane_image,
    }
}

fn opts() -> EstimateOptions {
    EstimateOptions {
        alpha: AlphaModel::default_for(false),
        distortion: DistortionModel::None,
        ..EstimateOptions::default()
    }
    .with_image_size(Some(SIZE))
}

fn assert_exact(e: &planecam::Estimate, what: &str) {
    let (k, r, t) = truth();
    assert!(
        (e.intrinsics.f / k.f - 1.0).abs() < 1e-8,
        "{what}: f = {}",
        e.intrinsics.f
    );
    assert!((e.rotation - r).norm() < 1e-8, "{what}: R");
    assert!((e.translation - t).norm() < 1e-8 * t.norm(), "{what}: t");
}

#[test]
fn lines_circles_and_off_plane_points_recover_the_camera_exactly() {
    let all = field();
    assert!(all.lines.len() >= 5, "{} lines visible", all.lines.len());
    let pp = Vector2::new(959.5, 539.5);
    let lines_only = Elements {
        lines: all.lines.clone(),
        ..Elements::default()
    };
    let with_circle = Elements {
        circles: all.circles.clone(),
        ..lines_only.clone()
    };
    let with_posts = Elements {
        off_plane: all.off_plane.clone(),
        off_plane_image: all.off_plane_image.clone(),
        ..lines_only.clone()
    };
    for (what, el) in [
        ("lines", &lines_only),
        ("lines + circle", &with_circle),
        ("lines + off-plane", &with_posts),
        ("all", &all),
    ] {
        let obs = ObjectPoints::Field {
            points: &[],
            elements: el,
        };
        let e = estimate(obs, &[], pp, &opts(), &Never).unwrap();
        assert_exact(&e, what);
        assert_eq!(
            e.element_residuals.len(),
            el.lines.len() + el.circles.len() + usize::from(!el.off_plane.is_empty())
        );
        assert!(e.element_residuals.iter().all(|r| r.rms < 1e-6), "{what}");
        assert!(e.std()[0].is_finite() || e.std()[0].is_nan());
    }
    // With points: two pitch marks and two lines.
    let points = [Vector2::new(-41.5, 0.0), Vector2::new(0.0, 0.0)];
    let image: Vec<_> = points
        .iter()
        .map(|p| pixel(&v3(p.x, p.y, 0.0)).unwrap())
        .collect();
    let three = Elements {
        lines: all.lines[..3].to_vec(),
        ..Elements::default()
    };
    let obs = ObjectPoints::Field {
        points: &points,
        elements: &three,
    };
    let e = estimate(obs, &image, pp, &opts(), &Never).unwrap();
    assert_exact(&e, "points + lines");
    assert_eq!(e.element_residuals[0].kind.name(), "points");
}

#[test]
fn too_little_or_bad_elements_are_typed_errors_naming_them() {
    let all = field();
    let pp = Vector2::new(959.5, 539.5);
    let run = |el: &Elements| {
        estimate(
            ObjectPoints::Field {
                points: &[],
                elements: el,
            },
            &[],
            pp,
            &opts(),
            &Never,
        )
        .unwrap_err()
    };
    let three = Elements {
        lines: all.lines[..3].to_vec(),
        circles: all.circles.clone(),
        ..Elements::default()
    };
    let e = run(&three);
    assert!(
        matches!(
            e,
            Error::TooFewElements {
                points: 0,
                lines: 3,
                needed: 4
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("add 1 more"), "{e}");
    let mut bad = all.clone();
    bad.lines[3].pixels.truncate(1);
    assert_eq!(
        run(&bad).to_string(),
        "lines[3]: needs at least 2 pixels; got 1"
    );
    let mut bad = all.clone();
    bad.lines[1].b = bad.lines[1].a;
    assert!(run(&bad)
        .to_string()
        .starts_with("lines[1]: its segment has zero length"));
    let mut bad = all.clone();
    bad.circles[0].radius = -1.0;
    assert!(run(&bad)
        .to_string()
        .starts_with("circles[0]: needs a positive, finite radius"));
    let mut bad = all.clone();
    bad.circles[0].pixels.truncate(2);
    assert_eq!(
        run(&bad).to_string(),
        "circles[0]: needs at least 3 pixels; got 2"
    );
    let mut bad = all.clone();
    bad.lines[0].pixels[1].x = f64::NAN;
    assert_eq!(run(&bad).to_string(), "lines[0]: pixel 1 is NaN");
    let mut bad = all;
    bad.off_plane[2].z = f64::NAN;
    assert!(run(&bad).to_string().starts_with("off_plane[2]:"));
}
