//! A minimal fork-join pool built for latency: lunarlab's vector env steps
//! its copies on it, and a DQN update on two threads splits its matrix
//! products and Adam step across it.
//!
//! A vector step is a few hundred microseconds of work split across cores,
//! a share of a DQN update a few microseconds.
//! Rayon's workers sleep on a futex between batches, and waking them took
//! 50 µs or more per batch on this project's 2-core VMs, which ate most of
//! the gain (16 copies on 2 threads ran 1.25x a single env). Here the workers
//! spin for a short while after each batch, so the next batch starts at
//! once, and park only when no batch comes for [`SPIN`]. The calling thread
//! always takes the first share of the work itself.

#![warn(missing_docs)]
// The pool lends a borrowed job to its workers through a cell: each unsafe
// operation sits in its own block with the reason it holds.
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::*};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker spins before it parks.
const SPIN: Duration = Duration::from_micros(200);

/// A job: called once with each share index 0..=workers.
type Job = dyn Fn(usize) + Sync;

struct Shared {
    /// Bumped once per batch; workers run the job when it changes.
    epoch: AtomicU64,
    /// The current batch's job. Written by `run` before `epoch` is bumped
    /// and only read by workers after they see the new epoch.
    job: UnsafeCell<Option<&'static Job>>,
    /// Workers that have not finished the current batch.
    pending: AtomicUsize,
    /// Workers currently parked (or about to park) on `wake`.
    sleepers: AtomicUsize,
    /// A worker's share panicked in this batch.
    panicked: AtomicBool,
    /// A `run` is in progress (a second caller runs its job alone).
    busy: AtomicBool,
    shutdown: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is written only by `SpinPool::run` while no worker reads it
// (all workers have finished the previous batch: `pending` is 0) and read
// only after the Release/Acquire pair on `epoch`; everything else is atomic
// or behind the mutex.
unsafe impl Sync for Shared {}

/// Worker threads that run one job per batch alongside the caller.
pub struct SpinPool {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl SpinPool {
    /// A pool of `workers` threads (the caller makes one more), named
    /// `{name}-1`, `{name}-2`, ...
    pub fn new(name: &str, workers: usize) -> SpinPool {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            pending: AtomicUsize::new(0),
            sleepers: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            busy: AtomicBool::new(false),
            shutdown: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let workers = (0..workers)
            .map(|i| {
                let shared = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("{name}-{}", i + 1))
                    .spawn(move || worker(&shared, i + 1))
                    .expect("spawn a pool worker")
            })
            .collect();
        SpinPool { shared, workers }
    }

    /// Number of shares a job is split into: the workers plus the caller.
    pub fn shares(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `job(0)` on this thread and `job(1..=workers)` on the workers,
    /// and returns when all are done. A panic in any share is re-raised here.
    /// If another thread is already running a job on this pool (a pool
    /// shared through an `Arc`), this one runs every share itself, in order.
    pub fn run<'job>(&self, job: &'job (dyn Fn(usize) + Sync + 'job)) {
        let shared = &*self.shared;
        if shared.busy.swap(true, Acquire) {
            (0..self.shares()).for_each(job);
            return;
        }
        struct Idle<'a>(&'a AtomicBool);
        impl Drop for Idle<'_> {
            fn drop(&mut self) {
                self.0.store(false, Release);
            }
        }
        let _idle = Idle(&shared.busy);
        // SAFETY: the reference is only used by workers during this call:
        // they read and call it between the epoch bump below and their
        // decrement of `pending`, and this call does not return (nor
        // unwind: share 0's panic is caught) before `pending` drops to 0.
        // The stale reference left in `job` afterwards is never read: the
        // next `run` overwrites it before bumping the epoch again.
        let job_static: &'static Job = unsafe {
            std::mem::transmute::<&'job (dyn Fn(usize) + Sync + 'job), &'static Job>(job)
        };
        // SAFETY: no worker reads `job` now: `busy` makes this the only
        // `run` in progress, and the previous one returned only once
        // `pending` was 0, after every worker's read of its job; workers
        // read it again only after the epoch bump below.
        unsafe { *shared.job.get() = Some(job_static) };
        shared.pending.store(self.workers.len(), SeqCst);
        shared.epoch.fetch_add(1, SeqCst);
        if shared.sleepers.load(SeqCst) > 0 {
            let _guard = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            shared.wake.notify_all();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| job(0)));
        let mut spins = 0u32;
        while shared.pending.load(Acquire) != 0 {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        if let Err(panic) = mine {
            std::panic::resume_unwind(panic);
        }
        if shared.panicked.swap(false, SeqCst) {
            panic!("a pool worker panicked");
        }
    }
}

fn worker(shared: &Shared, share: usize) {
    let mut seen = 0;
    loop {
        let idle_since = Instant::now();
        let mut spins = 0u32;
        loop {
            let epoch = shared.epoch.load(Acquire);
            if epoch != seen {
                seen = epoch;
                break;
            }
            if shared.shutdown.load(Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || idle_since.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            let guard = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            shared.sleepers.fetch_add(1, SeqCst);
            if shared.epoch.load(SeqCst) == seen && !shared.shutdown.load(SeqCst) {
                // The timeout is only a safety net: `run` notifies sleepers.
                let _ = shared.wake.wait_timeout(guard, Duration::from_millis(50));
            }
            shared.sleepers.fetch_sub(1, SeqCst);
        }
        // SAFETY: written by `run` before the epoch we just observed (its
        // SeqCst bump against our Acquire load orders the write before this
        // read), and not written again until we decrement `pending`.
        let job = unsafe { (*shared.job.get()).expect("a job comes with every epoch") };
        if catch_unwind(AssertUnwindSafe(|| job(share))).is_err() {
            shared.panicked.store(true, SeqCst);
        }
        shared.pending.fetch_sub(1, Release);
    }
}

impl std::fmt::Debug for SpinPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpinPool")
            .field("shares", &self.shares())
            .finish()
    }
}

impl Drop for SpinPool {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, SeqCst);
        {
            let _guard = self.shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.wake.notify_all();
        }
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_share_runs_once_per_batch() {
        let pool = SpinPool::new("test", 3);
        let counts: Vec<AtomicUsize> = (0..pool.shares()).map(|_| AtomicUsize::new(0)).collect();
        for _ in 0..1000 {
            pool.run(&|share| {
                counts[share].fetch_add(1, SeqCst);
            });
        }
        std::thread::sleep(SPIN * 2);
        pool.run(&|share| {
            counts[share].fetch_add(1, SeqCst);
        });
        assert!(counts.iter().all(|c| c.load(SeqCst) == 1001));
    }

    #[test]
    fn a_second_caller_runs_its_shares_itself() {
        let pool = std::sync::Arc::new(SpinPool::new("test", 1));
        let total = AtomicUsize::new(0);
        std::thread::scope(|scope| {
            for _ in 0..2 {
                let pool = &pool;
                let total = &total;
                scope.spawn(move || {
                    for _ in 0..500 {
                        pool.run(&|share| {
                            total.fetch_add(share + 1, SeqCst);
                        });
                    }
                });
            }
        });
        assert_eq!(total.load(SeqCst), 2 * 500 * 3);
    }

    #[test]
    fn a_panicking_share_is_reported_to_the_caller() {
        let pool = SpinPool::new("test", 1);
        let result = catch_unwind(AssertUnwindSafe(|| pool.run(&|share| assert_eq!(share, 0))));
        assert!(result.is_err());
        pool.run(&|_| {});
    }
}
