//! The threads a job runs its independent pieces on: the frames of a batch
//! ([`crate::batch`]), the frames' blocks of a sequence step ([`crate::sequence`]). With the
//! feature `parallel` a rayon pool: rayon's global pool (all cores) for `threads == 0`, the
//! calling thread alone for 1, a pool of that many threads otherwise (made once per number and
//! kept, as rayon keeps its global one); without it, the calling thread. The pieces' results
//! come back in their order, so a job's result does not depend on the number of threads.

use crate::error::{Error, Result};

/// The most threads a job may be asked for.
pub const MAX_THREADS: usize = 1024;

/// Where a job's pieces run (see the module docs).
pub struct Workers {
    #[cfg(feature = "parallel")]
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    threads: usize,
}

/// The pools made so far, one per number of threads, kept for the next job: a new pool
/// starts new threads, whose first allocations touch fresh memory (measured: a batch solved
/// in chunks on a new 2-thread pool per chunk ran 7 % slower than on rayon's global pool).
#[cfg(feature = "parallel")]
static POOLS: std::sync::Mutex<Vec<(usize, std::sync::Arc<rayon::ThreadPool>)>> =
    std::sync::Mutex::new(Vec::new());

/// The kept pool of `n` threads, made on first use.
#[cfg(feature = "parallel")]
fn pool_of(n: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    let mut pools = POOLS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, p)) = pools.iter().find(|(k, _)| *k == n) {
        return Ok(p.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Error::InvalidOption {
            option: "threads",
            problem: format!("could not start {n} threads ({e})"),
        })?;
    let pool = std::sync::Arc::new(pool);
    pools.push((n, pool.clone()));
    Ok(pool)
}

impl Workers {
    /// Workers for `threads` (0: all cores, 1: the calling thread, n: n threads); an error
    /// naming the option `threads` above [`MAX_THREADS`] or when the pool cannot be started.
    pub fn new(threads: usize) -> Result<Workers> {
        if threads > MAX_THREADS {
            return Err(Error::InvalidOption {
                option: "threads",
                problem: format!(
                    "must be 0 (all cores) or a number of threads up to {MAX_THREADS}; got {threads}"
                ),
            });
        }
        #[cfg(feature = "parallel")]
        let pool = match threads {
            0 | 1 => None,
            n => Some(pool_of(n)?),
        };
        Ok(Workers {
            #[cfg(feature = "parallel")]
            pool,
            threads,
        })
    }

    /// The number of threads the pieces run on.
    pub fn width(&self) -> usize {
        #[cfg(feature = "parallel")]
        {
            match (&self.pool, self.threads) {
                (_, 1) => 1,
                (Some(p), _) => p.current_num_threads(),
                (None, _) => rayon::current_num_threads(),
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            1
        }
    }

    /// Runs `op` where the workers' parallel iterators run (the pool, or rayon's global one).
    #[cfg(feature = "parallel")]
    pub fn install<R: Send>(&self, op: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(op),
            None => op(),
        }
    }

    /// `piece(k)` for k in 0..n, in order.
    pub fn map<T, F>(&self, n: usize, piece: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize) -> T + Sync,
    {
        let mut out = Vec::with_capacity(n);
        self.extend(&mut out, n, piece);
        out
    }

    /// `piece(k)` for k in 0..n appended to `out`, in order: written in place (a batch's
    /// results are kilobytes each, so a copy of them through a second vector costs).
    pub fn extend<T, F>(&self, out: &mut Vec<T>, n: usize, piece: F)
    where
        T: Send,
        F: Fn(usize) -> T + Sync,
    {
        #[cfg(feature = "parallel")]
        if self.threads != 1 && n > 1 {
            use rayon::prelude::*;
            // One piece per task (`with_max_len(1)`): rayon's adaptive split otherwise cuts
            // the range into a few runs of pieces, one per thread or so, that are not split
            // again once running, so a thread that finishes its runs early waits for the
            // other's (measured: 400 frames of a shot on 2 threads, one thread idle 60 to
            // 120 ms of 560).
            return self.install(|| {
                out.par_extend((0..n).into_par_iter().with_max_len(1).map(&piece));
            });
        }
        out.extend((0..n).map(piece));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_keeps_the_order_on_any_number_of_threads() {
        let want: Vec<usize> = (0..1000).map(|k| k * k).collect();
        for threads in [0, 1, 2, 3] {
            let w = Workers::new(threads).unwrap();
            assert_eq!(w.map(1000, |k| k * k), want, "threads {threads}");
            assert!(w.width() >= 1);
        }
        assert_eq!(Workers::new(1).unwrap().width(), 1);
    }

    /// The other thread takes every other piece while one piece runs long: piece 0 waits
    /// until the other 255 are done (up to 20 s, the failure). Under rayon's adaptive split
    /// the pieces after 0 in its run would wait for it instead, and the threads idle.
    #[cfg(feature = "parallel")]
    #[test]
    fn a_long_piece_does_not_hold_back_the_others() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        use std::time::{Duration, Instant};
        let done = AtomicUsize::new(0);
        let n = 256;
        let w = Workers::new(2).unwrap();
        let saw = w.map(n, |k| {
            if k == 0 {
                let t = Instant::now();
                while done.load(Ordering::SeqCst) < n - 1 && t.elapsed() < Duration::from_secs(20) {
                    std::thread::sleep(Duration::from_millis(1));
                }
                done.load(Ordering::SeqCst)
            } else {
                done.fetch_add(1, Ordering::SeqCst);
                0
            }
        });
        assert_eq!(saw[0], n - 1, "the other pieces waited for piece 0");
    }

    #[test]
    fn too_many_threads_is_an_error_naming_the_option() {
        let Err(e) = Workers::new(MAX_THREADS + 1) else {
            panic!("accepted {} threads", MAX_THREADS + 1);
        };
        assert!(e.to_string().contains("threads"), "{e}");
    }
}
