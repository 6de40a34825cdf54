//! Many independent frames through [`crate::estimate`]: [`estimate_batch`], one result or
//! typed error per frame, never one error for the whole batch because of one frame.
//!
//! Each frame is solved by the same call as a single [`crate::estimate`] (the same
//! observations, principal point and options), so a frame's result equals the single call's
//! bit for bit; only the scheduling differs. The frames run on `threads` threads of a rayon
//! pool (feature `parallel`): rayon's global pool (all cores) for `threads == 0`, the calling
//! thread alone for 1, a kept pool of that many threads otherwise ([`crate::parallel`]). The
//! interrupt is asked on the calling thread between rounds of frames (as
//! [`super::solve_batch`] does between rounds of chunks), so it need not be `Sync`.

use nalgebra::{Vector2, Vector3};

use crate::error::{Arg, Error, Result};
use crate::estimate::{estimate, Estimate, EstimateOptions};
use crate::interrupt::{Interrupt, Never, Throttle};
use crate::observations::{Elements, ObjectPoints};
use crate::parallel::Workers;
use crate::robust::{estimate_robust, RobustEstimate, RobustOptions};

/// The object points of one frame, owned: plane coordinates or coplanar 3-D points (as
/// [`ObjectPoints::Plane`] and [`ObjectPoints::Space`]).
#[derive(Debug, Clone, PartialEq)]
pub enum FramePoints {
    Plane(Vec<Vector2<f64>>),
    Space(Vec<Vector3<f64>>),
}

/// One frame of a batch, owned: its object points with their pixels, and its lines, circles
/// and points off the plane (empty when there are none).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub points: FramePoints,
    /// One pixel per object point.
    pub image: Vec<Vector2<f64>>,
    pub elements: Elements,
}

impl Frame {
    /// The frame as the single estimators take it: [`ObjectPoints::Field`] when it has
    /// elements (its points must then be plane coordinates), else its points alone.
    pub fn observations(&self) -> ObjectPoints<'_> {
        match &self.points {
            FramePoints::Plane(points) if !self.elements.is_empty() => ObjectPoints::Field {
                points,
                elements: &self.elements,
            },
            FramePoints::Plane(points) => ObjectPoints::Plane(points),
            FramePoints::Space(points) => ObjectPoints::Space(points),
        }
    }
}

/// Frames per thread in the first round of parallel work of [`estimate_batch`]; the next
/// rounds are sized to take about [`ROUND_TIME`] each, from the time the last one took. The
/// interrupt is asked between rounds, and the threads wait for a round's slowest frame at its
/// end: the longer the round, the smaller that wait beside it (a frame of ten lines takes 0.1
/// to 0.5 ms, one of keypoints 0.05 to 0.1 ms: rounds of 128 frames per thread waited about
/// 4 % of a keypoint batch).
pub const FRAMES_PER_ROUND_PER_THREAD: usize = 128;

/// The same for [`estimate_robust_batch`], whose frames take milliseconds (seconds with long
/// sampling): a short first round, so that Ctrl-C is heard soon.
pub const ROBUST_FRAMES_PER_ROUND_PER_THREAD: usize = 4;

/// How long a round of [`map_frames`] should take (after the first): Ctrl-C is heard within
/// about this time (and the frame in hand).
pub const ROUND_TIME: std::time::Duration = std::time::Duration::from_millis(100);

/// The next round's size from the last one's (`size` items in `took`): about [`ROUND_TIME`]
/// long, at most 4 times the last, at least one item per thread.
fn next_round(size: usize, took: std::time::Duration, width: usize) -> usize {
    let scale = ROUND_TIME.as_secs_f64() / took.as_secs_f64().max(1e-9);
    ((size as f64 * scale.min(4.0)) as usize).max(width)
}

pub use crate::parallel::MAX_THREADS;

/// `solve` on every item, each outcome kept apart: on `threads` threads (0: rayon's global
/// pool, 1: the calling thread), in rounds between which `interrupt` is asked (on the calling
/// thread): the first of `per_thread` items per thread, the next ones of about
/// [`ROUND_TIME`] each. Returns [`Error::Interrupted`] when it says stop, and an error for a
/// `threads` above [`MAX_THREADS`] or a pool that cannot be built; the items' errors stay in
/// their rows.
pub fn map_frames<F, T, S>(
    items: &[F],
    (threads, per_thread): (usize, usize),
    interrupt: &dyn Interrupt,
    solve: S,
) -> Result<Vec<Result<T>>>
where
    F: Sync,
    T: Send,
    S: Fn(&F) -> Result<T> + Sync,
{
    let workers = Workers::new(threads)?;
    let mut throttle = Throttle::new(interrupt);
    let width = workers.width();
    let mut out = Vec::with_capacity(items.len());
    if width == 1 {
        // One thread: no round to wait for; the interrupt asked between items (throttled).
        for item in items {
            throttle.check()?;
            out.push(solve(item));
        }
        return Ok(out);
    }
    let mut size = per_thread.max(1) * width;
    let mut rest = items;
    while !rest.is_empty() {
        throttle.check()?;
        let (these, after) = rest.split_at(size.min(rest.len()));
        let started = std::time::Instant::now();
        workers.extend(&mut out, these.len(), |k| solve(&these[k]));
        size = next_round(these.len(), started.elapsed(), width);
        rest = after;
    }
    Ok(out)
}

/// Checks what is shared by every frame of a batch, once: at least one frame, the principal
/// point and the options (a problem there would fail every frame alike).
fn check_shared(count: usize, pp: &Vector2<f64>, opts: &EstimateOptions) -> Result<()> {
    if count == 0 {
        return Err(Error::InvalidValue {
            arg: Arg::Frames,
            problem: "is empty: pass a list of at least one frame (a dict of what estimate takes)"
                .into(),
        });
    }
    crate::camera::check_principal_point(pp)?;
    opts.solve.check()?;
    opts.check()
}

/// [`crate::estimate`] on every frame with the same principal point and options: one result
/// or error per frame, in order, each equal to the single call's. Errors as a whole only for
/// what every frame shares (no frame, a non-finite principal point, invalid options or
/// `threads`) and for [`Error::Interrupted`]; see [`map_frames`] for `threads` and
/// `interrupt`.
pub fn estimate_batch(
    frames: &[Frame],
    pp: Vector2<f64>,
    opts: &EstimateOptions,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<Result<Estimate>>> {
    check_shared(frames.len(), &pp, opts)?;
    // Each frame runs without an interrupt of its own: it is asked between rounds.
    map_frames(
        frames,
        (threads, FRAMES_PER_ROUND_PER_THREAD),
        interrupt,
        |frame| estimate(frame.observations(), &frame.image, pp, opts, &Never),
    )
}

/// [`crate::estimate_robust`] on every frame (without scores) with the same principal point
/// and options, as [`estimate_batch`] does for [`crate::estimate`]: one result or error per
/// frame, each equal to the single call's. The robust options (threshold, confidence, ...)
/// are shared too, so invalid ones fail the batch as a whole.
pub fn estimate_robust_batch(
    frames: &[Frame],
    pp: Vector2<f64>,
    opts: &RobustOptions,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<Result<RobustEstimate>>> {
    check_shared(frames.len(), &pp, &opts.estimate)?;
    opts.check(0, None)?;
    let rounds = (threads, ROBUST_FRAMES_PER_ROUND_PER_THREAD);
    map_frames(frames, rounds, interrupt, |frame| {
        estimate_robust(frame.observations(), &frame.image, pp, None, opts, &Never)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::error::ErrorKind;
    use crate::rotation::rvec_to_rotation;

    fn frame(tilt: f64) -> Frame {
        let cam = Intrinsics {
            f: 800.0,
            alpha: 1.0,
            cx: 319.5,
            cy: 239.5,
        };
        let r = rvec_to_rotation(&Vector3::new(tilt, -0.2, 0.05));
        let t = Vector3::new(-0.4, -0.3, 4.0);
        let object: Vec<Vector2<f64>> = (0..12)
            .map(|i| Vector2::new((i % 4) as f64 * 0.3, (i / 4) as f64 * 0.3 + 0.01 * i as f64))
            .collect();
        let image = object
            .iter()
            .map(|p| cam.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap())
            .collect();
        Frame {
            points: FramePoints::Plane(object),
            image,
            elements: Elements::default(),
        }
    }

    #[test]
    fn rounds_are_sized_to_take_the_round_time() {
        let ms = std::time::Duration::from_millis;
        // 200 frames in the round time: the same again.
        assert_eq!(next_round(200, ROUND_TIME, 2), 200);
        // Fast frames: grow, at most 4 times per round.
        assert_eq!(next_round(256, ROUND_TIME / 2, 2), 512);
        assert_eq!(next_round(256, ms(1), 2), 1024);
        assert_eq!(next_round(256, std::time::Duration::ZERO, 2), 1024);
        // Slow frames (8 in 2 s): one per thread.
        assert_eq!(next_round(8, ms(2000), 2), 2);
        assert_eq!(next_round(8, ms(2000), 3), 3);
    }

    #[test]
    fn every_frame_equals_the_single_call_on_any_number_of_threads() {
        let mut frames: Vec<Frame> = (0..40).map(|i| frame(0.3 + 0.01 * i as f64)).collect();
        frames[7].image[3].x = f64::NAN;
        frames[11].image.truncate(3);
        frames[11].points = FramePoints::Plane(vec![Vector2::zeros(); 3]);
        let pp = Vector2::new(319.5, 239.5);
        let opts = EstimateOptions::default();
        for threads in [0, 1, 2, 3] {
            let out = estimate_batch(&frames, pp, &opts, threads, &Never).unwrap();
            assert_eq!(out.len(), frames.len());
            for (i, (f, r)) in frames.iter().zip(&out).enumerate() {
                let single = estimate(f.observations(), &f.image, pp, &opts, &Never);
                assert_eq!(&single, r, "frame {i} on {threads} threads");
            }
            assert_eq!(out[7].as_ref().unwrap_err().kind(), ErrorKind::InvalidInput);
            assert_eq!(
                out[11].as_ref().unwrap_err().kind(),
                ErrorKind::InvalidInput
            );
            assert!(out[0].is_ok());
        }
    }

    #[test]
    fn robust_frames_equal_the_single_robust_call() {
        let mut frames: Vec<Frame> = (0..12).map(|i| frame(0.3 + 0.02 * i as f64)).collect();
        for (i, f) in frames.iter_mut().enumerate() {
            f.image[i % 12].x += 40.0; // one outlier per frame
        }
        frames[5].image.truncate(2);
        let pp = Vector2::new(319.5, 239.5);
        let opts = RobustOptions::default();
        let out = estimate_robust_batch(&frames, pp, &opts, 2, &Never).unwrap();
        for (i, (f, r)) in frames.iter().zip(&out).enumerate() {
            let single = estimate_robust(f.observations(), &f.image, pp, None, &opts, &Never);
            assert_eq!(&single, r, "frame {i}");
        }
        assert!(out[5].is_err());
        let r = out[0].as_ref().unwrap();
        assert!(!r.inliers[0] && r.n_inliers == 11);
    }

    #[test]
    fn shared_problems_fail_the_batch_and_an_interrupt_stops_it() {
        let pp = Vector2::new(319.5, 239.5);
        let opts = EstimateOptions::default();
        let err = estimate_batch(&[], pp, &opts, 0, &Never).unwrap_err();
        assert!(err.to_string().starts_with("frames is empty"), "{err}");
        let frames = vec![frame(0.4); 3];
        let nan = Vector2::new(f64::NAN, 0.0);
        assert_eq!(
            estimate_batch(&frames, nan, &opts, 0, &Never)
                .unwrap_err()
                .kind(),
            ErrorKind::InvalidInput
        );
        let bad = RobustOptions {
            threshold: -1.0,
            ..RobustOptions::default()
        };
        let err = estimate_robust_batch(&frames, pp, &bad, 0, &Never).unwrap_err();
        assert!(err.to_string().starts_with("threshold"), "{err}");
        let err = estimate_batch(&frames, pp, &opts, MAX_THREADS + 1, &Never).unwrap_err();
        assert!(err.to_string().contains("threads"), "{err}");
        let stop = || true;
        for threads in [1, 2] {
            assert_eq!(
                estimate_batch(&frames, pp, &opts, threads, &stop),
                Err(Error::Interrupted)
            );
        }
    }
}
