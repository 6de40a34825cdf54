//! Cooperative interruption of long computations (no threads, no signals, no I/O here).
//!
//! A long loop (the experiment's trials, a batch's chunks, and the refinement once it takes
//! one) receives a `&dyn Interrupt` and calls [`Throttle::check`] on every iteration. The
//! throttle asks the `Interrupt` at most once per [`CHECK_INTERVAL`] of wall time, so asking may
//! be costly (the Python bindings take the GIL and run Python's signal handlers: Ctrl-C), and
//! the loop returns [`Error::Interrupted`] when the answer is "stop". An answer arrives within
//! one interval plus one iteration of the loop.
//!
//! ```
//! use planecam::interrupt::{Interrupt, Never, Throttle};
//! use planecam::Error;
//!
//! fn count_to(n: u64, interrupt: &dyn Interrupt) -> planecam::Result<u64> {
//!     let mut throttle = Throttle::new(interrupt);
//!     let mut k = 0;
//!     while k < n {
//!         throttle.check()?;
//!         k += 1;
//!     }
//!     Ok(k)
//! }
//! assert_eq!(count_to(1000, &Never).unwrap(), 1000);
//! let stop_now = || true;
//! assert_eq!(count_to(1000, &stop_now), Err(Error::Interrupted));
//! ```
//!
//! Asking is done from the thread that called the computation (parallel work checks between
//! rounds of chunks on that thread), so an `Interrupt` need not be `Sync`.

use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// Asked, every so often, whether a long computation should stop.
pub trait Interrupt {
    /// `true` stops the computation: it returns [`Error::Interrupted`].
    fn should_stop(&self) -> bool;
}

/// Never stops: for callers without a way to interrupt.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Never;

impl Interrupt for Never {
    fn should_stop(&self) -> bool {
        false
    }
}

impl<F: Fn() -> bool> Interrupt for F {
    fn should_stop(&self) -> bool {
        self()
    }
}

/// The longest time a [`Throttle`] lets pass between two questions to its `Interrupt`.
pub const CHECK_INTERVAL: Duration = Duration::from_millis(50);

/// Rate-limits the questions to an [`Interrupt`]: [`Throttle::check`] is cheap (one clock read)
/// and may be called on every iteration of a loop. The first call asks (so a stop requested
/// before the work started is honoured at once).
pub struct Throttle<'a> {
    interrupt: &'a dyn Interrupt,
    interval: Duration,
    next: Option<Instant>,
}

impl<'a> Throttle<'a> {
    /// A throttle asking `interrupt` at most once per [`CHECK_INTERVAL`].
    pub fn new(interrupt: &'a dyn Interrupt) -> Self {
        Self::with_interval(interrupt, CHECK_INTERVAL)
    }

    /// A throttle asking `interrupt` at most once per `interval`.
    pub fn with_interval(interrupt: &'a dyn Interrupt, interval: Duration) -> Self {
        Throttle {
            interrupt,
            interval,
            next: None,
        }
    }

    /// `Err(Error::Interrupted)` if the interrupt, when its turn to be asked has come, says
    /// stop; `Ok(())` otherwise.
    pub fn check(&mut self) -> Result<()> {
        let now = Instant::now();
        if self.next.is_some_and(|next| now < next) {
            return Ok(());
        }
        self.next = Some(now + self.interval);
        check(self.interrupt)
    }
}

/// Asks `interrupt` now: `Err(Error::Interrupted)` if it says stop.
pub fn check(interrupt: &dyn Interrupt) -> Result<()> {
    if interrupt.should_stop() {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn the_throttle_asks_first_then_at_most_once_per_interval() {
        let asked = Cell::new(0);
        let counting = || {
            asked.set(asked.get() + 1);
            false
        };
        let mut t = Throttle::with_interval(&counting, Duration::from_secs(3600));
        for _ in 0..1000 {
            t.check().unwrap();
        }
        assert_eq!(asked.get(), 1);
        let mut t = Throttle::with_interval(&counting, Duration::ZERO);
        for _ in 0..10 {
            t.check().unwrap();
        }
        assert_eq!(asked.get(), 11);
        let stop = || true;
        assert_eq!(Throttle::new(&stop).check(), Err(Error::Interrupted));
        assert_eq!(check(&Never), Ok(()));
        assert_eq!(Error::Interrupted.kind(), crate::ErrorKind::Interrupted);
    }
}
