use super::*;
use crate::homography::apply;

fn truth() -> Matrix3<f64> {
    let h = Matrix3::new(800.0, 40.0, 300.0, -20.0, 700.0, 250.0, 0.05, -0.02, 1.0);
    h / h.norm()
}

fn same_up_to_sign(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm().min((a + b).norm())
}

/// `count` pixels along the image of the plane line through `a` and `b` (beyond the ends too).
fn pixels_of(
    h: &Matrix3<f64>,
    a: Vector2<f64>,
    b: Vector2<f64>,
    count: usize,
) -> Vec<Vector2<f64>> {
    (0..count)
        .map(|k| {
            apply(
                h,
                &(a + (b - a) * (-0.3 + 1.6 * k as f64 / (count - 1) as f64)),
            )
            .unwrap()
        })
        .collect()
}

type Segment = (Vector2<f64>, Vector2<f64>, Vec<Vector2<f64>>);

fn as_matches(ls: &[Segment]) -> Vec<LineMatch<'_>> {
    ls.iter()
        .map(|(a, b, p)| LineMatch {
            a: *a,
            b: *b,
            pixels: p,
        })
        .collect()
}

fn v(x: f64, y: f64) -> Vector2<f64> {
    Vector2::new(x, y)
}

#[test]
fn lines_alone_and_mixed_with_points_give_the_exact_homography() {
    let h = truth();
    let segments = [
        (v(0.0, 0.0), v(1.0, 0.1)),
        (v(1.0, 0.1), v(0.9, 1.2)),
        (v(0.9, 1.2), v(-0.2, 0.8)),
        (v(-0.2, 0.8), v(0.0, 0.0)),
        (v(0.5, -0.3), v(0.2, 1.5)),
    ];
    let pixels: Vec<_> = segments
        .iter()
        .enumerate()
        .map(|(k, &(a, b))| pixels_of(&h, a, b, 2 + k))
        .collect();
    let lines: Vec<_> = segments
        .iter()
        .zip(&pixels)
        .map(|(&(a, b), p)| LineMatch { a, b, pixels: p })
        .collect();
    let origin = v(320.0, 240.0);
    let shift = Matrix3::new(1.0, 0.0, -origin.x, 0.0, 1.0, -origin.y, 0.0, 0.0, 1.0);
    let want = (shift * h).normalize();
    for n in 4..=5 {
        let fit = homography_points_lines_about(&[], &[], &lines[..n], &origin).unwrap();
        assert!(same_up_to_sign(&fit.h, &want) < 1e-12, "{n} lines");
        assert!(fit.residual_ratio < 1e-12 && fit.uniqueness_ratio > 1e-4);
    }
    // Three points and a line; one point and three lines.
    let object = [v(0.3, 0.4), v(1.1, 0.9), v(-0.4, 1.3)];
    let image: Vec<_> = object.iter().map(|p| apply(&h, p).unwrap()).collect();
    let fit = homography_points_lines_about(&object, &image, &lines[..1], &origin).unwrap();
    assert!(same_up_to_sign(&fit.h, &want) < 1e-12);
    // Two points and two lines never fix H: the homologies with the line through the points
    // as axis and the lines' meeting point as centre keep all four.
    let e = homography_points_lines_about(&object[..2], &image[..2], &lines[..2], &origin);
    assert!(
        matches!(
            e,
            Err(Error::Degenerate(
                Degeneracy::ElementsNotInGeneralPosition {
                    points: 2,
                    lines: 2
                }
            ))
        ),
        "{e:?}"
    );
    let fit =
        homography_points_lines_about(&object[..1], &image[..1], &lines[1..4], &origin).unwrap();
    assert!(same_up_to_sign(&fit.h, &want) < 1e-12);
}

#[test]
fn too_few_or_special_elements_are_typed_errors_that_say_what_is_missing() {
    let h = truth();
    let line = |a: Vector2<f64>, b: Vector2<f64>| (a, b, pixels_of(&h, a, b, 3));
    let o = Vector2::zeros();
    // Three lines: too few.
    let three = [
        line(v(0.0, 0.0), v(1.0, 0.0)),
        line(v(1.0, 0.0), v(1.0, 1.0)),
        line(v(0.0, 1.0), v(0.0, 0.0)),
    ];
    let e = homography_points_lines_about(&[], &[], &as_matches(&three), &o).unwrap_err();
    assert_eq!(
        e,
        Error::TooFewElements {
            points: 0,
            lines: 3,
            needed: 4
        }
    );
    let text = e.to_string();
    assert!(
        text.contains("3 line(s)") && text.contains("add 1 more"),
        "{text}"
    );
    // Four lines through one point, four parallel lines.
    let star: Vec<_> = (0..4)
        .map(|k| {
            let a = k as f64 * 0.7;
            line(v(0.5, 0.5), v(0.5 + a.cos(), 0.5 + a.sin()))
        })
        .collect();
    let parallel: Vec<_> = (0..4)
        .map(|k| line(v(0.0, k as f64 * 0.3), v(1.0, 0.1 + k as f64 * 0.3)))
        .collect();
    for ls in [star, parallel] {
        let e = homography_points_lines_about(&[], &[], &as_matches(&ls), &o).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Degenerate(Degeneracy::ElementsNotInGeneralPosition {
                    points: 0,
                    lines: 4
                })
            ),
            "{e:?}"
        );
    }
    // Three points on a line and that line.
    let object = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0)];
    let image: Vec<_> = object.iter().map(|p| apply(&h, p).unwrap()).collect();
    let on = [line(v(0.0, 0.0), v(1.0, 0.0))];
    let e = homography_points_lines_about(&object, &image, &as_matches(&on), &o).unwrap_err();
    assert!(matches!(e, Error::Degenerate(_)), "{e:?}");
    // A zero-length segment, coinciding pixels: the element is named.
    let mut bad = as_matches(&three);
    let same = [v(3.0, 4.0), v(3.0, 4.0)];
    bad.push(LineMatch {
        a: v(0.2, 0.3),
        b: v(0.2, 0.3),
        pixels: &same,
    });
    let e = homography_points_lines_about(&[], &[], &bad, &o).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("lines[3]: its segment has zero length"),
        "{e}"
    );
    bad[3].b = v(0.9, 0.3);
    let e = homography_points_lines_about(&[], &[], &bad, &o).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("lines[3]: its 2 pixel(s) coincide"),
        "{e}"
    );
}

#[test]
fn the_fitted_line_is_the_total_least_squares_line() {
    let pts = [v(0.0, 1.0), v(1.0, 3.0), v(2.0, 5.0), v(3.0, 7.0)];
    let l = fit_line(&pts).unwrap();
    for p in pts {
        assert!((l.x * p.x + l.y * p.y + l.z).abs() < 1e-12);
    }
    assert!((l.x.hypot(l.y) - 1.0).abs() < 1e-15);
    assert!(fit_line(&[v(1.0, 1.0), v(1.0, 1.0)]).is_none());
}
