//! Criterion benchmark of `estimate_batch` on 1 and on 2 threads: 400 frames of a simulated
//! broadcast shot (`planecam::sim_shots`: the lines and centre circle of a pitch, 1 px noise),
//! the core alone, without Python's reading of the frames (`cargo bench -p planecam --bench
//! batch`). The ratio of the two times is the core's speed-up on 2 cores.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Vector2, Vector3};
use planecam::batch::{estimate_batch, Frame, FramePoints};
use planecam::interrupt::Never;
use planecam::sim_shots::{shot, SHOT_IMAGE_SIZE};
use planecam::EstimateOptions;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let s = shot(400, Vector3::new(2.0, 80.0, -17.0), 1.0, 11);
    let frames: Vec<Frame> = s
        .elements
        .iter()
        .map(|el| Frame {
            points: FramePoints::Plane(Vec::new()),
            image: Vec::new(),
            elements: el.clone(),
        })
        .collect();
    let opts = EstimateOptions::default().with_image_size(Some(SHOT_IMAGE_SIZE));
    let (w, h) = SHOT_IMAGE_SIZE;
    let pp = Vector2::new((w - 1.0) / 2.0, (h - 1.0) / 2.0);
    let mut group = c.benchmark_group("estimate_batch");
    group.sample_size(10);
    for threads in [1, 2] {
        group.bench_function(format!("400 frames, {threads} thread(s)"), |b| {
            b.iter(|| black_box(estimate_batch(&frames, pp, &opts, threads, &Never).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
