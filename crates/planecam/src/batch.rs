//! Many independent problems at once: one status code per problem instead of one error, results
//! written into caller-provided arrays (so a front end can hand in its own buffers), and all
//! cores used for large batches (feature `parallel`, on by default).
//!
//! Every problem is solved by [`crate::solve::solve_p4p`], the same code as
//! a single call, so a batch row equals the single solve of that row bit for bit.
//!
//! [`frames`]: the same for [`crate::estimate`] and [`crate::estimate_robust`] over frames of
//! any kind (points, lines, circles, points off the plane): [`estimate_batch`] and
//! [`estimate_robust_batch`], one result or error per frame.

pub mod frames;

pub use frames::{
    estimate_batch, estimate_robust_batch, map_frames, Frame, FramePoints, MAX_THREADS,
};

use nalgebra::{Vector2, Vector3};

use crate::error::{Arg, Error, ErrorKind, Result};
use crate::interrupt::{Interrupt, Never, Throttle};
use crate::solve::{solve_p4p, Solution, SolveOptions};

/// Problems per chunk of work: large enough that the scratch buffers and the scheduling are
/// amortized, small enough to balance the load between threads.
const CHUNK: usize = 1024;

/// Points per chunk at most: problems with many points come in smaller chunks, so that a chunk
/// takes milliseconds whatever N (a 4-point problem takes 0.2 us, a 1000-point one 0.4 ms),
/// and an interrupt is answered soon.
const CHUNK_POINTS: usize = 1 << 16;

/// Problems per chunk for problems of `points` points.
fn chunk_len(points: usize) -> usize {
    (CHUNK_POINTS / points.max(4)).clamp(1, CHUNK)
}

/// Batches smaller than this are solved on the calling thread: below it, waking the thread
/// pool costs more than it saves (a 4-point solve takes about 0.2 us).
pub const PARALLEL_MIN_PROBLEMS: usize = 4096;

/// The outcome of one problem of a batch; the values are those of `planecam.Status` in Python.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(i8)]
pub enum Status {
    Ok = 0,
    /// See [`ErrorKind::InvalidInput`].
    InvalidInput = 1,
    /// See [`ErrorKind::Degenerate`].
    Degenerate = 2,
    /// See [`ErrorKind::NoRealSolution`].
    NoRealSolution = 3,
}

impl Status {
    /// The status as the Python columns spell it (`estimate_batch`'s `status`).
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::InvalidInput => "invalid_input",
            Status::Degenerate => "degenerate",
            Status::NoRealSolution => "no_real_solution",
        }
    }
}

impl From<ErrorKind> for Status {
    fn from(kind: ErrorKind) -> Self {
        match kind {
            ErrorKind::InvalidInput => Status::InvalidInput,
            ErrorKind::Degenerate => Status::Degenerate,
            ErrorKind::NoRealSolution => Status::NoRealSolution,
            // A single problem is solved without an interrupt, so no row is ever interrupted
            // (an interrupted batch returns the error as a whole).
            ErrorKind::Interrupted => Status::InvalidInput,
        }
    }
}

impl<T> From<&Result<T>> for Status {
    fn from(r: &Result<T>) -> Self {
        r.as_ref().map_or_else(|e| e.kind().into(), |_| Status::Ok)
    }
}

/// An input that is either one array shared by all problems or one array per problem, stored
/// row after row (C order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PerProblem<'a> {
    Shared(&'a [f64]),
    Each(&'a [f64]),
}

impl<'a> PerProblem<'a> {
    fn row(&self, i: usize, len: usize) -> &'a [f64] {
        match *self {
            PerProblem::Shared(s) => s,
            PerProblem::Each(s) => &s[i * len..(i + 1) * len],
        }
    }

    fn check(&self, arg: Arg, problems: usize, len: usize) -> Result<()> {
        let (got, want) = match *self {
            PerProblem::Shared(s) => (s.len(), len),
            PerProblem::Each(s) => (s.len(), problems * len),
        };
        if got == want {
            Ok(())
        } else {
            Err(Error::InvalidValue {
                arg,
                problem: format!("has {got} numbers; expected {want}"),
            })
        }
    }
}

/// A batch of problems with the same number of points each, as flat float64 arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problems<'a> {
    /// Number of problems B.
    pub count: usize,
    /// Points per problem N.
    pub points: usize,
    /// Object points: N x `object_dim` numbers, shared or per problem.
    pub object: PerProblem<'a>,
    /// 2 (plane coordinates) or 3 (coplanar points), as [`solve_p4p`] takes them.
    pub object_dim: usize,
    /// Image points: B x N x 2 numbers.
    pub image: &'a [f64],
    /// Principal points: 2 numbers, shared or per problem.
    pub principal_point: PerProblem<'a>,
}

/// Where [`solve_batch`] writes: f, alpha (B), R (B x 3 x 3, row-major), t (B x 3) and the
/// status (B). Failed problems get NaN in every number.
#[derive(Debug)]
pub struct Outputs<'a> {
    pub f: &'a mut [f64],
    pub alpha: &'a mut [f64],
    pub rotation: &'a mut [f64],
    pub translation: &'a mut [f64],
    /// RMS reprojection error of each problem, pixels.
    pub reprojection_error: &'a mut [f64],
    /// The conditioning kappa of eq. (11) of each problem.
    pub conditioning: &'a mut [f64],
    pub status: &'a mut [i8],
}

/// Scratch point buffers, reused across the problems of a chunk (no allocation per solve).
#[derive(Default)]
struct Scratch {
    plane: Vec<Vector2<f64>>,
    space: Vec<Vector3<f64>>,
    image: Vec<Vector2<f64>>,
}

impl<'a> Problems<'a> {
    /// Checks that the arrays have the lengths the counts imply.
    pub fn check(&self) -> Result<()> {
        if !(self.object_dim == 2 || self.object_dim == 3) {
            return Err(Error::InvalidValue {
                arg: Arg::ObjectPoints,
                problem: format!("must have 2 or 3 coordinates; got {}", self.object_dim),
            });
        }
        self.object
            .check(Arg::ObjectPoints, self.count, self.points * self.object_dim)?;
        PerProblem::Each(self.image).check(Arg::ImagePoints, self.count, self.points * 2)?;
        self.principal_point
            .check(Arg::PrincipalPoint, self.count, 2)
    }

    /// Solves problem `i` exactly as a single call would.
    ///
    /// Panics if `i >= self.count` or the arrays are shorter than [`Problems::check`] requires.
    pub fn solve(&self, i: usize, opts: &SolveOptions) -> Result<Solution> {
        self.solve_with(i, opts, &mut Scratch::default())
    }

    fn solve_with(&self, i: usize, opts: &SolveOptions, scratch: &mut Scratch) -> Result<Solution> {
        let n = self.points;
        let pp = self.principal_point.row(i, 2);
        let pp = Vector2::new(pp[0], pp[1]);
        scratch.image.clear();
        scratch.image.extend(
            self.image[i * n * 2..(i + 1) * n * 2]
                .chunks_exact(2)
                .map(|q| Vector2::new(q[0], q[1])),
        );
        let object = self.object.row(i, n * self.object_dim);
        if self.object_dim == 2 {
            scratch.plane.clear();
            scratch
                .plane
                .extend(object.chunks_exact(2).map(|p| Vector2::new(p[0], p[1])));
            solve_p4p(&scratch.plane, &scratch.image, pp, opts, &Never)
        } else {
            scratch.space.clear();
            scratch.space.extend(
                object
                    .chunks_exact(3)
                    .map(|p| Vector3::new(p[0], p[1], p[2])),
            );
            solve_p4p(&scratch.space, &scratch.image, pp, opts, &Never)
        }
    }
}

impl<'a> Outputs<'a> {
    fn check(&self, count: usize) -> Result<()> {
        let lengths = [
            (self.f.len(), count),
            (self.alpha.len(), count),
            (self.rotation.len(), 9 * count),
            (self.translation.len(), 3 * count),
            (self.reprojection_error.len(), count),
            (self.conditioning.len(), count),
            (self.status.len(), count),
        ];
        if lengths.iter().all(|(got, want)| got == want) {
            Ok(())
        } else {
            Err(Error::InvalidValue {
                arg: Arg::Options,
                problem: format!("output buffers do not match {count} problems"),
            })
        }
    }

    /// The buffers of problems `first..last` (lengths already checked).
    fn range(&mut self, first: usize, last: usize) -> Outputs<'_> {
        Outputs {
            f: &mut self.f[first..last],
            alpha: &mut self.alpha[first..last],
            rotation: &mut self.rotation[9 * first..9 * last],
            translation: &mut self.translation[3 * first..3 * last],
            reprojection_error: &mut self.reprojection_error[first..last],
            conditioning: &mut self.conditioning[first..last],
            status: &mut self.status[first..last],
        }
    }

    /// The buffers cut into consecutive pieces of `chunk` problems (lengths already checked).
    #[cfg(feature = "parallel")]
    fn into_chunks(self, chunk: usize) -> Vec<Outputs<'a>> {
        const CHECKED: &str = "output lengths were checked against the problem count";
        let mut alpha = self.alpha.chunks_mut(chunk);
        let mut rotation = self.rotation.chunks_mut(9 * chunk);
        let mut translation = self.translation.chunks_mut(3 * chunk);
        let mut reprojection_error = self.reprojection_error.chunks_mut(chunk);
        let mut conditioning = self.conditioning.chunks_mut(chunk);
        let mut status = self.status.chunks_mut(chunk);
        self.f
            .chunks_mut(chunk)
            .map(|f| Outputs {
                f,
                alpha: alpha.next().expect(CHECKED),
                rotation: rotation.next().expect(CHECKED),
                translation: translation.next().expect(CHECKED),
                reprojection_error: reprojection_error.next().expect(CHECKED),
                conditioning: conditioning.next().expect(CHECKED),
                status: status.next().expect(CHECKED),
            })
            .collect()
    }

    /// Solves the problems `first..first + self.f.len()` into these (chunk-sized) buffers.
    fn fill(&mut self, problems: &Problems<'_>, first: usize, opts: &SolveOptions) {
        let mut scratch = Scratch::default();
        for k in 0..self.f.len() {
            let result = problems.solve_with(first + k, opts, &mut scratch);
            self.status[k] = Status::from(&result) as i8;
            let r = &mut self.rotation[9 * k..9 * k + 9];
            let t = &mut self.translation[3 * k..3 * k + 3];
            match result {
                Ok(s) => {
                    self.f[k] = s.intrinsics.f;
                    self.alpha[k] = s.intrinsics.alpha;
                    // nalgebra is column-major; the output is row-major.
                    r.copy_from_slice(s.rotation.transpose().as_slice());
                    t.copy_from_slice(s.translation.as_slice());
                    self.reprojection_error[k] = s.reprojection_rms;
                    self.conditioning[k] = s.conditioning;
                }
                Err(_) => {
                    self.f[k] = f64::NAN;
                    self.alpha[k] = f64::NAN;
                    self.reprojection_error[k] = f64::NAN;
                    self.conditioning[k] = f64::NAN;
                    r.fill(f64::NAN);
                    t.fill(f64::NAN);
                }
            }
        }
    }
}

/// Chunks solved between two questions to the interrupt, per thread of the pool.
#[cfg(feature = "parallel")]
const CHUNKS_PER_ROUND_PER_THREAD: usize = 4;

/// Solves every problem of the batch into `out`; one problem's failure only sets its status
/// (and NaN results). Returns an error only for invalid options or arrays that do not have the
/// lengths the counts imply. Uses all cores (rayon's global pool) from [`PARALLEL_MIN_PROBLEMS`] problems on, if
/// the `parallel` feature is on.
///
/// Stops with [`Error::Interrupted`] when `interrupt` says so (pass
/// [`crate::interrupt::Never`] when there is no way to stop): it is asked
/// on the calling thread between chunks of problems (up to 1024 problems, fewer when they have
/// many points; between rounds of chunks when
/// the pool works on them), at most once per [`crate::interrupt::CHECK_INTERVAL`]. The rows
/// not reached by then keep whatever `out` held.
pub fn solve_batch(
    problems: &Problems<'_>,
    opts: &SolveOptions,
    out: Outputs<'_>,
    interrupt: &dyn Interrupt,
) -> Result<()> {
    opts.check()?;
    problems.check()?;
    out.check(problems.count)?;
    let mut throttle = Throttle::new(interrupt);
    let chunk = chunk_len(problems.points);
    #[cfg(feature = "parallel")]
    if problems.count >= PARALLEL_MIN_PROBLEMS {
        use rayon::prelude::*;
        let round = CHUNKS_PER_ROUND_PER_THREAD * rayon::current_num_threads().max(1);
        let mut chunks: Vec<(usize, Outputs<'_>)> =
            out.into_chunks(chunk).into_iter().enumerate().collect();
        while !chunks.is_empty() {
            throttle.check()?;
            let rest = chunks.split_off(round.min(chunks.len()));
            chunks
                .into_par_iter()
                .for_each(|(c, mut part)| part.fill(problems, c * chunk, opts));
            chunks = rest;
        }
        return Ok(());
    }
    let mut out = out;
    let mut first = 0;
    while first < problems.count {
        throttle.check()?;
        let last = (first + chunk).min(problems.count);
        out.range(first, last).fill(problems, first, opts);
        first = last;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_codes_follow_the_error_kinds() {
        assert_eq!(Status::from(ErrorKind::InvalidInput) as i8, 1);
        assert_eq!(Status::from(ErrorKind::Degenerate) as i8, 2);
        assert_eq!(Status::from(ErrorKind::NoRealSolution) as i8, 3);
        assert_eq!(Status::from(&Ok::<(), Error>(())) as i8, 0);
    }

    #[test]
    fn wrong_lengths_are_refused() {
        let image = [0.0; 16];
        let problems = Problems {
            count: 2,
            points: 4,
            object: PerProblem::Shared(&[0.0; 8]),
            object_dim: 2,
            image: &image[..15],
            principal_point: PerProblem::Shared(&[0.0, 0.0]),
        };
        let err = problems.check().unwrap_err();
        assert_eq!(err.kind(), ErrorKind::InvalidInput);
        assert!(err.to_string().starts_with("image_points has 15 numbers"));
    }
}
