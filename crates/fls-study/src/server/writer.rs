//! The participants' connection on a thread of its own, committing requests in batches.
//!
//! Why: every answer is committed (and fsynced, `synchronous = FULL`) before its 201. One
//! transaction per request held the store's lock for a commit each: 1–5 ms on a quiet disk, up to
//! 15 ms on a busy one, which at the ≈ 200 writes/s of 200 participants (a presentation and an
//! answer per letter) kept the lock taken nearly all the time, and the answers queued behind each
//! other for hundreds of ms. Here the requests that arrive while a commit is on its way to the
//! disk are taken together and committed with one fsync ([`Store::batch`]: each in a savepoint of
//! its own, so one refused or failed request takes none of the others with it). A request is
//! answered only after the commit that holds it returned, so "201 only once committed" holds as
//! before.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};

use crate::{Store, StudyError};

/// The most requests committed together.
const MAX_BATCH: usize = 256;

/// Tells a request how its batch's commit went (and so what to answer).
type Deliver = Box<dyn FnOnce(Result<(), String>) + Send>;
/// A request's work on the store: whether it succeeded (else its savepoint is rolled back), and
/// how to answer once the batch is committed.
type Job = Box<dyn FnOnce(&mut Store) -> (bool, Deliver) + Send>;

/// The writer thread: jobs in, each result back through a one-shot channel after the commit.
pub(super) struct Writer {
    jobs: mpsc::Sender<Job>,
    counts: Arc<Counts>,
}

/// What the writer has done so far (its test reads it).
#[derive(Default)]
struct Counts {
    /// Jobs handed to the thread.
    submitted: AtomicUsize,
    /// Batches committed (or failed to).
    batches: AtomicUsize,
}

/// Why a request got no result.
pub(super) enum WriteError {
    /// The work's own error.
    Work(StudyError),
    /// The batch could not be committed: nothing of it may be counted as stored.
    Commit(String),
    /// The work did not complete: it panicked, its batch could not begin (the database was
    /// locked by another process past the busy timeout), or the writer thread is gone. Nothing of
    /// it is stored.
    Lost,
}

impl Writer {
    /// Starts the thread, which owns `store`; it ends when the writer is dropped.
    pub(super) fn start(mut store: Store) -> Result<Self, StudyError> {
        let (jobs, queue) = mpsc::channel::<Job>();
        let counts = Arc::new(Counts::default());
        let on_thread = Arc::clone(&counts);
        std::thread::Builder::new()
            .name("fls-study-writer".into())
            .spawn(move || {
                while let Ok(first) = queue.recv() {
                    let batch: Vec<Job> =
                        std::iter::once(first).chain(queue.try_iter().take(MAX_BATCH - 1)).collect();
                    let mut answers: Vec<Deliver> = Vec::with_capacity(batch.len());
                    let committed = store.batch(batch, |s, job| {
                        let (ok, deliver) = job(s);
                        answers.push(deliver);
                        ok
                    });
                    on_thread.batches.fetch_add(1, Ordering::SeqCst);
                    let committed = committed.map_err(|e| e.to_string());
                    for deliver in answers {
                        // A panic here would be the receiver's; nothing of the store is at stake.
                        let _ = catch_unwind(AssertUnwindSafe(|| deliver(committed.clone())));
                    }
                }
            })
            .map_err(|e| StudyError::Server { message: "starting the writer thread".into(), source: e })?;
        Ok(Self { jobs, counts })
    }

    /// Runs `f` on the store in the next batch and returns its result once that batch is
    /// committed.
    pub(super) async fn run<T: Send + 'static>(
        &self,
        f: impl FnOnce(&mut Store) -> Result<T, StudyError> + Send + 'static,
    ) -> Result<T, WriteError> {
        let (tx, rx) = tokio::sync::oneshot::channel::<Result<T, WriteError>>();
        let job: Job = Box::new(move |store| {
            let result = f(store);
            let ok = result.is_ok();
            let deliver: Deliver = Box::new(move |committed| {
                let answer = match (result, committed) {
                    (Err(e), _) => Err(WriteError::Work(e)),
                    (Ok(_), Err(why)) => Err(WriteError::Commit(why)),
                    (Ok(v), Ok(())) => Ok(v),
                };
                let _ = tx.send(answer); // the request may have gone: nobody to tell
            });
            (ok, deliver)
        });
        self.jobs.send(job).map_err(|_| WriteError::Lost)?;
        self.counts.submitted.fetch_add(1, Ordering::SeqCst);
        rx.await.unwrap_or(Err(WriteError::Lost))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::store::{NewResponse, Refusal};

    #[tokio::test]
    async fn requests_that_wait_for_a_commit_are_committed_together_and_answered_after_it() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("s.db");
        let mut store = Store::open(&db).unwrap();
        let ps: Vec<_> = (0..20).map(|_| store.create_participant().unwrap()).collect();
        let other = Store::open(&db).unwrap();
        let w = Arc::new(Writer::start(store).unwrap());
        // A first job holds the thread until told to go, so that the answers queue behind it.
        let (go, wait) = mpsc::channel::<()>();
        let (running, started) = mpsc::channel::<()>();
        let first = tokio::spawn({
            let w = Arc::clone(&w);
            async move {
                w.run(move |_| {
                    running.send(()).unwrap();
                    Ok(wait.recv().is_ok())
                })
                .await
            }
        });
        let t0 = std::time::Instant::now();
        while started.try_recv().is_err() {
            assert!(t0.elapsed().as_secs() < 10, "the first job did not start");
            tokio::time::sleep(std::time::Duration::from_millis(1)).await;
        }
        let answers: Vec<_> = ps
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (w, id) = (Arc::clone(&w), p.id.clone());
                // Every fifth is refused (a wrong letter): it is answered, and takes nothing with it.
                let letter = if i % 5 == 4 { "Z".to_string() } else { p.sequence[..1].to_string() };
                let r =
                    NewResponse { letter, position: 0, answer: "=1".into(), confidence: 3, duration_ms: 0 };
                tokio::spawn(async move { w.run(move |s| s.add_response(&id, &r)).await })
            })
            .collect();
        while w.counts.submitted.load(Ordering::SeqCst) < 21 {
            assert!(t0.elapsed().as_secs() < 10, "the requests were not all handed over");
            tokio::time::sleep(std::time::Duration::from_millis(1)).await;
        }
        assert_eq!(other.responses(None).unwrap().len(), 0, "nothing committed while the first job runs");
        go.send(()).unwrap();
        assert!(matches!(first.await.unwrap(), Ok(true)));
        for (i, a) in answers.into_iter().enumerate() {
            match a.await.unwrap() {
                Ok(Ok(p)) => assert!(i % 5 != 4 && p.position == 1, "{i}"),
                Ok(Err(Refusal::Invalid(_))) => assert_eq!(i % 5, 4),
                _ => panic!("answer {i}: neither stored nor refused"),
            }
        }
        assert_eq!(
            w.counts.batches.load(Ordering::SeqCst),
            2,
            "the first job's batch, then all 20 answers in one"
        );
        assert_eq!(other.responses(None).unwrap().len(), 16);
    }
}
