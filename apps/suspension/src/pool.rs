//! The one worker pool of the command-line tools: independent runs (validation points, sweep
//! points) on a few threads, each taking the next item as it finishes the last.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs `work(k)` for every `k` of `order`, on `jobs` threads (at least one, at most one per
/// item), handing items out in `order`. After each item, `done(k, &result)` runs on the worker
/// that finished it, one call at a time, so it may update shared records or write reports;
/// when it returns `false` no further item is started (the running ones finish). Returns the
/// results in the order they finished. A panic in `work` or `done` is raised again here once
/// the other workers have stopped; the records `done` made before it are not lost to a
/// poisoned lock.
pub fn run_pool<R, W, D>(jobs: usize, order: &[usize], work: W, done: D) -> Vec<(usize, R)>
where
    R: Send,
    W: Fn(usize) -> R + Sync,
    D: FnMut(usize, &R) -> bool + Send,
{
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let shared = Mutex::new((done, Vec::with_capacity(order.len())));
    let lock = || shared.lock().unwrap_or_else(|e| e.into_inner());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, order.len().max(1)) {
            scope.spawn(|| loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let Some(&k) = order.get(next.fetch_add(1, Ordering::SeqCst)) else {
                    break;
                };
                let guard = StopOnPanic(&stop);
                let r = work(k);
                let mut g = lock();
                if !(g.0)(k, &r) {
                    stop.store(true, Ordering::SeqCst);
                }
                g.1.push((k, r));
                drop(g);
                std::mem::forget(guard);
            });
        }
    });
    shared.into_inner().unwrap_or_else(|e| e.into_inner()).1
}

/// Parses a `--jobs` value of the command lines: a count of parallel runs, at least one.
pub fn parse_jobs(text: &str) -> Result<usize, JobsError> {
    match text.parse::<usize>() {
        Ok(0) => Err(JobsError::Zero),
        Ok(n) => Ok(n),
        Err(e) => Err(JobsError::NotACount(e)),
    }
}

/// A `--jobs` value that is not a count of parallel runs. Clap prints the message alone, so
/// it carries the parser's reason.
#[derive(Debug, thiserror::Error)]
pub enum JobsError {
    /// No run at a time.
    #[error("0 runs at a time would never finish; give at least 1")]
    Zero,
    /// Not a whole number.
    #[error("not a count of runs: {0}")]
    NotACount(std::num::ParseIntError),
}

/// Stops the pool from handing out work when a worker unwinds.
struct StopOnPanic<'a>(&'a AtomicBool);

impl Drop for StopOnPanic<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_runs_once_whatever_the_number_of_workers() {
        for jobs in [1, 2, 3, 8] {
            let order: Vec<usize> = (0..20).rev().collect();
            let mut seen = Vec::new();
            let out = run_pool(
                jobs,
                &order,
                |k| k * k,
                |k, r| {
                    seen.push(k);
                    assert_eq!(*r, k * k);
                    true
                },
            );
            let mut keys: Vec<usize> = out.iter().map(|o| o.0).collect();
            keys.sort();
            assert_eq!(keys, (0..20).collect::<Vec<_>>(), "{jobs} jobs");
            assert_eq!(seen.len(), 20);
            assert!(out.iter().all(|(k, r)| *r == k * k));
        }
    }

    #[test]
    fn one_worker_keeps_the_order_and_stops_when_told() {
        let order = [4, 2, 7, 1];
        let out = run_pool(1, &order, |k| k, |k, _| k != 2);
        assert_eq!(out, vec![(4, 4), (2, 2)], "nothing starts after the stop");
        assert!(run_pool(2, &[], |k| k, |_, _| true).is_empty());
    }

    #[test]
    fn a_panicking_item_is_raised_after_the_others_and_stops_new_work() {
        let started = AtomicUsize::new(0);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_pool(
                1,
                &[0, 1, 2, 3],
                |k| {
                    started.fetch_add(1, Ordering::SeqCst);
                    assert!(k != 1, "item 1 fails");
                    k
                },
                |_, _| true,
            )
        }));
        assert!(r.is_err(), "the panic reaches the caller");
        assert_eq!(started.load(Ordering::SeqCst), 2, "no item after the panic");
    }
}
