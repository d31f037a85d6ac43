//! Everything an experiment's cell folders hold, as polars frames in tidy long format: what
//! `status` and the reports read. Every cell of the experiment has a row in `cells`, complete
//! or not, so nothing built from these frames can be silently incomplete.

use std::path::Path;

use polars::prelude::*;

use crate::experiment::{Cell, Experiment};
use crate::run::results::keys::{CellKeys, KEY_COLUMNS, KeyError};
use crate::run::results::parquet::{self, CURVE_FILE, ITERATIONS_FILE, ReadError, read_parquet};
use crate::run::results::{CellState, cell_dir, cell_state, read_meta, stale_difference};

/// A cell's state as `cells.status` spells it.
pub mod status {
    pub const DONE: &str = "done";
    pub const FAILED: &str = "failed";
    pub const RUNNING: &str = "running";
    /// Started, not finished, and its process is gone (a kill, a closed lid, a time limit).
    pub const INTERRUPTED: &str = "interrupted";
    /// Complete, but from another configuration of the cell (refused by `run` unless forced).
    pub const STALE: &str = "stale";
    /// Marked complete, but a result file is missing, changed or unreadable (`run` moves the
    /// folder aside and reruns the cell).
    pub const DAMAGED: &str = "damaged";
    pub const TO_DO: &str = "to do";
}

/// An experiment's results.
#[derive(Debug, Clone)]
pub struct Gathered {
    /// One row per cell: task, method, seed, status, failure, env_steps_done, total_steps,
    /// checkpoint_steps (the newest checkpoint of an unfinished cell: where it resumes),
    /// elapsed_seconds, started_unix, updated_unix (heartbeat or end), git_commit.
    pub cells: DataFrame,
    /// One row per evaluation of a complete cell: task, method, seed, env_steps, mean_return,
    /// episode_returns (list).
    pub curves: DataFrame,
    /// One row per C2HRL iteration of a complete C2HRL-family cell: task, method, seed and
    /// the fields of §7.13.
    pub selections: DataFrame,
}

/// One cell's row of `cells`.
struct CellRow {
    status: &'static str,
    failure: Option<String>,
    env_steps_done: u64,
    checkpoint_steps: Option<u64>,
    elapsed_seconds: f64,
    started_unix: u64,
    updated_unix: u64,
    git_commit: Option<String>,
    /// The hash of the configuration a finished cell ran with.
    config_hash: Option<String>,
}

fn cell_row(experiment: &Experiment, cell: &Cell, dir: &Path) -> CellRow {
    let meta = read_meta(dir);
    let checkpoint_steps = crate::run::checkpoint::newest_step(dir).map(|s| s as u64);
    let finished = |status, failure| {
        let meta = meta.as_ref();
        CellRow {
            status,
            failure,
            env_steps_done: if status == status::DONE { experiment.total_steps as u64 } else { 0 },
            checkpoint_steps: None,
            elapsed_seconds: meta.map_or(0.0, |m| m.wall_seconds),
            started_unix: meta.map_or(0, |m| m.started_unix),
            updated_unix: meta.map_or(0, |m| m.finished_unix),
            git_commit: meta.map(|m| m.git_commit.clone()),
            config_hash: meta.map(|m| m.config_hash.clone()),
        }
    };
    let resolved = experiment.resolved(cell);
    match cell_state(dir) {
        state if state.complete_for(resolved) => finished(status::DONE, None),
        CellState::Done { .. } => finished(status::STALE, Some(stale_difference(meta.as_ref(), resolved))),
        CellState::Damaged { file, reason } => finished(status::DAMAGED, Some(format!("{file} {reason}"))),
        CellState::Failed { reason } => {
            CellRow { checkpoint_steps, ..finished(status::FAILED, Some(reason)) }
        }
        CellState::InProgress(p) => CellRow {
            status: if p.writer_alive() == Some(false) { status::INTERRUPTED } else { status::RUNNING },
            failure: None,
            env_steps_done: p.env_steps as u64,
            checkpoint_steps,
            elapsed_seconds: p.updated_unix.saturating_sub(p.started_unix) as f64,
            started_unix: p.started_unix,
            updated_unix: p.updated_unix,
            git_commit: None,
            config_hash: None,
        },
        // Checkpoints without a heartbeat: a run killed before its first heartbeat write.
        CellState::ToDo if checkpoint_steps.is_some() => CellRow {
            status: status::INTERRUPTED,
            failure: None,
            env_steps_done: checkpoint_steps.unwrap_or(0),
            checkpoint_steps,
            elapsed_seconds: 0.0,
            started_unix: 0,
            updated_unix: 0,
            git_commit: None,
            config_hash: None,
        },
        CellState::ToDo => CellRow {
            status: status::TO_DO,
            failure: None,
            env_steps_done: 0,
            checkpoint_steps: None,
            elapsed_seconds: 0.0,
            started_unix: 0,
            updated_unix: 0,
            git_commit: None,
            config_hash: None,
        },
    }
}

/// A verified cell's curve and (C2HRL) iteration log, with its key columns checked (or
/// added, for files of an older c2hrl, whose iteration logs also held measured time).
fn read_results(
    dir: &Path,
    keys: &CellKeys,
    cell: &Cell,
) -> Result<(DataFrame, Option<DataFrame>), ResultFileError> {
    let curve = read_keyed(dir, CURVE_FILE, keys)?;
    let log = if cell.method.c2hrl_variant().is_some() {
        Some(read_keyed(dir, ITERATIONS_FILE, keys)?)
    } else {
        None
    };
    Ok((curve, log))
}

/// The result file `name` of the cell folder `dir`, its key columns checked against `keys`
/// (or added, for a file of an older c2hrl).
pub fn read_keyed(dir: &Path, name: &str, keys: &CellKeys) -> Result<DataFrame, ResultFileError> {
    let frame = upgraded(read_parquet(&dir.join(name))?)
        .map_err(|source| ResultFileError::Columns { file: name.to_owned(), source })?;
    keys.check_or_add(frame).map_err(|source| ResultFileError::Keys { file: name.to_owned(), source })
}

/// Why a complete cell's result file cannot be used (the cell shows as damaged).
#[derive(Debug, thiserror::Error)]
pub enum ResultFileError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{file}: {source}")]
    Columns { file: String, source: PolarsError },
    #[error("{file} {source}")]
    Keys { file: String, source: KeyError },
}

/// A result file of an older c2hrl in today's columns: its iteration log without the measured
/// time it held, its curve with empty episode lengths (they were not kept).
fn upgraded(frame: DataFrame) -> PolarsResult<DataFrame> {
    let mut frame = frame.drop("wall_seconds").unwrap_or(frame);
    if frame.column("episode_returns").is_ok() && frame.column("episode_lengths").is_err() {
        let none: Vec<Series> =
            (0..frame.height()).map(|_| Series::new_empty(PlSmallStr::EMPTY, &DataType::UInt64)).collect();
        let mut lengths = Series::new("episode_lengths".into(), none);
        if frame.height() == 0 {
            lengths =
                Series::new_empty("episode_lengths".into(), &DataType::List(Box::new(DataType::UInt64)));
        }
        frame.with_column(lengths.into_column())?;
    }
    Ok(frame)
}

/// Stacks frames of one schema (`None` if there are none).
fn stack(frames: Vec<DataFrame>) -> PolarsResult<Option<DataFrame>> {
    let mut frames = frames.into_iter();
    let Some(mut all) = frames.next() else { return Ok(None) };
    for frame in frames {
        all.vstack_mut(&frame)?;
    }
    all.rechunk_mut();
    Ok(Some(all))
}

/// An empty frame with the key columns and the given (name, type) columns.
fn empty_frame(columns: &[(&str, DataType)]) -> PolarsResult<DataFrame> {
    let keys = KEY_COLUMNS.map(|k| (k, if k == "seed" { DataType::UInt64 } else { DataType::String }));
    let columns =
        keys.iter().chain(columns).map(|(name, dtype)| Column::new_empty((*name).into(), dtype)).collect();
    DataFrame::new(0, columns)
}

/// The frame of `log` (a function that builds one from records) for no cells: its columns,
/// after the key columns.
fn empty_like(log: fn() -> PolarsResult<DataFrame>) -> PolarsResult<DataFrame> {
    let frame = log()?;
    let columns: Vec<(&str, DataType)> =
        frame.columns().iter().map(|c| (c.name().as_str(), c.dtype().clone())).collect();
    empty_frame(&columns)
}

/// Gathers every cell of `experiment` from `out`: complete cells' curves and logs, every
/// cell's state. A cell whose files do not verify or do not parse is `damaged` (with the
/// file and the reason), never an error: no single cell can stop a status or a report.
pub fn gather(experiment: &Experiment, out: &Path) -> PolarsResult<Gathered> {
    gather_with(experiment, out, false)
}

/// [`gather`], with `stale` cells' results read as well (`report --allow-stale`); they keep
/// their status, so every use can say they are there.
pub fn gather_with(experiment: &Experiment, out: &Path, allow_stale: bool) -> PolarsResult<Gathered> {
    let mut rows = Vec::with_capacity(experiment.cells.len());
    let mut curves = Vec::new();
    let mut selections = Vec::new();
    for cell in &experiment.cells {
        let dir = cell_dir(out, &experiment.results_name, cell);
        let mut row = cell_row(experiment, cell, &dir);
        if row.status == status::DONE || (allow_stale && row.status == status::STALE) {
            match read_results(&dir, &CellKeys::of(experiment, cell), cell) {
                Ok((curve, log)) => {
                    curves.push(curve);
                    selections.extend(log);
                }
                Err(reason) => {
                    row.status = status::DAMAGED;
                    row.failure = Some(reason.to_string());
                }
            }
        }
        rows.push((cell, row));
    }
    let text = |f: &dyn Fn(&CellRow) -> Option<String>| rows.iter().map(|(_, r)| f(r)).collect::<Vec<_>>();
    let keys: Vec<CellKeys> = rows.iter().map(|(c, _)| CellKeys::of(experiment, c)).collect();
    let cells = DataFrame::new_infer_height(
        CellKeys::columns(&keys)
            .into_iter()
            .chain([
                Column::new("status".into(), rows.iter().map(|(_, r)| r.status).collect::<Vec<_>>()),
                Column::new("failure".into(), text(&|r| r.failure.clone())),
                Column::new(
                    "env_steps_done".into(),
                    rows.iter().map(|(_, r)| r.env_steps_done).collect::<Vec<_>>(),
                ),
                Column::new("total_steps".into(), vec![experiment.total_steps as u64; rows.len()]),
                Column::new(
                    "checkpoint_steps".into(),
                    rows.iter().map(|(_, r)| r.checkpoint_steps).collect::<Vec<_>>(),
                ),
                Column::new(
                    "elapsed_seconds".into(),
                    rows.iter().map(|(_, r)| r.elapsed_seconds).collect::<Vec<_>>(),
                ),
                Column::new(
                    "started_unix".into(),
                    rows.iter().map(|(_, r)| r.started_unix).collect::<Vec<_>>(),
                ),
                Column::new(
                    "updated_unix".into(),
                    rows.iter().map(|(_, r)| r.updated_unix).collect::<Vec<_>>(),
                ),
                Column::new("git_commit".into(), text(&|r| r.git_commit.clone())),
                Column::new("config_hash".into(), text(&|r| r.config_hash.clone())),
            ])
            .collect(),
    )?;
    let curves =
        stack(curves).and_then(|f| f.map_or_else(|| empty_like(|| parquet::curve_frame(&[])), Ok))?;
    let selections = stack(selections)
        .and_then(|f| f.map_or_else(|| empty_like(|| parquet::iterations_frame(&[])), Ok))?;
    Ok(Gathered { cells, curves, selections })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_of_an_older_c2hrl_read_in_today_s_columns() {
        let list = |v: Vec<f64>| Series::new(PlSmallStr::EMPTY, v);
        let old_curve = DataFrame::new_infer_height(vec![
            Column::new("env_steps".into(), vec![0_u64, 100]),
            Column::new("mean_return".into(), vec![1.0, 2.0]),
            Column::new("episode_returns".into(), vec![list(vec![1.0]), list(vec![2.0])]),
        ])
        .unwrap();
        let curve = upgraded(old_curve).unwrap();
        let curve = parquet::curve_from_frame(&curve).unwrap();
        assert_eq!(curve[1].episode_returns, [2.0]);
        assert!(curve[1].episode_lengths.is_empty(), "lengths were not kept then");
        let old_log = DataFrame::new_infer_height(vec![
            Column::new("generation".into(), vec![1_u64]),
            Column::new("wall_seconds".into(), vec![0.5]),
        ])
        .unwrap();
        assert_eq!(upgraded(old_log).unwrap().get_column_names(), ["generation"], "measured time is dropped");
    }
}
