//! Criterion benchmark of `estimate` on a sports-field frame: 10 lines of 4 pixels and one
//! circle of 8 pixels, 0.5 px noise, square pixels under the prior with the image size alone
//! (`cargo bench -p planecam --bench field`).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector2, Vector3};
use planecam::interrupt::Never;
use planecam::sim::Rng;
use planecam::{
    estimate, AlphaModel, Circle, DistortionModel, Elements, EstimateOptions, Intrinsics, Line,
    ObjectPoints,
};
use std::hint::black_box;

fn frame(seed: u64) -> Elements {
    let k = Intrinsics {
        f: 1500.0,
        alpha: 1.0,
        cx: 959.5,
        cy: 539.5,
    };
    let centre = Vector3::new(-5.0, -55.0, 18.0);
    let z = (Vector3::new(5.0, 0.0, 0.0) - centre).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let r = Matrix3::from_rows(&[x.transpose(), z.cross(&x).transpose(), z.transpose()]);
    let t = -(r * centre);
    let mut rng = Rng::new(seed);
    let mut pixel = |p: Vector3<f64>| {
        k.project(&(r * p + t)).unwrap() + Vector2::new(rng.normal(), rng.normal()) * 0.5
    };
    let lines = (0..10)
        .map(|i| {
            let angle = i as f64 * 0.31;
            let a = Vector3::new(-12.0 + 2.5 * i as f64, -8.0 + (i % 3) as f64 * 4.0, 0.0);
            let b = a + Vector3::new(angle.cos(), angle.sin(), 0.0) * 10.0;
            let pixels = (0..4)
                .map(|j| pixel(a + (b - a) * (j as f64 / 3.0)))
                .collect();
            Line { a, b, pixels }
        })
        .collect();
    let circle = Circle {
        centre: Vector2::zeros(),
        radius: 9.15,
        pixels: (0..8)
            .map(|j| {
                let s = j as f64 * std::f64::consts::TAU / 8.0;
                pixel(Vector3::new(9.15 * s.cos(), 9.15 * s.sin(), 0.0))
            })
            .collect(),
    };
    Elements {
        lines,
        circles: vec![circle],
        ..Elements::default()
    }
}

fn bench(c: &mut Criterion) {
    let frames: Vec<Elements> = (0..16).map(frame).collect();
    let opts = EstimateOptions {
        alpha: AlphaModel::default_for(false),
        distortion: DistortionModel::Auto,
        ..EstimateOptions::default()
    }
    .with_image_size(Some((1920.0, 1080.0)));
    let pp = Vector2::new(959.5, 539.5);
    let mut i = 0;
    c.bench_function("estimate field: 10 lines x 4 px + 1 circle x 8 px", |b| {
        b.iter(|| {
            i = (i + 1) % frames.len();
            let obs = ObjectPoints::Field {
                points: &[],
                elements: &frames[i],
            };
            black_box(estimate(obs, &[], pp, &opts, &Never).unwrap())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
