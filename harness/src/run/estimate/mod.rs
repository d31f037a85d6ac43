//! What a run will cost before it starts: each cell's work counted from its configuration
//! ([`work`]), priced with unit costs timed on this machine ([`calibrate`]), summed per
//! configuration and in all, and laid out on workers as the grid runs cells (each worker takes
//! the next cell when it is free) for the wall time here and on a cluster. A cell on K threads
//! holds K cores for its whole run; only CERL's learners' updates are priced as going faster.
//! The standalone EA's episodes, which also run side by side, are priced one after another:
//! an upper bound for its cells, which cost little beside the learners' anyway.
//!
//! The figure is a projection, not a measurement: evaluation episodes are counted at their
//! full 1,000 steps, C2HRL's at both ends of what its selection can do, and bookkeeping
//! (checkpoints, diagnostics, the EA's variation operators) is left out.

pub mod calibrate;
pub mod work;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use calibrate::{Calibration, CalibrationError, TaskKey};
use work::Work;

use crate::experiment::{Experiment, ResolvedCell, VariantName};
use crate::run::{checkpoint, results};

/// A run's wall time on this machine above which `run --profile paper` asks for `--yes`.
pub const LONG_RUN_HOURS: f64 = 24.0;

/// Runs this small (environment steps still to take, in all) start without an estimate: they
/// take minutes, and calibrating would take a noticeable share of that.
pub const ESTIMATE_FROM_STEPS: f64 = 200_000.0;

/// Whether a run may start here, from what it has left in its results folder.
#[derive(Debug, Clone, PartialEq)]
pub enum Gate {
    /// Too small to need an estimate.
    Small,
    /// Priced, and short enough here (or reduced, or agreed to).
    Go(Estimate),
    /// A paper-profile run projected past [`LONG_RUN_HOURS`] on these workers: meant for a
    /// cluster unless the user agrees.
    TooLong { estimate: Estimate, hours: f64 },
}

/// Prices what `experiment` has left in `out` (when it is large enough to need it) and
/// decides whether it starts: only a paper-profile run longer than a day on `jobs` workers
/// waits for `agreed`; reduced profiles are the user's choice of a smaller run.
///
/// # Errors
/// If this machine's unit costs cannot be timed.
pub fn gate(
    experiment: &Experiment,
    out: &Path,
    jobs: usize,
    agreed: bool,
) -> Result<Gate, CalibrationError> {
    let left = work_left(experiment, Some(out));
    let steps_left: f64 = left.iter().map(|(cell, _)| cell.total_steps as f64).sum();
    if steps_left < ESTIMATE_FROM_STEPS {
        return Ok(Gate::Small);
    }
    let estimate = estimate(&left, experiment.threads_per_cell)?;
    let hours = estimate.wall_hours(jobs).1;
    let paper = experiment.profile == crate::experiment::PAPER_PROFILE;
    Ok(if paper && hours > LONG_RUN_HOURS && !agreed {
        Gate::TooLong { estimate, hours }
    } else {
        Gate::Go(estimate)
    })
}

/// A cell's projected wall time on its threads, in seconds, as the range the run's own
/// decisions allow.
#[derive(Debug, Clone, PartialEq)]
pub struct CellCost {
    pub variant: VariantName,
    pub low: f64,
    pub high: f64,
}

/// The projected cost of a set of cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// In the order the grid starts them.
    pub cells: Vec<CellCost>,
    /// Threads (and so cores) per cell.
    pub threads_per_cell: usize,
    pub calibration: Calibration,
}

/// Projects the cost of `cells` on `threads_per_cell` threads each, each cell with the
/// fraction of its work still to do (1 for a fresh cell, less for one resuming from a
/// checkpoint, 0 for a complete one).
pub fn estimate(
    cells: &[(&ResolvedCell, f64)],
    threads_per_cell: usize,
) -> Result<Estimate, CalibrationError> {
    let threads = threads_per_cell.max(1);
    let works: Vec<Vec<Work>> = cells.iter().map(|(cell, _)| work::of_cell(cell)).collect();
    let mut needed = Vec::new();
    for ((cell, _), alternatives) in cells.iter().zip(&works) {
        for part in alternatives.iter().flat_map(|w| &w.parts) {
            needed.push(((cell.task, cell.env), part.clone()));
        }
    }
    let mut calibration = Calibration::default();
    calibration.measure(&needed)?;
    let costs = cells
        .iter()
        .zip(&works)
        .map(|((cell, left), alternatives)| {
            let task = (cell.task, cell.env);
            let seconds: Vec<f64> =
                alternatives.iter().map(|w| price(w, task, &calibration, threads) * left).collect();
            CellCost {
                variant: cell.cell().variant,
                low: seconds.iter().copied().fold(f64::INFINITY, f64::min),
                high: seconds.iter().copied().fold(0.0, f64::max),
            }
        })
        .collect();
    Ok(Estimate { cells: costs, threads_per_cell: threads, calibration })
}

/// `experiment`'s cells with the fraction of their work left: all of it without `out`, else
/// what is left in `out` (complete cells are left out, a cell with a checkpoint keeps what
/// lies past it).
#[must_use]
pub fn work_left<'e>(experiment: &'e Experiment, out: Option<&Path>) -> Vec<(&'e ResolvedCell, f64)> {
    experiment
        .cells
        .iter()
        .map(|cell| {
            let resolved = experiment.resolved(cell);
            let left = out.map_or(1.0, |out| {
                let dir = results::cell_dir(out, &experiment.results_name, cell);
                if results::cell_state(&dir).complete_for(resolved) {
                    0.0
                } else {
                    // A complete run to a smaller budget that this cell extends counts as done
                    // up to that budget, as a checkpoint does.
                    let kept = if crate::run::grid::extends(&dir, resolved) {
                        checkpoint::final_budget(&dir).unwrap_or(0)
                    } else {
                        0
                    };
                    let done = checkpoint::newest_step(&dir).unwrap_or(0).max(kept);
                    1.0 - (done as f64 / resolved.total_steps.max(1) as f64).min(1.0)
                }
            });
            (resolved, left)
        })
        .filter(|(_, left)| *left > 0.0)
        .collect()
}

/// Wall seconds of `work` on `task` on `threads` threads at the calibrated unit costs.
fn price(work: &Work, task: TaskKey, calibration: &Calibration, threads: usize) -> f64 {
    let unit = |table: &BTreeMap<(TaskKey, String), f64>, part: usize| {
        table.get(&(task, work.parts[part].key())).copied().unwrap_or(0.0)
    };
    let acting: f64 =
        work.acting.iter().map(|&(part, steps)| steps * unit(&calibration.act_seconds, part)).sum();
    let learners = work.updates.iter().map(|&(part, count)| count * unit(&calibration.update_seconds, part));
    let updates = if work.concurrent_updates { wall_seconds(learners, threads) } else { learners.sum() };
    acting + updates
}

/// The wall time of cells of these durations on `workers` workers, each taking the next cell
/// in order when it is free.
#[must_use]
pub fn wall_seconds(durations: impl Iterator<Item = f64>, workers: usize) -> f64 {
    let mut free_at = vec![0.0_f64; workers.max(1)];
    for duration in durations {
        if let Some(earliest) = free_at.iter_mut().min_by(|a, b| a.total_cmp(b)) {
            *earliest += duration;
        }
    }
    free_at.into_iter().fold(0.0, f64::max)
}

impl Estimate {
    /// Core-hours in all, (low, high): every cell holds its threads' cores to its end.
    #[must_use]
    pub fn core_hours(&self) -> (f64, f64) {
        let sum = |f: fn(&CellCost) -> f64| self.cells.iter().map(f).sum::<f64>() / 3600.0;
        let cores = self.threads_per_cell as f64;
        (sum(|c| c.low) * cores, sum(|c| c.high) * cores)
    }

    /// Wall hours with `workers` cells at a time, (low, high).
    #[must_use]
    pub fn wall_hours(&self, workers: usize) -> (f64, f64) {
        (
            wall_seconds(self.cells.iter().map(|c| c.low), workers) / 3600.0,
            wall_seconds(self.cells.iter().map(|c| c.high), workers) / 3600.0,
        )
    }

    /// Cells a cluster of `cores` cores runs at once.
    fn cells_on(&self, cores: usize) -> usize {
        (cores / self.threads_per_cell).max(1)
    }

    /// Per configuration, in the order they first appear: cells, core-hours (low, high).
    #[must_use]
    pub fn by_variant(&self) -> Vec<(VariantName, usize, (f64, f64))> {
        let mut rows: Vec<(VariantName, usize, (f64, f64))> = Vec::new();
        for cell in &self.cells {
            let index = rows.iter().position(|r| r.0 == cell.variant).unwrap_or_else(|| {
                rows.push((cell.variant.clone(), 0, (0.0, 0.0)));
                rows.len() - 1
            });
            let row = &mut rows[index];
            row.1 += 1;
            row.2.0 += cell.low / 3600.0 * self.threads_per_cell as f64;
            row.2.1 += cell.high / 3600.0 * self.threads_per_cell as f64;
        }
        rows
    }

    /// The table `estimate` and `run` print: per configuration and in all, then wall time
    /// here on `jobs` workers and on a cluster of `cluster` cores.
    #[must_use]
    pub fn render(&self, jobs: usize, cluster: usize) -> String {
        let mut text = format!(
            "estimate from this machine's speed (calibrated in {:.1} s; evaluations counted at 1,000 steps per episode):\n",
            self.calibration.took_seconds
        );
        let width = self.by_variant().iter().map(|r| r.0.as_str().len()).max().unwrap_or(0).max(5);
        let _ = writeln!(text, "  {:<width$}  {:>6}  {:>22}", "", "cells", "core-hours");
        for (variant, cells, hours) in self.by_variant() {
            let _ = writeln!(text, "  {:<width$}  {cells:>6}  {:>22}", variant.as_str(), range(hours));
        }
        let _ =
            writeln!(text, "  {:<width$}  {:>6}  {:>22}", "all", self.cells.len(), range(self.core_hours()));
        let threads = match self.threads_per_cell {
            1 => String::new(),
            k => format!(" of {k} threads each"),
        };
        let _ = write!(
            text,
            "  wall time: {} h on {jobs} worker{}{threads} here, {} h on a cluster of {cluster} cores ({} cells at once)",
            range(self.wall_hours(jobs)),
            if jobs == 1 { "" } else { "s" },
            range(self.wall_hours(self.cells_on(cluster))),
            self.cells_on(cluster)
        );
        if self.cells.iter().any(|c| c.high > 1.01 * c.low) {
            text.push_str(
                "\n  a range runs from C2HRL giving every iteration after its forced generation to its cheapest member (the EA) \
                 to giving them all to its costliest; the paper's Table 3 has most of them going to TD3 or SAC on every task \
                 but Swimmer, near the upper end",
            );
        }
        text
    }
}

/// `12.3` or `12.3–15.0`, to three significant figures.
fn range((low, high): (f64, f64)) -> String {
    if (high - low).abs() <= 0.005 * high.abs() {
        significant(high)
    } else {
        format!("{}–{}", significant(low), significant(high))
    }
}

fn significant(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else if x >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_fill_the_first_free_worker_in_order() {
        assert_eq!(wall_seconds([3.0, 1.0, 1.0, 1.0].into_iter(), 2), 3.0);
        assert_eq!(wall_seconds([1.0, 1.0, 4.0].into_iter(), 2), 5.0);
        assert_eq!(wall_seconds([2.0, 2.0].into_iter(), 8), 2.0);
    }

    /// CERL's learners share the cell's threads; everything else runs on one of them.
    #[test]
    fn only_concurrent_updates_get_faster_with_threads() {
        use crate::world::tasks::TaskId;
        let task = (TaskId::Hopper, crate::experiment::EnvOptions::default());
        let part = work::Part::Ea(algorithms::agents::ea::EaConfig::cerl());
        let mut calibration = Calibration::default();
        calibration.act_seconds.insert((task, part.key()), 1e-3);
        calibration.update_seconds.insert((task, part.key()), 1e-2);
        let learners = |concurrent_updates| Work {
            parts: vec![part.clone()],
            acting: vec![(0, 2_000.0)],
            updates: vec![(0, 100.0); 4],
            concurrent_updates,
        };
        // 2 s of acting, then four learners of 1 s each.
        let on = |threads, concurrent| price(&learners(concurrent), task, &calibration, threads);
        assert_eq!([on(1, true), on(2, true), on(3, true), on(4, true)], [6.0, 4.0, 4.0, 3.0]);
        assert_eq!(on(4, false), 6.0);
        let held = |threads| Estimate {
            cells: vec![CellCost {
                variant: VariantName::of_method(algorithms::methods::MethodName::Cerl),
                low: 3.0 * 3600.0,
                high: 3.0 * 3600.0,
            }],
            threads_per_cell: threads,
            calibration: Calibration::default(),
        };
        // A cell holds every core of its threads to its end.
        assert_eq!(held(4).core_hours(), (12.0, 12.0));
        assert_eq!(held(4).wall_hours(1), (3.0, 3.0));
        assert_eq!(held(4).cells_on(64), 16);
    }

    #[test]
    fn ranges_print_once_when_their_ends_agree() {
        assert_eq!(range((12.34, 12.34)), "12.3");
        assert_eq!(range((0.5, 150.0)), "0.500–150");
    }
}
