//! Reading a batch's frames with the GIL while the frames already read are solved without it:
//! the reading (Python objects into Rust, one frame after the other on the calling thread)
//! overlaps the solving (on the core's threads), instead of leaving the other cores idle
//! while it runs. Conversion only: the core solves each chunk as it would the whole batch.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use planecam::interrupt::Interrupt;
use pyo3::prelude::*;

use crate::options::Signals;

/// The sizes of the chunks handed to the solver: small first (the solver starts soon), then
/// large (each chunk is one call of the core, its rounds of threads inside).
const FIRST_CHUNK: usize = 32;
const CHUNK: usize = 512;

/// How often the calling thread runs Python's signal handlers while it waits (Ctrl-C).
const POLL: Duration = Duration::from_millis(20);

/// Stop, said by the calling thread (a signal handler raised, a frame could not be read).
#[derive(Default)]
struct Flag(AtomicBool);

impl Interrupt for Flag {
    fn should_stop(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A chunk's solver: its items' outcomes in order (stopping when the interrupt says so).
pub(crate) type Solve<'a, F, T> =
    dyn Fn(&[F], &dyn Interrupt) -> planecam::Result<Vec<T>> + Sync + 'a;

/// The items `read(k)` returns (those of the next k frames, `None` once there are no more),
/// read with the GIL on the calling thread, each chunk solved by `solve` on another thread as
/// soon as it is read; the outcomes of each chunk, the chunks in order (kept apart: the caller
/// moves each outcome once, to where it keeps it, instead of through a joined vector). Python's
/// signal handlers run between chunks and while waiting: a raise stops the solver and is the
/// error (`signals` keeps it, as for [`crate::options::finish`]). An error of `read` stops the
/// solver and is returned.
pub(crate) fn read_and_solve<F, T>(
    py: Python<'_>,
    signals: &Signals,
    read: &mut dyn FnMut(usize) -> PyResult<Option<Vec<F>>>,
    solve: &Solve<'_, F, T>,
) -> PyResult<planecam::Result<Vec<Vec<T>>>>
where
    F: Send,
    T: Send,
{
    let stop = Flag::default();
    std::thread::scope(|scope| {
        let (chunks, inbox) = mpsc::channel::<Vec<F>>();
        let (results, outbox) = mpsc::channel::<planecam::Result<Vec<T>>>();
        let stop = &stop;
        let solver = scope.spawn(move || {
            for chunk in inbox {
                let outcome = solve(&chunk, stop);
                let failed = outcome.is_err();
                if results.send(outcome).is_err() || failed {
                    break;
                }
            }
        });
        let mut sent = 0;
        let mut size = FIRST_CHUNK;
        let read_all = loop {
            if let Err(e) = py.check_signals() {
                signals.keep(e);
                stop.0.store(true, Ordering::Relaxed);
                break Ok(());
            }
            match read(size) {
                Ok(None) => break Ok(()),
                Ok(Some(chunk)) if chunk.is_empty() => {}
                Ok(Some(chunk)) => {
                    sent += 1;
                    if chunks.send(chunk).is_err() {
                        break Ok(());
                    }
                    size = CHUNK;
                }
                Err(e) => {
                    stop.0.store(true, Ordering::Relaxed);
                    break Err(e);
                }
            }
        };
        drop(chunks);
        // Wait for the solver without the GIL, running the signal handlers now and then.
        let outcome = py.detach(move || {
            let mut out = Vec::with_capacity(sent);
            while out.len() < sent {
                match outbox.recv_timeout(POLL) {
                    Ok(Ok(part)) => out.push(part),
                    Ok(Err(e)) => return Err(e),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if signals.should_stop() {
                            stop.0.store(true, Ordering::Relaxed);
                        }
                    }
                    // The solver ended early: it panicked (raised again below).
                    Err(mpsc::RecvTimeoutError::Disconnected) => break,
                }
            }
            Ok(out)
        });
        // The solver has stopped or is told to; its thread ends with the scope.
        stop.0.store(true, Ordering::Relaxed);
        if let Err(panic) = solver.join() {
            std::panic::resume_unwind(panic);
        }
        read_all?;
        Ok(outcome)
    })
}
