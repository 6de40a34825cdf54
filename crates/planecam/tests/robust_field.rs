//! `estimate_robust` on a sports field (`ObjectPoints::Field`): each line, circle and point off
//! the plane one element; mislabelled lines and a wrong circle flagged as wholes, the camera
//! that of `estimate` on the clean elements; determinism, interruption and the typed errors.

use nalgebra::{Matrix3, Vector2, Vector3};
use planecam::interrupt::Never;
use planecam::{
    estimate, estimate_robust, AlphaModel, Circle, DistortionModel, Elements, Error,
    EstimateOptions, Intrinsics, Line, ObjectPoints, RobustOptions,
};

const SIZE: (f64, f64) = (1920.0, 1080.0);
const PP: Vector2<f64> = Vector2::new(959.5, 539.5);

fn truth() -> (Intrinsics, Matrix3<f64>, Vector3<f64>) {
    let k = Intrinsics {
        f: 1400.0,
        alpha: 1.0,
        cx: PP.x,
        cy: PP.y,
    };
    // Behind the touch line, 20 m up, looking at the right penalty area.
    let centre = Vector3::new(20.0, -60.0, 20.0);
    let z = (Vector3::new(30.0, 0.0, 0.0) - centre).normalize();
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

/// The right half's lines (visible parts, 4 pixels each), the penalty arc's circle, the
/// penalty mark and the goal's posts off the plane.
fn field() -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>, Elements) {
    let segments = [
        (v3(0.0, -34.0, 0.0), v3(52.5, -34.0, 0.0)),
        (v3(0.0, -34.0, 0.0), v3(0.0, 34.0, 0.0)),
        (v3(52.5, -34.0, 0.0), v3(52.5, 34.0, 0.0)),
        (v3(36.0, -20.16, 0.0), v3(36.0, 20.16, 0.0)),
        (v3(36.0, -20.16, 0.0), v3(52.5, -20.16, 0.0)),
        (v3(36.0, 20.16, 0.0), v3(52.5, 20.16, 0.0)),
        (v3(47.0, -9.16, 0.0), v3(47.0, 9.16, 0.0)),
        (v3(47.0, -9.16, 0.0), v3(52.5, -9.16, 0.0)),
        (v3(47.0, 9.16, 0.0), v3(52.5, 9.16, 0.0)),
        (v3(52.5, -3.66, -2.44), v3(52.5, 3.66, -2.44)),
    ];
    let lines: Vec<Line> = segments
        .iter()
        .filter_map(|&(a, b)| {
            let pixels: Vec<_> = (0..=200)
                .filter_map(|i| pixel(&(a + (b - a) * (i as f64 / 200.0))))
                .collect();
            (pixels.len() >= 2).then(|| Line {
                a,
                b,
                pixels: (0..4).map(|k| pixels[k * (pixels.len() - 1) / 3]).collect(),
            })
        })
        .collect();
    assert_eq!(lines.len(), segments.len(), "every line visible");
    let circle = |c: Vector2<f64>, r: f64| Circle {
        centre: c,
        radius: r,
        pixels: (0..12)
            .filter_map(|k| {
                let s = k as f64 * std::f64::consts::TAU / 12.0;
                pixel(&v3(c.x + r * s.cos(), c.y + r * s.sin(), 0.0))
            })
            .collect(),
    };
    let points = vec![Vector2::new(41.5, 0.0)];
    let image = points
        .iter()
        .map(|p| pixel(&v3(p.x, p.y, 0.0)).unwrap())
        .collect();
    let off_plane = vec![v3(52.5, -3.66, -2.44), v3(52.5, 3.66, -2.44)];
    let off_plane_image = off_plane.iter().map(|x| pixel(x).unwrap()).collect();
    let el = Elements {
        lines,
        circles: vec![circle(Vector2::new(0.0, 0.0), 9.15)],
        off_plane,
        off_plane_image,
    };
    (points, image, el)
}

fn opts() -> RobustOptions {
    RobustOptions {
        seed: 7,
        estimate: EstimateOptions {
            alpha: AlphaModel::default_for(false),
            distortion: DistortionModel::None,
            ..EstimateOptions::default()
        }
        .with_image_size(Some(SIZE)),
        ..RobustOptions::default()
    }
}

#[test]
fn mislabelled_lines_and_a_wrong_circle_are_outliers_and_the_camera_is_that_of_the_clean_ones() {
    let (points, image, clean) = field();
    // Only the centre circle's right part is visible from here: an arc.
    assert!(clean.circles[0].pixels.len() >= 3);
    let mut bad = clean.clone();
    // Line 3 (the penalty area's front) labelled as line 6 (the goal area's front), line 4
    // given the segment of line 5 (the other side of the penalty area), and the centre
    // circle's pixels labelled as a circle about the penalty mark.
    bad.lines[3].a = clean.lines[6].a;
    bad.lines[3].b = clean.lines[6].b;
    bad.lines[4].a = clean.lines[5].a;
    bad.lines[4].b = clean.lines[5].b;
    bad.circles[0].centre = Vector2::new(41.5, 0.0);
    let o = opts();
    let field = ObjectPoints::Field {
        points: &points,
        elements: &bad,
    };
    let r = estimate_robust(field, &image, PP, None, &o, &Never).unwrap();
    let expected: Vec<bool> = (0..bad.lines.len()).map(|i| i != 3 && i != 4).collect();
    assert_eq!(r.inlier_lines, expected);
    assert_eq!(r.inlier_circles, vec![false]);
    assert_eq!(r.inlier_off_plane, vec![true, true]);
    assert_eq!(r.inliers, vec![true]);
    assert_eq!(r.n_inliers, 1 + bad.lines.len() - 2 + 2);
    // The camera: estimate on the clean elements, in the same order.
    let kept = Elements {
        lines: bad
            .lines
            .iter()
            .enumerate()
            .filter(|(i, _)| expected[*i])
            .map(|(_, l)| l.clone())
            .collect(),
        circles: Vec::new(),
        ..bad.clone()
    };
    let reference = estimate(
        ObjectPoints::Field {
            points: &points,
            elements: &kept,
        },
        &image,
        PP,
        &o.estimate,
        &Never,
    )
    .unwrap();
    assert_eq!(r.estimate.intrinsics, reference.intrinsics);
    assert_eq!(r.estimate.rotation, reference.rotation);
    assert_eq!(r.estimate.translation, reference.translation);
    let (k, rot, t) = truth();
    assert!((r.estimate.intrinsics.f / k.f - 1.0).abs() < 1e-8);
    assert!((r.estimate.rotation - rot).norm() < 1e-8);
    assert!((r.estimate.translation - t).norm() < 1e-8 * t.norm());
    // The same seed, the same bits.
    let again = estimate_robust(field, &image, PP, None, &o, &Never).unwrap();
    assert_eq!(again, r);
    // Clean input: everything an inlier.
    let all = estimate_robust(
        ObjectPoints::Field {
            points: &points,
            elements: &clean,
        },
        &image,
        PP,
        None,
        &o,
        &Never,
    )
    .unwrap();
    assert!(all.inlier_lines.iter().all(|&b| b) && all.inlier_circles == vec![true]);
    assert_eq!(all.n_inliers, 1 + clean.lines.len() + 1 + 2);
}

#[test]
fn a_field_robust_estimate_is_interruptible() {
    let (points, image, el) = field();
    let stop = || true;
    let field = ObjectPoints::Field {
        points: &points,
        elements: &el,
    };
    let got = estimate_robust(field, &image, PP, None, &opts(), &stop);
    assert!(matches!(got, Err(Error::Interrupted)), "{got:?}");
}

#[test]
fn too_few_or_bad_elements_are_typed_errors_naming_them() {
    let (points, image, el) = field();
    let o = opts();
    let run = |p: &[Vector2<f64>], q: &[Vector2<f64>], e: &Elements, scores: Option<&[f64]>| {
        let field = ObjectPoints::Field {
            points: p,
            elements: e,
        };
        estimate_robust(field, q, PP, scores, &o, &Never).unwrap_err()
    };
    // Two plane lines and a circle: nothing to sample a homography from.
    let few = Elements {
        lines: el.lines[..2].to_vec(),
        circles: el.circles.clone(),
        ..Elements::default()
    };
    let e = run(&[], &[], &few, None);
    assert!(
        matches!(
            e,
            Error::TooFewElements {
                points: 0,
                lines: 2,
                needed: 4
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("add 2 more"), "{e}");
    let e = run(&points, &image, &el, Some(&[1.0]));
    assert!(e.to_string().starts_with("scores"), "{e}");
    let mut short = el.clone();
    short.lines[2].pixels.truncate(1);
    let e = run(&points, &image, &short, None);
    assert_eq!(e.to_string(), "lines[2]: needs at least 2 pixels; got 1");
    let mut nan = el.clone();
    nan.circles[0].pixels[1].x = f64::NAN;
    let e = run(&points, &image, &nan, None);
    assert_eq!(e.to_string(), "circles[0]: pixel 1 is NaN");
    let e = run(&points, &image[..0], &el, None);
    assert!(matches!(e, Error::LengthMismatch { .. }), "{e:?}");
}
