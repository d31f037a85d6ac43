//! `c2hrl export`: an experiment's results as tidy frames, one file each, for analysis
//! outside c2hrl (polars, pandas, R, DuckDB). Every frame starts with the cell's key
//! columns; `SCHEMA.md` at the repository root documents every column.
//!
//! - `cells`: one row per cell of the experiment, complete or not.
//! - `curves`: one row per evaluation episode of a complete cell.
//! - `selections`: one row per C2HRL iteration, each agent's score in its own column.
//! - `scores`: one row per complete cell: the statistics the tables are made of.
//! - `updates`, `train_episodes`, `ea_generations`: the training diagnostics of every
//!   complete cell (the learners' update windows, every training episode, every EA
//!   generation), as the cell folders hold them.

use std::path::{Path, PathBuf};

use polars::prelude::*;

use crate::experiment::{Cell, Experiment};
use crate::files::write_atomically;
use crate::output::error::OutputError;
use crate::output::gather::{Gathered, ResultFileError, gather_with, read_keyed, status};
use crate::output::report::runs::{RunKey, Runs};
use crate::output::report::stats::{area_under_curve, final_return, max_average_return};
use crate::run::results::cell_dir;
use crate::run::results::keys::CellKeys;
use crate::run::results::parquet::{self, write_parquet};

/// The file format of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Apache Parquet, types as `SCHEMA.md` states them.
    Parquet,
    /// Comma-separated text with a header row; floats written as the shortest decimal that
    /// reads back to the same double, missing values as empty fields.
    Csv,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Self::Parquet => "parquet",
            Self::Csv => "csv",
        }
    }
}

/// One exported frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exported {
    pub frame: &'static str,
    pub path: PathBuf,
    pub rows: usize,
}

/// Writes the frames of `experiment`'s results in `out` into `to`, one file per frame;
/// `allow_stale` exports stale cells' results too (their `cells.status` says so).
pub fn export(
    experiment: &Experiment,
    out: &Path,
    to: &Path,
    format: Format,
    allow_stale: bool,
) -> Result<Vec<Exported>, OutputError> {
    let gathered =
        gather_with(experiment, out, allow_stale).map_err(OutputError::frame("gathering the results"))?;
    let mut frames = frames(experiment, &gathered).map_err(OutputError::frame("building the export"))?;
    frames.extend(diagnostics(experiment, out, &gathered, allow_stale)?);
    std::fs::create_dir_all(to).map_err(|source| OutputError::CreateDir { path: to.to_owned(), source })?;
    let mut written = Vec::new();
    for (name, mut frame) in frames {
        let path = to.join(format!("{name}.{}", format.extension()));
        let result = match format {
            Format::Parquet => write_parquet(&path, &mut frame),
            Format::Csv => csv_bytes(&frame).and_then(|bytes| write_atomically(&path, &bytes)),
        };
        result.map_err(|source| OutputError::Write { path: path.clone(), source })?;
        written.push(Exported { frame: name, path, rows: frame.height() });
    }
    Ok(written)
}

/// The exported frames, by name.
pub fn frames(experiment: &Experiment, gathered: &Gathered) -> PolarsResult<Vec<(&'static str, DataFrame)>> {
    let runs = Runs::from_gathered(gathered)?;
    Ok(vec![
        ("cells", gathered.cells.clone()),
        ("curves", long_curves(&gathered.curves)?),
        ("selections", wide_selections(&gathered.selections)?),
        ("scores", scores(experiment, &runs)?),
    ])
}

/// The diagnostics files of every cell `gathered` found complete (verified against its
/// manifest; stale ones only if `allow_stale`), stacked per file; a file no cell has is an
/// empty frame with its columns.
fn diagnostics(
    experiment: &Experiment,
    out: &Path,
    gathered: &Gathered,
    allow_stale: bool,
) -> Result<Vec<(&'static str, DataFrame)>, OutputError> {
    let statuses = gathered
        .cells
        .column("status")
        .and_then(|c| c.str().cloned())
        .map_err(OutputError::frame("reading the cells' status"))?;
    let complete: Vec<&Cell> = experiment
        .cells
        .iter()
        .zip(statuses.iter())
        .filter(|(_, s)| *s == Some(status::DONE) || (allow_stale && *s == Some(status::STALE)))
        .map(|(c, _)| c)
        .collect();
    let empty = [
        ("updates", parquet::UPDATES_FILE, parquet::updates_frame(&[])),
        ("train_episodes", parquet::EPISODES_FILE, parquet::episodes_frame(&[])),
        ("ea_generations", parquet::EA_GENERATIONS_FILE, parquet::ea_generations_frame(&[])),
    ];
    let mut frames = Vec::new();
    for (frame, file, columns) in empty {
        let mut all = CellKeys::columns(&[]).into_iter().collect::<Vec<_>>();
        let frame_error = OutputError::frame("stacking the diagnostics");
        all.extend(columns.map_err(&frame_error)?.columns().iter().cloned());
        let mut stacked = DataFrame::new(0, all).map_err(&frame_error)?;
        for cell in &complete {
            let dir = cell_dir(out, &experiment.results_name, cell);
            if dir.join(file).exists() {
                let at = |source| OutputError::ResultFile { cell: cell.to_string(), source };
                let keyed = read_keyed(&dir, file, &CellKeys::of(experiment, cell)).map_err(at)?;
                stacked
                    .vstack_mut(&keyed)
                    .map_err(|source| at(ResultFileError::Columns { file: file.to_owned(), source }))?;
            }
        }
        stacked.rechunk_mut();
        frames.push((frame, stacked));
    }
    Ok(frames)
}

/// The key columns of `frame` (a gathered frame) at `rows`.
fn keys_at(frame: &DataFrame, rows: &[IdxSize]) -> PolarsResult<Vec<Column>> {
    let index = IdxCa::from_vec("index".into(), rows.to_vec());
    let keys = frame.select(crate::run::results::keys::KEY_COLUMNS)?;
    Ok(keys.take(&index)?.columns().to_vec())
}

/// The gathered curves (one row per evaluation, episodes in lists) as one row per episode:
/// keys, `env_steps`, `evaluation` (0-based index within the cell), `episode` (0-based),
/// `return`, `length`.
fn long_curves(curves: &DataFrame) -> PolarsResult<DataFrame> {
    let steps = curves.column("env_steps")?.u64()?;
    let returns = curves.column("episode_returns")?.list()?;
    let lengths = curves.column("episode_lengths")?.list()?;
    let seeds = curves.column("seed")?.u64()?;
    let tasks = curves.column("task")?.str()?;
    let methods = curves.column("method")?.str()?;
    let (mut rows, mut env_steps, mut evaluation, mut episode) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut episode_return, mut length) = (Vec::new(), Vec::new());
    let mut previous: Option<(Option<&str>, Option<&str>, Option<u64>)> = None;
    let mut index = 0_u64;
    for row in 0..curves.height() {
        let cell = (tasks.get(row), methods.get(row), seeds.get(row));
        index = if previous == Some(cell) { index + 1 } else { 0 };
        previous = Some(cell);
        let episode_returns = returns.get_as_series(row).map(|s| s.f64().cloned()).transpose()?;
        let episode_lengths = lengths.get_as_series(row).map(|s| s.u64().cloned()).transpose()?;
        for (k, value) in episode_returns.iter().flat_map(ChunkedArray::iter).enumerate() {
            rows.push(row as IdxSize);
            env_steps.push(steps.get(row));
            evaluation.push(index);
            episode.push(k as u64);
            episode_return.push(value);
            length.push(episode_lengths.as_ref().and_then(|l| l.get(k)));
        }
    }
    let mut columns = keys_at(curves, &rows)?;
    columns.extend([
        Column::new("env_steps".into(), env_steps),
        Column::new("evaluation".into(), evaluation),
        Column::new("episode".into(), episode),
        Column::new("return".into(), episode_return),
        Column::new("length".into(), length),
    ]);
    DataFrame::new(rows.len(), columns)
}

/// The gathered selection log with its `scores` list spread into `score_0`, `score_1`, …
/// (agent j's U_j, by the agent's index in the pool; empty beyond a run's pool size).
fn wide_selections(selections: &DataFrame) -> PolarsResult<DataFrame> {
    let scores = selections.column("scores")?.list()?;
    let rows: Vec<Vec<Option<f64>>> = (0..selections.height())
        .map(|i| {
            scores
                .get_as_series(i)
                .map(|s| s.f64().map(|v| v.iter().collect()))
                .transpose()
                .map(Option::unwrap_or_default)
        })
        .collect::<PolarsResult<_>>()?;
    let width = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut frame = selections.drop("scores")?;
    for j in 0..width {
        let column: Vec<Option<f64>> = rows.iter().map(|r| r.get(j).copied().flatten()).collect();
        frame.with_column(Column::new(format!("score_{j}").into(), column))?;
    }
    Ok(frame)
}

/// One row per complete cell: keys, `evaluations`, `final_env_steps`, `max_average_return`,
/// `final_10_mean` and `area_under_curve`.
fn scores(experiment: &Experiment, runs: &Runs) -> PolarsResult<DataFrame> {
    let mut keys = Vec::new();
    let (mut evaluations, mut last, mut best, mut finals, mut areas) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for cell in &experiment.cells {
        let key = RunKey::new(cell.task.name(), cell.variant.as_str(), cell.seed);
        let Some(curve) = runs.curves.get(&key) else { continue };
        keys.push(CellKeys::of(experiment, cell));
        evaluations.push(curve.len() as u64);
        last.push(curve.last().map(|p| p.env_steps as u64));
        best.push(max_average_return(curve));
        finals.push(final_return(curve));
        areas.push(area_under_curve(curve, experiment.total_steps));
    }
    let mut columns = CellKeys::columns(&keys);
    columns.extend([
        Column::new("evaluations".into(), evaluations),
        Column::new("final_env_steps".into(), last),
        Column::new("max_average_return".into(), best),
        Column::new("final_10_mean".into(), finals),
        Column::new("area_under_curve".into(), areas),
    ]);
    DataFrame::new(keys.len(), columns)
}

/// `frame` as CSV text (no list columns: every exported frame is flat).
fn csv_bytes(frame: &DataFrame) -> std::io::Result<Vec<u8>> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(frame.get_column_names().iter().map(|n| n.as_str()))?;
    let mut record = Vec::with_capacity(frame.width());
    for row in 0..frame.height() {
        record.clear();
        for column in frame.columns() {
            record.push(field(&column.get(row).map_err(std::io::Error::other)?)?);
        }
        writer.write_record(&record)?;
    }
    writer.into_inner().map_err(|e| std::io::Error::other(e.to_string()))
}

/// One CSV field: numbers in Rust's shortest round-trip form, missing values empty.
fn field(value: &AnyValue<'_>) -> std::io::Result<String> {
    Ok(match value {
        AnyValue::Null => String::new(),
        AnyValue::String(s) => (*s).to_owned(),
        AnyValue::StringOwned(s) => s.to_string(),
        AnyValue::Boolean(b) => b.to_string(),
        AnyValue::UInt64(v) => v.to_string(),
        AnyValue::UInt32(v) => v.to_string(),
        AnyValue::Int64(v) => v.to_string(),
        AnyValue::Int32(v) => v.to_string(),
        AnyValue::Float64(v) => v.to_string(),
        other => return Err(std::io::Error::other(format!("a {} value has no CSV form", other.dtype()))),
    })
}
