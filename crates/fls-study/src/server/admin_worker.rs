//! The admin routes' computing (the statistics, the machine's readings of the stimuli, the
//! figures: tens to hundreds of ms of CPU each) on one thread of its own, one job at a time, at a
//! lower CPU priority than the threads that serve the participants.
//!
//! Why: the admin pages refresh while people take the study. On the async threads a computation
//! held up every participant request queued behind it; on the blocking pool two admin tabs could
//! take both cores of a small machine; and at the same priority, on a machine that is busy
//! anyway, it took its full share of the CPU from the answers. At nice +[`NICE_STEPS`] the
//! scheduler gives it about a tenth of the weight of a participant's thread when both want the
//! CPU, and all of an idle core otherwise. The researcher waits a little longer for a refresh; the
//! participant does not wait for the researcher.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::sync::Arc;

use crate::legibility::ReadingCache;
use crate::StudyError;

/// How many nice steps below the server's own priority the admin thread runs (Linux's weights:
/// nice 0 → 1024, nice 10 → 110).
pub(super) const NICE_STEPS: i32 = 10;

type Job = Box<dyn FnOnce(&ReadingCache) + Send>;

/// The admin thread: jobs in, results back through a one-shot channel.
pub(super) struct AdminWorker {
    jobs: mpsc::Sender<Job>,
}

impl AdminWorker {
    /// Starts the thread, which keeps `readings` (the machine's readings of the stimuli) for its
    /// jobs; it ends when the worker is dropped (the app with it).
    pub(super) fn start(readings: Arc<ReadingCache>) -> Result<Self, StudyError> {
        let (jobs, queue) = mpsc::channel::<Job>();
        std::thread::Builder::new()
            .name("fls-study-admin".into())
            .spawn(move || {
                lower_priority();
                for job in queue {
                    // A job that panics loses its own answer (its sender is dropped: a 500), not
                    // the thread.
                    let _ = catch_unwind(AssertUnwindSafe(|| job(&readings)));
                }
            })
            .map_err(|e| StudyError::Server { message: "starting the admin thread".into(), source: e })?;
        Ok(Self { jobs })
    }

    /// Runs `f` on the admin thread after the jobs before it; `None` when it did not finish (it
    /// panicked).
    pub(super) async fn run<T: Send + 'static>(
        &self,
        f: impl FnOnce(&ReadingCache) -> T + Send + 'static,
    ) -> Option<T> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.jobs
            .send(Box::new(move |cache| {
                let _ = tx.send(f(cache)); // the request may have gone: nobody to tell
            }))
            .ok()?;
        rx.await.ok()
    }

    /// The admin thread's nice value (for the test; `None` where it is not known).
    #[cfg(test)]
    pub(super) async fn nice(&self) -> Option<i32> {
        self.run(|_| thread_nice()).await.flatten()
    }
}

/// This thread's nice value.
#[cfg(target_os = "linux")]
fn thread_nice() -> Option<i32> {
    rustix::process::getpriority_process(Some(rustix::thread::gettid())).ok()
}

#[cfg(not(target_os = "linux"))]
fn thread_nice() -> Option<i32> {
    None
}

/// Lowers this thread's priority by [`NICE_STEPS`] (Linux keeps a nice value per thread, and
/// `setpriority(PRIO_PROCESS, tid)` sets that thread's only). Lowering needs no privilege. Where
/// it cannot be done (another system) the thread runs at the server's priority: still one job at a
/// time, off the participants' threads.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    if let Some(now) = thread_nice() {
        let _ =
            rustix::process::setpriority_process(Some(rustix::thread::gettid()), (now + NICE_STEPS).min(19));
    }
}
