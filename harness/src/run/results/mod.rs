//! One folder per cell: `<out>/<experiment>/<task>/<variant>/seed<k>/` with the learning
//! curve (`curve.parquet`), C2HRL's iteration log (`iterations.parquet`) or CERL's generation
//! log (`generations.parquet`), `meta.json` (the
//! resolved cell configuration and its hash, versions, timing, status), the heartbeat of a
//! running cell (`progress.json`), and the completion marker `DONE`, written last. Every file
//! is written atomically ([`crate::files`]), so a killed run leaves each cell either complete or visibly incomplete, never half-written.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use serde::{Deserialize, Serialize};

use crate::experiment::{Cell, Experiment, ResolvedCell};
use crate::files::{sha256_hex, write_atomically};
use crate::run::session::TrainResult;

pub mod heartbeat;
pub mod keys;
pub mod manifest;
pub mod parquet;
pub mod policy_file;

use heartbeat::{Progress, unix_seconds};
use keys::CellKeys;

pub use manifest::DONE_MARKER;
use manifest::Damage;

/// What `meta.json` records about a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellMeta {
    pub experiment: String,
    pub task: String,
    pub method: String,
    /// The configuration's name (the method's own for a plain method; absent in the files
    /// of a c2hrl before variants).
    #[serde(default)]
    pub variant: String,
    pub seed: u64,
    pub profile: String,
    /// The resolved configuration this cell ran with (every hyper-parameter of every agent),
    /// and the sha256 of its canonical JSON text.
    pub config: serde_json::Value,
    pub config_hash: String,
    pub mujoco_version: String,
    pub c2hrl_version: String,
    /// The build's git commit and whether its tree had uncommitted changes ("unknown" without git).
    pub git_commit: String,
    pub git_dirty: String,
    /// sha256 of the Cargo.lock the binary was built with, and the compiler.
    pub cargo_lock_sha256: String,
    pub rustc: String,
    /// The machine's CPU model (from /proc/cpuinfo).
    pub cpu: String,
    /// The platform class the bits depend on (architecture, AVX2+FMA, glibc, libmujoco):
    /// results are bit-identical within a class. Absent in files written before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform: Option<crate::world::platform::PlatformClass>,
    /// Start and end, seconds since the Unix epoch.
    pub started_unix: u64,
    pub finished_unix: u64,
    pub status: CellStatus,
    /// Why the cell failed, if it did.
    pub failure: Option<String>,
    /// Seconds the cell took: for a resumed cell, each process's time up to the checkpoint the
    /// next one resumed from, plus the last process's.
    pub wall_seconds: f64,
    /// sha256 of the final agents (every network, target, optimiser moment and stream
    /// position): two runs with equal curves and equal digests ended in the same state.
    #[serde(default)]
    pub final_agents_sha256: Option<String>,
    /// The checkpoint steps this cell resumed from, in order (empty: it ran uninterrupted).
    #[serde(default)]
    pub resumed_from: Vec<usize>,
    /// Seconds each C2HRL iteration took, in order (empty for other methods). Measured time,
    /// kept here rather than in `iterations.parquet` so that every result file is a function
    /// of the configuration alone, byte for byte.
    #[serde(default)]
    pub iteration_wall_seconds: Vec<f64>,
    /// Throughput over the cell's wall time: environment steps per second, and gradient
    /// updates (every learner's, as the update log counts them) per second.
    #[serde(default)]
    pub env_steps_per_second: Option<f64>,
    #[serde(default)]
    pub updates_per_second: Option<f64>,
}

/// How a cell ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellStatus {
    Done,
    Failed,
}

/// The folder of `cell` under `out`: `<experiment>/<task>/<variant>/seed<k>`, where a plain
/// method's variant is the method's own name.
#[must_use]
pub fn cell_dir(out: &Path, experiment: &str, cell: &Cell) -> PathBuf {
    out.join(experiment).join(cell.task.name()).join(cell.variant.as_str()).join(format!("seed{}", cell.seed))
}

/// The state of a cell folder on disk.
#[derive(Debug, Clone, PartialEq)]
pub enum CellState {
    /// No result yet (or an incomplete one, e.g. from a killed run).
    ToDo,
    /// Complete, with the given configuration hash, every result file as written.
    Done { config_hash: String },
    /// Marked complete, but a result file is missing, changed or unreadable (`file`), or the
    /// folder was written by an older c2hrl whose marker lists no files (`file` = `DONE`).
    Damaged { file: String, reason: String },
    /// Failed before, with its reason.
    Failed { reason: String },
    /// Started and not finished: running now, or interrupted (see [`Progress::writer_alive`]).
    InProgress(Progress),
}

impl CellState {
    /// Whether this is a complete result of `cell` as it is resolved now (not stale).
    #[must_use]
    pub fn complete_for(&self, cell: &crate::experiment::ResolvedCell) -> bool {
        matches!(self, Self::Done { config_hash } if *config_hash == cell.hash())
    }
}

/// Reads the state of `dir`, checking a complete cell's files against its manifest.
#[must_use]
pub fn cell_state(dir: &Path) -> CellState {
    let meta = || read_meta(dir);
    match manifest::verify(dir) {
        Some(Ok(manifest)) => match meta() {
            Some(meta) if meta.status == CellStatus::Done => {
                CellState::Done { config_hash: manifest.config_hash }
            }
            _ => CellState::Damaged {
                file: META_FILE.into(),
                reason: "does not parse as a complete cell's metadata".into(),
            },
        },
        Some(Err(Damage::File { file, reason })) => CellState::Damaged { file, reason },
        // Complete by an older c2hrl: its hash never matches a resolved configuration's, so
        // it shows as stale (with that reason), and is rerun only when forced.
        Some(Err(Damage::OldFormat { config_hash })) => CellState::Done { config_hash },
        None => match meta() {
            Some(meta) if meta.status == CellStatus::Failed => {
                CellState::Failed { reason: meta.failure.unwrap_or_default() }
            }
            // DONE is written after meta.json: without it, a complete cell lost its marker.
            Some(meta) if meta.status == CellStatus::Done => CellState::Damaged {
                file: DONE_MARKER.into(),
                reason: format!("is missing, though {META_FILE} records a complete cell"),
            },
            _ => Progress::read(dir).map_or(CellState::ToDo, CellState::InProgress),
        },
    }
}

/// Moves a damaged cell folder aside to `<cell>.damaged-<unix seconds>`, so that the cell
/// can run afresh and nothing it held is lost; returns where it went.
pub fn move_aside(dir: &Path) -> std::io::Result<PathBuf> {
    let name = dir.file_name().map_or_else(|| "cell".into(), |n| n.to_string_lossy().into_owned());
    let now = unix_seconds(SystemTime::now());
    let mut target = dir.with_file_name(format!("{name}.damaged-{now}"));
    let mut k = 1;
    while target.exists() {
        target = dir.with_file_name(format!("{name}.damaged-{now}-{k}"));
        k += 1;
    }
    std::fs::rename(dir, &target)?;
    Ok(target)
}

/// A cell folder's metadata, if it has a readable one.
#[must_use]
pub fn read_meta(dir: &Path) -> Option<CellMeta> {
    serde_json::from_str(&std::fs::read_to_string(dir.join(META_FILE)).ok()?).ok()
}

/// Where the configuration a complete cell ran with (its `meta`, if readable) first
/// differs from `now` (`key: stored → now`), for messages about a stale cell.
#[must_use]
pub fn stale_difference(meta: Option<&CellMeta>, now: &crate::experiment::ResolvedCell) -> String {
    match meta.map(|m| &m.config) {
        Some(serde_json::Value::String(_)) => {
            "written by an older c2hrl, before cells stored their resolved configuration; rerun it with --force".into()
        }
        stored => stored
            .and_then(|stored| crate::experiment::first_difference(stored, &now.to_json()))
            .map_or_else(
                || "its configuration hash differs".into(),
                |d| format!("first difference, stored → now: {d}"),
            ),
    }
}

/// A cell's metadata file.
pub const META_FILE: &str = "meta.json";

/// The files of a complete cell that hold measured time (`meta.json`) or a digest of it
/// (`DONE`). Every other file is a function of the configuration and the binary alone: the
/// same bytes for any worker count, thread count, resume or rerun.
pub const MEASURED_FILES: [&str; 2] = [META_FILE, DONE_MARKER];

/// The Cargo.lock this binary was built with.
const CARGO_LOCK: &[u8] = include_bytes!("../../../../Cargo.lock");

/// The first "model name" of /proc/cpuinfo.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines().find_map(|l| {
                l.strip_prefix("model name").map(|rest| rest.trim_start_matches([' ', '\t', ':']).to_owned())
            })
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The metadata of a cell that ran (or tried to) from `started` until now.
#[must_use]
pub fn meta(experiment: &Experiment, cell: &Cell, failure: Option<String>, started: SystemTime) -> CellMeta {
    let resolved = experiment.resolved(cell);
    let finished = SystemTime::now();
    CellMeta {
        experiment: experiment.name.clone(),
        task: cell.task.to_string(),
        method: cell.method.to_string(),
        variant: cell.variant.to_string(),
        seed: cell.seed,
        profile: experiment.profile.clone(),
        config_hash: resolved.hash(),
        config: resolved.to_json(),
        mujoco_version: crate::world::mujoco::version_string(crate::world::mujoco::library_version()),
        c2hrl_version: env!("CARGO_PKG_VERSION").to_owned(),
        git_commit: env!("C2HRL_GIT_COMMIT").to_owned(),
        git_dirty: env!("C2HRL_GIT_DIRTY").to_owned(),
        cargo_lock_sha256: sha256_hex(CARGO_LOCK),
        rustc: env!("C2HRL_RUSTC").to_owned(),
        cpu: cpu_model(),
        platform: Some(crate::world::platform::PlatformClass::this_machine()),
        started_unix: unix_seconds(started),
        finished_unix: unix_seconds(finished),
        status: if failure.is_some() { CellStatus::Failed } else { CellStatus::Done },
        failure,
        wall_seconds: finished.duration_since(started).map_or(0.0, |d| d.as_secs_f64()),
        final_agents_sha256: None,
        resumed_from: Vec::new(),
        iteration_wall_seconds: Vec::new(),
        env_steps_per_second: None,
        updates_per_second: None,
    }
}

/// Writes a finished cell of `cell`: curve, iteration log, policies, metadata, then the
/// completion marker. Every Parquet file starts with the cell's `keys`.
pub fn write_done(
    dir: &Path,
    keys: &CellKeys,
    cell: &ResolvedCell,
    result: &TrainResult,
    meta: &CellMeta,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let _ = std::fs::remove_file(dir.join(DONE_MARKER));
    let write = |name: &str, frame: polars::prelude::PolarsResult<polars::prelude::DataFrame>| {
        let mut frame = frame.and_then(|f| keys.prepend(f)).map_err(std::io::Error::other)?;
        parquet::write_parquet(&dir.join(name), &mut frame)
    };
    write(parquet::CURVE_FILE, parquet::curve_frame(&result.curve))?;
    if !result.iterations.is_empty() {
        write(parquet::ITERATIONS_FILE, parquet::iterations_frame(&result.iterations))?;
    }
    if !result.generations.is_empty() {
        write(parquet::GENERATIONS_FILE, parquet::generations_frame(&result.generations))?;
    }
    let diagnostics = &result.diagnostics;
    let mut logged = Vec::new();
    for (name, rows, frame) in [
        (parquet::UPDATES_FILE, diagnostics.updates.len(), parquet::updates_frame(&diagnostics.updates)),
        (parquet::EPISODES_FILE, diagnostics.episodes.len(), parquet::episodes_frame(&diagnostics.episodes)),
        (
            parquet::EA_GENERATIONS_FILE,
            diagnostics.generations.len(),
            parquet::ea_generations_frame(&diagnostics.generations),
        ),
    ] {
        if rows > 0 {
            write(name, frame)?;
            logged.push(name);
        }
    }
    let policies = if cell.policies_final {
        policy_file::save_all(dir, keys, cell, result)?
    } else {
        policy_file::evaluated_files(dir)?
    };
    write_meta(dir, meta)?;
    // A process killed while writing this folder's files (before a resume) left its partial
    // files behind; a complete cell holds only its results.
    crate::files::remove_partials(dir);
    let logs = [
        (!result.iterations.is_empty()).then_some(parquet::ITERATIONS_FILE),
        (!result.generations.is_empty()).then_some(parquet::GENERATIONS_FILE),
    ];
    let files: Vec<&str> = [parquet::CURVE_FILE, META_FILE]
        .into_iter()
        .chain(logs.into_iter().flatten())
        .chain(logged)
        .chain(policies.iter().map(String::as_str))
        .collect();
    manifest::write(dir, &meta.config_hash, &files)
}

impl CellMeta {
    /// Records what `result` measured and took: per-iteration times, throughput over
    /// `wall_seconds`.
    pub fn record_timing(&mut self, result: &TrainResult, total_steps: usize, wall_seconds: f64) {
        self.wall_seconds = wall_seconds;
        self.iteration_wall_seconds = result.iterations.iter().map(|r| r.wall_seconds).collect();
        let per_second = |count: f64| (wall_seconds > 0.0).then(|| count / wall_seconds);
        self.env_steps_per_second = per_second(total_steps as f64);
        let updates: u64 = result.diagnostics.updates.iter().map(|r| r.stats.updates).sum();
        self.updates_per_second = per_second(updates as f64).filter(|_| updates > 0);
    }
}

/// Records a failed cell (no completion marker, so a rerun tries it again).
pub fn write_failed(dir: &Path, meta: &CellMeta) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let _ = std::fs::remove_file(dir.join(DONE_MARKER));
    write_meta(dir, meta)
}

fn write_meta(dir: &Path, meta: &CellMeta) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(meta).map_err(std::io::Error::other)?;
    write_atomically(&dir.join(META_FILE), text.as_bytes())
}
