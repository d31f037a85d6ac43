//! A whole short cell's wall time per thread count: what `threads_per_cell` buys a method.
//!
//! Reference: the same cell on one thread, timed in the same run, trials interleaved so that
//! a noisy machine slows every thread count alike. Each run's learning curve is compared
//! with the one-thread run's, bit for bit, so the figure comes with the check that the
//! threads changed nothing but the time.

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
    }
    let seconds = threads.iter().zip(&times).map(|(&count, t)| (count, median(t))).collect();
    Ok(CellBenchResult { seconds, identical })
}
