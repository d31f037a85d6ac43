//! The gathered frames, read once into what the tables and figures compute from: each
//! complete run's curve and selection log, and the cells that are not complete.

use std::collections::BTreeMap;

use algorithms::evaluation::EvalPoint;
use polars::prelude::*;

use crate::output::gather::Gathered;
use crate::output::gather::status;
use crate::run::results::parquet::curve_from_frame;

/// A run's identity in the gathered frames: task, variant and seed by name (a plain
/// method's variant is the method's own name, so tables of plain methods read as before).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RunKey {
    pub task: String,
    pub variant: String,
    pub seed: u64,
}

impl RunKey {
    #[must_use]
    pub fn new(task: &str, variant: &str, seed: u64) -> Self {
        Self { task: task.to_owned(), variant: variant.to_owned(), seed }
    }

    /// Whether this is a run of `variant` on `task`.
    #[must_use]
    pub fn is(&self, task: &str, variant: &str) -> bool {
        self.task == task && self.variant == variant
    }
}

impl std::fmt::Display for RunKey {
    /// `hopper td3 seed 0`, as a cell is named everywhere else.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} seed {}", self.task, self.variant, self.seed)
    }
}

/// One C2HRL iteration, as Table 3 and the selection timeline need it.
#[derive(Debug, Clone, PartialEq)]
pub struct Iteration {
    pub agent_name: String,
    pub forced: bool,
    pub steps: u64,
    /// Environment steps of the run after this iteration.
    pub total_steps: u64,
    /// The agent's FITNESS after it (§7.8).
    pub fitness: f64,
}

impl From<&algorithms::methods::c2hrl::IterationRecord> for Iteration {
    fn from(record: &algorithms::methods::c2hrl::IterationRecord) -> Self {
        Self {
            agent_name: record.agent_name.clone(),
            forced: record.forced,
            steps: record.steps as u64,
            total_steps: record.total_steps as u64,
            fitness: record.fitness,
        }
    }
}

/// Every complete run of an experiment, and what is missing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Runs {
    pub curves: BTreeMap<RunKey, Vec<EvalPoint>>,
    pub selections: BTreeMap<RunKey, Vec<Iteration>>,
    /// Cells without a complete result, with their status.
    pub incomplete: Vec<(RunKey, String)>,
    /// Stale cells whose results are used anyway (`report --allow-stale`).
    pub stale: Vec<RunKey>,
    pub cells: usize,
}

fn strings(frame: &DataFrame, name: &str) -> PolarsResult<Vec<String>> {
    Ok(frame.column(name)?.str()?.iter().map(|v| v.unwrap_or_default().to_owned()).collect())
}

fn keys(frame: &DataFrame) -> PolarsResult<Vec<RunKey>> {
    // A frame from before variants has only the method, which was then the variant.
    let variants = strings(frame, "variant").or_else(|_| strings(frame, "method"))?;
    let tasks = strings(frame, "task")?;
    let seeds = frame.column("seed")?.u64()?;
    Ok(tasks
        .into_iter()
        .zip(variants)
        .zip(seeds.iter())
        .map(|((task, variant), seed)| RunKey { task, variant, seed: seed.unwrap_or_default() })
        .collect())
}

/// Splits `frame` into runs, keeping each run's rows in order.
fn by_run(frame: &DataFrame) -> PolarsResult<BTreeMap<RunKey, Vec<usize>>> {
    let mut rows: BTreeMap<RunKey, Vec<usize>> = BTreeMap::new();
    for (i, key) in keys(frame)?.into_iter().enumerate() {
        rows.entry(key).or_default().push(i);
    }
    Ok(rows)
}

impl Runs {
    pub fn from_gathered(gathered: &Gathered) -> PolarsResult<Self> {
        let mut curves = BTreeMap::new();
        for (key, rows) in by_run(&gathered.curves)? {
            let idx = IdxCa::from_vec("idx".into(), rows.iter().map(|&r| r as IdxSize).collect());
            curves.insert(key, curve_from_frame(&gathered.curves.take(&idx)?)?);
        }
        let s = &gathered.selections;
        let names = strings(s, "agent_name")?;
        let forced = s.column("forced")?.bool()?;
        let steps = s.column("steps")?.u64()?;
        let totals = s.column("total_steps")?.u64()?;
        let fitness = s.column("fitness")?.f64()?;
        let mut selections = BTreeMap::new();
        for (key, rows) in by_run(s)? {
            let log = rows
                .iter()
                .map(|&r| Iteration {
                    agent_name: names[r].clone(),
                    forced: forced.get(r).unwrap_or_default(),
                    steps: steps.get(r).unwrap_or_default(),
                    total_steps: totals.get(r).unwrap_or_default(),
                    fitness: fitness.get(r).unwrap_or(f64::NAN),
                })
                .collect();
            selections.insert(key, log);
        }
        let statuses = strings(&gathered.cells, "status")?;
        let (mut incomplete, mut stale) = (Vec::new(), Vec::new());
        for (key, state) in keys(&gathered.cells)?.into_iter().zip(statuses) {
            if state == status::STALE && curves.contains_key(&key) {
                stale.push(key);
            } else if state != status::DONE {
                incomplete.push((key, state));
            }
        }
        Ok(Self { curves, selections, incomplete, stale, cells: gathered.cells.height() })
    }

    /// The complete runs of `variant` on `task`, in seed order.
    pub fn of<'a>(
        &'a self,
        task: &'a str,
        variant: &'a str,
    ) -> impl Iterator<Item = (u64, &'a [EvalPoint])> + 'a {
        self.curves
            .iter()
            .filter(move |(key, _)| key.is(task, variant))
            .map(|(key, c)| (key.seed, c.as_slice()))
    }

    /// The incomplete cells among those matching `keep`, as "task method seed k (status)".
    #[must_use]
    pub fn incomplete_where(&self, keep: impl Fn(&RunKey) -> bool) -> Vec<String> {
        self.incomplete
            .iter()
            .filter(|(k, _)| keep(k))
            .map(|(key, status)| format!("{key} ({status})"))
            .collect()
    }
}
