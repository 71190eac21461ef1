//! Handing one batch of a run to the next without the pool's workers falling asleep.
//!
//! Between two swarm iterations the solver works alone for several microseconds (its
//! update, the log). rayon's idle workers yield a few dozen times and then sleep, and
//! waking a sleeping worker took 25–60 µs per iteration on the 2-core CI machine (a
//! virtual machine), a sixth of a SOND case-1 iteration on two threads. So after each
//! batch, the run leaves one short job per other worker that waits for the next batch
//! to begin: the worker is awake when the batch is posted and takes its half at once.
//!
//! The wait is bounded ([`WAIT`]) and yields the core on every round, so a thread with
//! work on that core (another job under `sond serve`, more threads than cores) runs in
//! its place. Measured with two 2-thread PSO runs at once on 2 cores: 0.059 and 0.059 s
//! with the wait against 0.057 and 0.059 s without it. Results do not depend on it: the
//! jobs only wait.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The longest a worker waits for the next batch.
pub const WAIT: Duration = Duration::from_micros(100);

/// The batches of one run, counted.
#[derive(Debug, Default)]
pub struct Handover(Arc<AtomicU64>);

impl Handover {
    /// A batch begins: the workers waiting for it go back to the pool, where it is.
    /// Returns the batch's number.
    pub fn begin(&self) -> u64 {
        self.0.fetch_add(1, Ordering::SeqCst) + 1
    }

    /// Batch `batch` has ended: keep the current pool's other workers awake until the
    /// next batch begins or [`WAIT`] has passed. Call it from inside the pool.
    pub fn keep_awake(&self, batch: u64) {
        for _ in 1..rayon::current_num_threads() {
            let count = Arc::clone(&self.0);
            rayon::spawn(move || {
                wait_for_next(&count, batch, WAIT);
            });
        }
    }
}

/// Yield until `count` is past `batch` (true) or `bound` has passed (false).
fn wait_for_next(count: &AtomicU64, batch: u64, bound: Duration) -> bool {
    let start = Instant::now();
    loop {
        if count.load(Ordering::Relaxed) != batch {
            return true;
        }
        if start.elapsed() >= bound {
            return false;
        }
        std::thread::yield_now();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wait_ends_when_the_next_batch_begins() {
        let h = Handover::default();
        let b = h.begin();
        let count = Arc::clone(&h.0);
        let t = Instant::now();
        let waiter = std::thread::spawn(move || wait_for_next(&count, b, Duration::from_secs(60)));
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(h.begin(), b + 1);
        assert!(waiter.join().unwrap(), "ended by the next batch");
        assert!(t.elapsed() < Duration::from_secs(30));
    }

    #[test]
    fn the_wait_is_bounded() {
        let h = Handover::default();
        let b = h.begin();
        let t = Instant::now();
        assert!(!wait_for_next(&h.0, b, Duration::from_millis(5)));
        assert!(t.elapsed() >= Duration::from_millis(5));
        // a batch that has already begun ends the wait at once
        h.begin();
        assert!(wait_for_next(&h.0, b, Duration::from_secs(60)));
    }
}
