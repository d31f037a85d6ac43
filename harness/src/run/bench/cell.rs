//! A whole short cell's wall time per thread count: what `threads_per_cell` buys a method.
//!
//! Reference: the same cell on one thread, timed in the same run, trials interleaved so that
//! a noisy machine slows every thread count alike. Each run's learning curve is compared
//! with the one-thread run's, bit for bit, so the figure comes with the check that the
//! threads changed nothing but the time.
//!
//! A second reference says what the machine itself allows: for each count `k` above one,
//! `k` independent one-thread copies of the cell run at once. If they take longer than one
//! copy alone (shared caches, memory bandwidth, a virtual machine's neighbours), no thread
//! count can reach `k`×; `k · t₁ / t_copies` is the ceiling a cell's speed-up is held to.

use std::time::Instant;

use algorithms::methods::Silent;

use super::{BenchError, median};
use crate::experiment::ResolvedCell;
use crate::run::grid::cell_pool;
use crate::run::session::Session;

/// What one cell benchmark measured.
#[derive(Debug, Clone, PartialEq)]
pub struct CellBenchResult {
    /// Thread counts, as asked, with the median wall time of the cell on each, in seconds.
    pub seconds: Vec<(usize, f64)>,
    /// For each thread count above one, the median wall time of that many independent
    /// one-thread copies of the cell run at once, in seconds.
    pub copies_seconds: Vec<(usize, f64)>,
    /// Every run's learning curve equals the first thread count's, bit for bit.
    pub identical: bool,
}

impl CellBenchResult {
    /// How much faster each thread count ran than the first one (the reference).
    #[must_use]
    pub fn speedups(&self) -> Vec<(usize, f64)> {
        let reference = self.seconds.first().map_or(f64::NAN, |&(_, s)| s);
        self.seconds.iter().map(|&(threads, s)| (threads, reference / s)).collect()
    }

    /// For each thread count above one, the throughput of that many independent one-thread
    /// copies at once against one copy alone: the most the machine gave to `k` workers.
    /// `None` without a one-thread time to compare with.
    #[must_use]
    pub fn machine_scaling(&self) -> Option<Vec<(usize, f64)>> {
        let alone = self.seconds.iter().find(|&&(threads, _)| threads == 1)?.1;
        Some(self.copies_seconds.iter().map(|&(copies, s)| (copies, copies as f64 * alone / s)).collect())
    }

    /// For each thread count above one, its speed-up over one thread as a share of the
    /// machine's ceiling: `(t₁ / t_k) / (k · t₁ / t_copies) = t_copies / (k · t_k)`, which
    /// needs no one-thread time.
    #[must_use]
    pub fn share_of_ceiling(&self) -> Vec<(usize, f64)> {
        self.copies_seconds
            .iter()
            .filter_map(|&(copies, s)| {
                let threaded = self.seconds.iter().find(|&&(threads, _)| threads == copies)?.1;
                Some((copies, s / (copies as f64 * threaded)))
            })
            .collect()
    }
}

/// Runs `cell` to its end `trials` times on each of `threads` (interleaved).
///
/// # Errors
/// If the cell cannot run, or the threads cannot start.
pub fn bench_cell(
    cell: &ResolvedCell,
    threads: &[usize],
    trials: usize,
) -> Result<CellBenchResult, BenchError> {
    let mut times = vec![Vec::with_capacity(trials); threads.len()];
    let copies: Vec<usize> = threads.iter().copied().filter(|&count| count > 1).collect();
    let mut copy_times = vec![Vec::with_capacity(trials); copies.len()];
    let mut reference = None;
    let mut identical = true;
    for _ in 0..trials {
        for (k, &count) in threads.iter().enumerate() {
            let pool = cell_pool(count)
                .map_err(|e| BenchError::Threads { threads: count, message: e.to_string() })?;
            let start = Instant::now();
            let result = pool.install(|| Session::run_to_end(cell, &mut Silent))?;
            times[k].push(start.elapsed().as_secs_f64());
            // Debug text of a float round-trips its bits (−0 and 0 differ), unlike `==`.
            let curve = format!("{:?}", result.curve);
            match &reference {
                None => reference = Some(curve),
                Some(first) => identical &= *first == curve,
            }
        }
        for (k, &count) in copies.iter().enumerate() {
            copy_times[k].push(time_copies(cell, count)?);
        }
    }
    let seconds = threads.iter().zip(&times).map(|(&count, t)| (count, median(t))).collect();
    let copies_seconds = copies.iter().zip(&copy_times).map(|(&count, t)| (count, median(t))).collect();
    Ok(CellBenchResult { seconds, copies_seconds, identical })
}

/// Runs `copies` one-thread copies of `cell` at once, each on a thread of its own, and
/// returns the wall time until the last one finished.
fn time_copies(cell: &ResolvedCell, copies: usize) -> Result<f64, BenchError> {
    let start = Instant::now();
    std::thread::scope(|scope| {
        let runs: Vec<_> = (0..copies)
            .map(|_| {
                scope.spawn(|| -> Result<(), BenchError> {
                    let pool = cell_pool(1)
                        .map_err(|e| BenchError::Threads { threads: 1, message: e.to_string() })?;
                    pool.install(|| Session::run_to_end(cell, &mut Silent))?;
                    Ok(())
                })
            })
            .collect();
        runs.into_iter().try_for_each(|run| {
            run.join().map_err(|_| BenchError::Threads {
                threads: 1,
                message: "a copy of the cell panicked".into(),
            })?
        })
    })?;
    Ok(start.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ceiling_and_its_share_come_from_the_copies_and_the_thread_times() {
        // One thread 10 s, two threads 8 s; two copies at once 12.5 s: the machine gave two
        // workers 2 · 10 / 12.5 = 1.6×, and the cell's 10 / 8 = 1.25× is 78.125% of that.
        let r = CellBenchResult {
            seconds: vec![(1, 10.0), (2, 8.0)],
            copies_seconds: vec![(2, 12.5)],
            identical: true,
        };
        assert_eq!(r.machine_scaling(), Some(vec![(2, 1.6)]));
        assert_eq!(r.share_of_ceiling(), vec![(2, 0.781_25)]);
        let without_one = CellBenchResult { seconds: vec![(2, 8.0)], ..r };
        assert_eq!(without_one.machine_scaling(), None);
        assert_eq!(without_one.share_of_ceiling(), vec![(2, 0.781_25)]);
    }
}
