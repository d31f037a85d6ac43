//! A cell's learning curve and its method's log as polars frames, stored as Parquet.
//!
//! Each file starts with the cell's key columns ([`super::keys`]), then:
//! `curve.parquet`: one row per evaluation (`env_steps` u64, `mean_return` f64,
//! `episode_returns` list<f64>). `iterations.parquet`: one row per C2HRL iteration with the
//! fields of ALGORITHM.md §7.13 (`scores` is a list<f64> of every agent's U_j), without
//! the iteration's wall-clock time, which `meta.json` keeps so that this file is a function
//! of the configuration alone.
//! `generations.parquet`: one row per CERL generation (§6.6): `generation`, `total_steps`,
//! `iterations` (gradient iterations per learner), `migrated`, and the lists `allocation`
//! (the learner of each rollout slot), `slot_returns`, `fitness` (the population's, by slot),
//! `scores` (each learner's UCB score after it) and `probabilities` (the roulette's). Floats
//! are stored as IEEE doubles, so a round trip is exact to the bit.

use std::io::Cursor;
use std::path::Path;

use algorithms::agents::stats::UpdateStats;
use algorithms::evaluation::EvalPoint;
use algorithms::methods::c2hrl::IterationRecord;
use algorithms::methods::cerl::GenerationRecord;
use algorithms::methods::diagnostics::{EpisodeRow, GenerationRow, UpdateRow};
use polars::prelude::*;

use crate::files::write_atomically;

/// File name of a cell's learning curve.
pub const CURVE_FILE: &str = "curve.parquet";
/// File name of a C2HRL cell's iteration (selection) log.
pub const ITERATIONS_FILE: &str = "iterations.parquet";
/// File name of a CERL cell's generation log.
pub const GENERATIONS_FILE: &str = "generations.parquet";
/// File names of the training diagnostics: the learners' update log, every training
/// episode, every EA generation.
pub const UPDATES_FILE: &str = "updates.parquet";
pub const EPISODES_FILE: &str = "train_episodes.parquet";
pub const EA_GENERATIONS_FILE: &str = "ea_generations.parquet";

fn list_of(name: &str, rows: impl Iterator<Item = Vec<f64>>) -> Series {
    lists(name, rows, &DataType::Float64)
}

/// A list column of `rows`, whose elements are of type `element`.
fn lists<T>(name: &str, rows: impl Iterator<Item = Vec<T>>, element: &DataType) -> Series
where
    Series: NamedFrom<Vec<T>, [T]>,
{
    let lists: Vec<Series> = rows.map(|r| Series::new(PlSmallStr::EMPTY, r)).collect();
    if lists.is_empty() {
        // An empty Vec<Series> has no element type to infer; say it.
        return Series::new_empty(name.into(), &DataType::List(Box::new(element.clone())));
    }
    list_column(name, &lists)
}

/// A list column of already built rows (outside [`lists`], whose bound on `T` would hide
/// polars' constructor from lists of series).
fn list_column(name: &str, rows: &[Series]) -> Series {
    Series::new(name.into(), rows)
}

fn u64s(values: impl Iterator<Item = usize>) -> Vec<u64> {
    values.map(|v| v as u64).collect()
}

/// A learning curve as a frame.
pub fn curve_frame(curve: &[EvalPoint]) -> PolarsResult<DataFrame> {
    DataFrame::new_infer_height(vec![
        Column::new("env_steps".into(), u64s(curve.iter().map(|p| p.env_steps))),
        Column::new("mean_return".into(), curve.iter().map(|p| p.mean_return).collect::<Vec<f64>>()),
        list_of("episode_returns", curve.iter().map(|p| p.episode_returns.clone())).into(),
        lists(
            "episode_lengths",
            curve.iter().map(|p| u64s(p.episode_lengths.iter().copied())),
            &DataType::UInt64,
        )
        .into(),
    ])
}

/// C2HRL's iteration log as a frame.
pub fn iterations_frame(records: &[IterationRecord]) -> PolarsResult<DataFrame> {
    let u = |f: fn(&IterationRecord) -> usize| u64s(records.iter().map(f));
    let x = |f: fn(&IterationRecord) -> f64| records.iter().map(f).collect::<Vec<f64>>();
    DataFrame::new_infer_height(vec![
        Column::new("generation".into(), u(|r| r.generation)),
        Column::new("agent".into(), u(|r| r.agent)),
        Column::new("agent_name".into(), records.iter().map(|r| r.agent_name.as_str()).collect::<Vec<_>>()),
        Column::new("forced".into(), records.iter().map(|r| r.forced).collect::<Vec<bool>>()),
        Column::new("steps".into(), u(|r| r.steps)),
        Column::new("episodes".into(), u(|r| r.episodes)),
        Column::new("total_steps".into(), u(|r| r.total_steps)),
        Column::new("agent_steps".into(), u(|r| r.agent_steps)),
        Column::new("agent_visits".into(), u(|r| r.agent_visits)),
        Column::new("fitness".into(), x(|r| r.fitness)),
        Column::new("scaled_growth".into(), x(|r| r.scaled_growth)),
        Column::new("growth".into(), x(|r| r.growth)),
        Column::new("classic".into(), x(|r| r.classic)),
        list_of("scores", records.iter().map(|r| r.scores.clone())).into(),
        Column::new("chosen".into(), u(|r| r.chosen)),
        Column::new("shared_len".into(), u(|r| r.shared_len)),
        Column::new("high_value_len".into(), u(|r| r.high_value_len)),
        Column::new("admitted_to_high_value".into(), u(|r| r.admitted_to_high_value)),
        Column::new("high_value_batch_fraction".into(), x(|r| r.high_value_batch_fraction)),
    ])
}

/// The learners' update log (one row per learner and window) as a frame: window means of
/// the [`UpdateStats`](algorithms::agents::stats::UpdateStats) sums.
pub fn updates_frame(rows: &[UpdateRow]) -> PolarsResult<DataFrame> {
    let mean = |sum: fn(&UpdateRow) -> f64, count: fn(&UpdateRow) -> u64| -> Vec<Option<f64>> {
        rows.iter().map(|r| UpdateStats::mean(sum(r), count(r))).collect()
    };
    DataFrame::new_infer_height(vec![
        Column::new("env_steps".into(), u64s(rows.iter().map(|r| r.env_steps))),
        Column::new("agent".into(), rows.iter().map(|r| r.agent.as_str()).collect::<Vec<_>>()),
        Column::new("iterations".into(), rows.iter().map(|r| r.iterations).collect::<Vec<_>>()),
        Column::new("updates".into(), rows.iter().map(|r| r.stats.updates).collect::<Vec<_>>()),
        Column::new("critic_loss".into(), mean(|r| r.stats.critic_loss, |r| r.stats.updates)),
        Column::new("q_mean".into(), mean(|r| r.stats.q, |r| r.stats.updates)),
        Column::new("target_mean".into(), mean(|r| r.stats.target, |r| r.stats.updates)),
        Column::new("actor_updates".into(), rows.iter().map(|r| r.stats.actor_updates).collect::<Vec<_>>()),
        Column::new("actor_loss".into(), mean(|r| r.stats.actor_loss, |r| r.stats.actor_updates)),
        Column::new("entropy".into(), mean(|r| r.stats.entropy, |r| r.stats.entropy_updates)),
        Column::new("alpha".into(), mean(|r| r.stats.alpha, |r| r.stats.entropy_updates)),
    ])
}

/// Every training episode as a frame.
pub fn episodes_frame(rows: &[EpisodeRow]) -> PolarsResult<DataFrame> {
    DataFrame::new_infer_height(vec![
        Column::new("env_steps".into(), u64s(rows.iter().map(|r| r.env_steps))),
        Column::new("agent".into(), rows.iter().map(|r| r.agent.as_str()).collect::<Vec<_>>()),
        Column::new("return".into(), rows.iter().map(|r| r.episode_return).collect::<Vec<_>>()),
        Column::new("length".into(), u64s(rows.iter().map(|r| r.length))),
    ])
}

/// Every completed EA generation as a frame.
pub fn ea_generations_frame(rows: &[GenerationRow]) -> PolarsResult<DataFrame> {
    let x = |f: fn(&GenerationRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    DataFrame::new_infer_height(vec![
        Column::new("env_steps".into(), u64s(rows.iter().map(|r| r.env_steps))),
        Column::new("agent".into(), rows.iter().map(|r| r.agent.as_str()).collect::<Vec<_>>()),
        Column::new("generation".into(), rows.iter().map(|r| r.generation).collect::<Vec<_>>()),
        Column::new("best".into(), x(|r| r.best)),
        Column::new("mean".into(), x(|r| r.mean)),
        Column::new("worst".into(), x(|r| r.worst)),
    ])
}

/// CERL's generation log as a frame.
pub fn generations_frame(records: &[GenerationRecord]) -> PolarsResult<DataFrame> {
    let u = |f: fn(&GenerationRecord) -> usize| u64s(records.iter().map(f));
    let list = |name: &str, f: fn(&GenerationRecord) -> Vec<f64>| list_of(name, records.iter().map(f)).into();
    DataFrame::new_infer_height(vec![
        Column::new("generation".into(), u(|r| r.generation)),
        Column::new("total_steps".into(), u(|r| r.total_steps)),
        Column::new("iterations".into(), u(|r| r.iterations)),
        Column::new("migrated".into(), records.iter().map(|r| r.migrated).collect::<Vec<bool>>()),
        lists("allocation", records.iter().map(|r| u64s(r.allocation.iter().copied())), &DataType::UInt64)
            .into(),
        list("slot_returns", |r| r.slot_returns.clone()),
        list("fitness", |r| r.fitness.clone()),
        list("scores", |r| r.scores.clone()),
        list("probabilities", |r| r.probabilities.clone()),
    ])
}

/// Writes `frame` to `path` as Parquet, atomically.
pub fn write_parquet(path: &Path, frame: &mut DataFrame) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    ParquetWriter::new(&mut bytes).finish(frame).map_err(std::io::Error::other)?;
    write_atomically(path, &bytes)
}

/// Why a result file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {}: {source}", path.display())]
    Io { path: std::path::PathBuf, source: std::io::Error },
    #[error("{}: not a readable Parquet file: {source}", path.display())]
    Parquet { path: std::path::PathBuf, source: PolarsError },
}

/// Reads a Parquet file written by [`write_parquet`].
///
/// # Errors
/// If the file cannot be read or is not Parquet.
pub fn read_parquet(path: &Path) -> Result<DataFrame, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    ParquetReader::new(Cursor::new(bytes))
        .finish()
        .map_err(|source| ReadError::Parquet { path: path.to_owned(), source })
}

/// The learning curve stored in `frame` (the inverse of [`curve_frame`]). Curves of an older
/// c2hrl, written before episode lengths were kept, read with none.
pub fn curve_from_frame(frame: &DataFrame) -> PolarsResult<Vec<EvalPoint>> {
    let steps = frame.column("env_steps")?.u64()?;
    let means = frame.column("mean_return")?.f64()?;
    let returns = frame.column("episode_returns")?.list()?;
    let lengths = frame.column("episode_lengths").ok().map(|c| c.list()).transpose()?;
    let missing = || polars_err!(ComputeError: "a curve row has a missing value");
    let mut curve = Vec::with_capacity(frame.height());
    for (i, (s, m)) in steps.iter().zip(means.iter()).enumerate() {
        let episode_returns = returns
            .get_as_series(i)
            .ok_or_else(missing)?
            .f64()?
            .iter()
            .map(|v| v.ok_or_else(missing))
            .collect::<PolarsResult<_>>()?;
        let episode_lengths = match lengths {
            Some(lengths) => lengths
                .get_as_series(i)
                .ok_or_else(missing)?
                .u64()?
                .iter()
                .map(|v| v.map(|v| v as usize).ok_or_else(missing))
                .collect::<PolarsResult<_>>()?,
            None => Vec::new(),
        };
        curve.push(EvalPoint {
            env_steps: s.ok_or_else(missing)? as usize,
            mean_return: m.ok_or_else(missing)?,
            episode_returns,
            episode_lengths,
        });
    }
    Ok(curve)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_round_trips_through_parquet_to_the_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(CURVE_FILE);
        let curve = vec![
            EvalPoint {
                env_steps: 0,
                mean_return: -0.1 + 0.2,
                episode_returns: vec![0.1, 1.0 / 3.0],
                episode_lengths: vec![1000, 1000],
            },
            EvalPoint {
                env_steps: 10_000,
                mean_return: 1234.5,
                episode_returns: vec![1e-300, -7.0],
                episode_lengths: vec![17, 1000],
            },
        ];
        write_parquet(&path, &mut curve_frame(&curve).unwrap()).unwrap();
        assert_eq!(curve_from_frame(&read_parquet(&path).unwrap()).unwrap(), curve);
        assert!(curve_from_frame(&curve_frame(&[]).unwrap()).unwrap().is_empty());
    }

    #[test]
    fn an_iteration_log_keeps_every_field() {
        let record = IterationRecord {
            generation: 3,
            agent: 1,
            agent_name: "sac".into(),
            forced: false,
            steps: 1_002,
            episodes: 4,
            total_steps: 31_000,
            agent_steps: 9_000,
            agent_visits: 12,
            fitness: 812.25,
            scaled_growth: 0.5,
            growth: 12.0,
            classic: 800.0,
            scores: vec![1.0, 2.5, f64::NEG_INFINITY],
            chosen: 1,
            shared_len: 31_000,
            high_value_len: 200,
            admitted_to_high_value: 7,
            high_value_batch_fraction: 0.3,
            wall_seconds: 4.5,
        };
        let frame = iterations_frame(&[record.clone(), record]).unwrap();
        assert_eq!(frame.shape(), (2, 19));
        assert!(frame.column("wall_seconds").is_err(), "measured time is not a result");
        let scores = frame.column("scores").unwrap().list().unwrap().get_as_series(0).unwrap();
        assert_eq!(scores.f64().unwrap().get(2), Some(f64::NEG_INFINITY));
        assert_eq!(frame.column("agent_name").unwrap().str().unwrap().get(1), Some("sac"));
    }

    #[test]
    fn a_generation_log_keeps_every_field_with_integer_allocations() {
        let record = GenerationRecord {
            generation: 2,
            total_steps: 8_000,
            allocation: vec![0, 3, 1],
            slot_returns: vec![-5.5, 10.0, 0.25],
            fitness: vec![1.0, f64::NEG_INFINITY],
            iterations: 400,
            migrated: true,
            scores: vec![0.5, 1.5, 2.5, 3.5],
            probabilities: vec![0.1, 0.2, 0.3, 0.4],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(GENERATIONS_FILE);
        write_parquet(&path, &mut generations_frame(&[record.clone(), record]).unwrap()).unwrap();
        let frame = read_parquet(&path).unwrap();
        assert_eq!(frame.shape(), (2, 9));
        let allocation = frame.column("allocation").unwrap().list().unwrap().get_as_series(1).unwrap();
        assert_eq!(allocation.u64().unwrap().into_no_null_iter().collect::<Vec<_>>(), vec![0, 3, 1]);
        let fitness = frame.column("fitness").unwrap().list().unwrap().get_as_series(0).unwrap();
        assert_eq!(fitness.f64().unwrap().get(1), Some(f64::NEG_INFINITY));
        assert_eq!(frame.column("migrated").unwrap().bool().unwrap().get(0), Some(true));
        assert_eq!(generations_frame(&[]).unwrap().height(), 0);
    }
}
