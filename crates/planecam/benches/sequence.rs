//! Criterion benchmark of `calibrate_sequence` on a simulated 250-frame shot (1 px noise, the
//! lines and centre circle of a pitch; `planecam::sim_shots`), and of its parts: the frames'
//! linear starts are inside it (`cargo bench -p planecam --bench sequence`).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use planecam::interrupt::Never;
use planecam::sim_shots::{shot, SHOT_IMAGE_SIZE};
use planecam::{calibrate_sequence, ObjectPoints, SequenceOptions, View};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let s = shot(250, Vector3::new(2.0, 80.0, -17.0), 1.0, 11);
    let views: Vec<View<'_>> = s
        .elements
        .iter()
        .map(|el| View {
            object: ObjectPoints::Field {
                points: &[],
                elements: el,
            },
            image: &[],
        })
        .collect();
    let opts = SequenceOptions::default();
    let mut group = c.benchmark_group("sequence");
    group.sample_size(10);
    group.bench_function("calibrate_sequence: 250 frames", |b| {
        b.iter(|| {
            black_box(
                calibrate_sequence(&views, SHOT_IMAGE_SIZE, &opts, &mut |_, _| {}, &Never).unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
