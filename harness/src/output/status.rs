//! `c2hrl status`: how far an experiment is, from its cell folders alone (so it works the
//! same for a local run, a run on another machine and a cluster's shared filesystem), with an
//! estimate of the time left from the throughput its cells measured.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use polars::prelude::*;

use crate::output::gather::status;
use crate::output::report::human_duration;
use crate::output::report::runs::RunKey;

/// One cell as `status` lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct CellLine {
    pub key: RunKey,
    pub status: String,
    pub env_steps_done: u64,
    pub total_steps: u64,
    /// Where an unfinished cell resumes.
    pub checkpoint_steps: Option<u64>,
    pub elapsed_seconds: f64,
    pub failure: Option<String>,
}

/// An experiment's progress.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusReport {
    pub cells: Vec<CellLine>,
    /// Environment steps per second of one cell, per method, measured on this experiment's
    /// complete and running cells.
    pub steps_per_second: BTreeMap<String, f64>,
}

impl StatusReport {
    /// Reads the `cells` frame of [`crate::output::gather`].
    pub fn from_cells(cells: &DataFrame) -> PolarsResult<Self> {
        let text = |name: &str| -> PolarsResult<Vec<Option<String>>> {
            Ok(cells.column(name)?.str()?.iter().map(|v| v.map(str::to_owned)).collect())
        };
        // A frame from before variants has only the method, which was then the variant.
        let variants = text("variant").or_else(|_| text("method"))?;
        let (tasks, statuses, failures) = (text("task")?, text("status")?, text("failure")?);
        let seeds = cells.column("seed")?.u64()?;
        let done = cells.column("env_steps_done")?.u64()?;
        let total = cells.column("total_steps")?.u64()?;
        let checkpoints = cells.column("checkpoint_steps")?.u64()?;
        let elapsed = cells.column("elapsed_seconds")?.f64()?;
        let mut lines = Vec::with_capacity(cells.height());
        for i in 0..cells.height() {
            lines.push(CellLine {
                key: RunKey {
                    task: tasks[i].clone().unwrap_or_default(),
                    variant: variants[i].clone().unwrap_or_default(),
                    seed: seeds.get(i).unwrap_or_default(),
                },
                status: statuses[i].clone().unwrap_or_default(),
                env_steps_done: done.get(i).unwrap_or_default(),
                total_steps: total.get(i).unwrap_or_default(),
                checkpoint_steps: checkpoints.get(i),
                elapsed_seconds: elapsed.get(i).unwrap_or_default(),
                failure: failures[i].clone(),
            });
        }
        let mut measured: BTreeMap<String, (f64, f64)> = BTreeMap::new();
        for line in &lines {
            let counts = line.status == status::DONE || line.status == status::RUNNING;
            if counts && line.env_steps_done > 0 && line.elapsed_seconds > 0.0 {
                let entry = measured.entry(line.key.variant.clone()).or_default();
                entry.0 += line.env_steps_done as f64;
                entry.1 += line.elapsed_seconds;
            }
        }
        let steps_per_second = measured.into_iter().map(|(m, (steps, secs))| (m, steps / secs)).collect();
        Ok(Self { cells: lines, steps_per_second })
    }

    /// How many cells are in `state`.
    #[must_use]
    pub fn count(&self, state: &str) -> usize {
        self.cells.iter().filter(|c| c.status == state).count()
    }

    /// Seconds left with `jobs` cells at a time: each unfinished cell's remaining steps at its
    /// method's measured rate (or the mean rate of all methods, if its own was not measured).
    /// `None` before any cell has measured a rate.
    #[must_use]
    pub fn seconds_left(&self, jobs: usize) -> Option<f64> {
        if self.steps_per_second.is_empty() {
            return None;
        }
        let fallback = self.steps_per_second.values().sum::<f64>() / self.steps_per_second.len() as f64;
        let work: f64 = self
            .cells
            .iter()
            .filter(|c| c.status != status::DONE)
            .map(|c| {
                let rate = self.steps_per_second.get(&c.key.variant).copied().unwrap_or(fallback);
                // An interrupted cell resumes from its checkpoint, not from where it stopped.
                let done = if c.status == status::INTERRUPTED {
                    c.checkpoint_steps.unwrap_or(0)
                } else {
                    c.env_steps_done
                };
                c.total_steps.saturating_sub(done) as f64 / rate
            })
            .sum();
        Some(work / jobs.max(1) as f64)
    }

    /// The text `c2hrl status` prints.
    #[must_use]
    pub fn render(&self, jobs: usize) -> String {
        let mut text = String::new();
        let states = [
            status::DONE,
            status::RUNNING,
            status::INTERRUPTED,
            status::FAILED,
            status::STALE,
            status::DAMAGED,
            status::TO_DO,
        ];
        let counts: Vec<String> = states.iter().map(|s| format!("{} {s}", self.count(s))).collect();
        let steps: u64 = self.cells.iter().map(|c| c.env_steps_done).sum();
        let budget: u64 = self.cells.iter().map(|c| c.total_steps).sum();
        let _ = writeln!(text, "{} cells: {}", self.cells.len(), counts.join(", "));
        let _ = writeln!(
            text,
            "env steps: {steps} of {budget} ({:.1}%)",
            100.0 * steps as f64 / budget.max(1) as f64
        );
        for c in &self.cells {
            let label = c.key.to_string();
            match c.status.as_str() {
                s if s == status::RUNNING || s == status::INTERRUPTED => {
                    let checkpoint = c.checkpoint_steps.map_or_else(
                        || "no checkpoint yet".to_owned(),
                        |k| format!("checkpoint at step {k}"),
                    );
                    let _ = writeln!(
                        text,
                        "  {s:<11} {label}: {} of {} steps after {:.0} s, {checkpoint}",
                        c.env_steps_done, c.total_steps, c.elapsed_seconds
                    );
                }
                s if s == status::FAILED || s == status::STALE || s == status::DAMAGED => {
                    let _ = writeln!(
                        text,
                        "  {s:<11} {label}: {}",
                        c.failure.as_deref().unwrap_or("(no reason)")
                    );
                }
                _ => {}
            }
        }
        if !self.steps_per_second.is_empty() {
            let rates: Vec<String> =
                self.steps_per_second.iter().map(|(m, r)| format!("{m} {r:.0}")).collect();
            let _ = writeln!(text, "measured env steps/s per cell: {}", rates.join(", "));
        }
        match self.seconds_left(jobs) {
            Some(s) if self.count(status::DONE) < self.cells.len() => {
                let _ = writeln!(text, "estimated time left with {jobs} jobs: {}", human_duration(s));
            }
            Some(_) => {}
            None => {
                let _ =
                    writeln!(text, "estimated time left: unknown until a cell has measured its throughput");
            }
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells() -> DataFrame {
        df! {
            "task" => ["hopper", "hopper", "hopper", "hopper"],
            "method" => ["td3", "td3", "sac", "sac"],
            "seed" => [0u64, 1, 0, 1],
            "status" => ["done", "running", "failed", "to do"],
            "failure" => [None, None, Some("NaN in the critic loss"), None],
            "env_steps_done" => [1_000u64, 500, 0, 0],
            "total_steps" => [1_000u64; 4],
            "checkpoint_steps" => [None, Some(400u64), None, None],
            "elapsed_seconds" => [10.0, 5.0, 3.0, 0.0],
        }
        .unwrap()
    }

    #[test]
    fn status_counts_cells_and_estimates_the_time_left_from_measured_throughput() {
        let report = StatusReport::from_cells(&cells()).unwrap();
        assert_eq!(report.steps_per_second.get("td3"), Some(&100.0), "1,500 steps in 15 s");
        assert_eq!(report.steps_per_second.get("sac"), None, "failed cells measure nothing");
        // td3 seed 1: 500 steps at 100/s; both sac cells: 1,000 steps at the fallback 100/s.
        assert_eq!(report.seconds_left(1), Some(25.0));
        assert_eq!(report.seconds_left(2), Some(12.5));
        let text = report.render(2);
        assert!(text.contains("4 cells: 1 done, 1 running, 0 interrupted, 1 failed"), "{text}");
        assert!(text.contains("failed      hopper sac seed 0: NaN in the critic loss"), "{text}");
        assert!(
            text.contains(
                "running     hopper td3 seed 1: 500 of 1000 steps after 5 s, checkpoint at step 400"
            ),
            "{text}"
        );
        assert!(text.contains("estimated time left with 2 jobs: 13 s"), "{text}");
    }

    #[test]
    fn durations_read_like_a_person_would_say_them() {
        assert_eq!(human_duration(40.2), "40 s");
        assert_eq!(human_duration(750.0), "12 min");
        assert_eq!(human_duration(11_100.0), "3 h 05 min");
    }
}
