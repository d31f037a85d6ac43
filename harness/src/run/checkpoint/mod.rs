//! Checkpoints: a cell interrupted at any point resumes from its newest valid
//! checkpoint and ends bit-identical to an uninterrupted run.
//!
//! A cell folder's `checkpoints/` holds `step-<env steps>.ckpt` files ([`file`] is the format).
//! One is written every `checkpoint.every_steps` environment steps and when SIGTERM or SIGINT
//! arrives ([`signals`]); after a new one is complete, all but the two newest are deleted, so
//! the previous one is still there if the newest turns out corrupt. A finished cell deletes
//! its checkpoints. Resuming tries the newest first; an unreadable one is reported and
//! skipped, never half-loaded; one from another configuration is refused.
//!
//! With `checkpoint.keep_final`, a finished cell keeps its state at its budget instead
//! (`final-<budget>.ckpt`, outside the result files): raising the experiment's `total_steps`
//! then continues the cell from there ([`resume_extension`]) where its method's schedule does
//! not depend on the budget ([`ResolvedCell::extends`]), and the longer run's result files are
//! byte-identical to a run to the larger budget from the start.

pub mod file;
pub mod signals;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use algorithms::methods::{Every, Pause};
use serde::{Deserialize, Serialize};

use crate::experiment::ResolvedCell;
use crate::run::session::TrainError;
use crate::run::session::{EnvState, History, MethodState, Session};

/// The folder of a cell's checkpoints.
pub const DIR: &str = "checkpoints";

/// `checkpoint.every_steps` when an experiment file does not set it.
pub use crate::experiment::file::DEFAULT_CHECKPOINT_EVERY_STEPS as DEFAULT_EVERY_STEPS;

/// Checkpoints kept: the newest, and the one before it as a fallback.
const KEEP: usize = 2;

/// What a checkpoint file holds. `S` is `&MethodState` when writing, `MethodState` when reading.
#[derive(Debug, Serialize, Deserialize)]
pub struct Checkpoint<S> {
    /// The cell's configuration hash ([`ResolvedCell::hash`]): a checkpoint resumes only the
    /// configuration that wrote it.
    pub config_hash: String,
    pub env_steps: usize,
    /// Where the run had resumed before, and the seconds it has taken up to this checkpoint.
    pub history: History,
    pub env: EnvState,
    pub state: S,
}

/// Why a cell could not resume.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error(transparent)]
    File(#[from] file::FileError),
    #[error(
        "{}: this checkpoint was written by another configuration of this cell (config hash {found}, \
         now {expected}); resuming it would mix two runs. Delete {} to start this cell afresh, or rerun \
         with --force", path.display(), path.parent().map_or_else(String::new, |p| p.display().to_string())
    )]
    OtherConfig { path: PathBuf, found: String, expected: String },
    #[error("cannot list {}: {source}", dir.display())]
    List { dir: PathBuf, source: std::io::Error },
}

fn final_path(cell_dir: &Path, budget: usize) -> PathBuf {
    cell_dir.join(DIR).join(format!("final-{budget:012}.ckpt"))
}

/// The budget of a complete cell's kept final state, if it has one (from its file's name).
#[must_use]
pub fn final_budget(cell_dir: &Path) -> Option<usize> {
    std::fs::read_dir(cell_dir.join(DIR)).ok()?.filter_map(Result::ok).find_map(|entry| {
        entry.file_name().to_str()?.strip_prefix("final-")?.strip_suffix(".ckpt")?.parse().ok()
    })
}

/// What a kept final state holds: a checkpoint at the budget, and the cell's lineage (its
/// configuration without the budget), so that only the same cell with a larger budget extends it.
#[derive(Debug, Serialize, Deserialize)]
pub struct FinalState<S> {
    pub lineage_hash: String,
    pub total_steps: usize,
    /// The commit of the binary that wrote it: an extension by another build mixes two
    /// builds' runs if they differ in their numbers (the regression golden file says whether).
    pub git_commit: String,
    pub checkpoint: Checkpoint<S>,
}

impl<'a> Checkpoint<&'a MethodState> {
    /// `session` as it stands: what a checkpoint file holds.
    fn of(session: &'a Session) -> Self {
        Checkpoint {
            config_hash: session.cell().hash(),
            env_steps: session.env_steps(),
            history: History {
                resumed_from: session.history.resumed_from.clone(),
                prior_seconds: session.seconds(),
            },
            env: session.env_state(),
            state: session.state(),
        }
    }
}

fn path_for(cell_dir: &Path, env_steps: usize) -> PathBuf {
    cell_dir.join(DIR).join(format!("step-{env_steps:012}.ckpt"))
}

/// The checkpoints of a cell, newest first, with their step counts (from their names).
pub fn list(cell_dir: &Path) -> Result<Vec<(usize, PathBuf)>, CheckpointError> {
    let dir = cell_dir.join(DIR);
    let entries = match std::fs::read_dir(&dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(CheckpointError::List { dir, source }),
    };
    let mut found: Vec<(usize, PathBuf)> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let name = entry.file_name().into_string().ok()?;
            let steps = name.strip_prefix("step-")?.strip_suffix(".ckpt")?.parse().ok()?;
            Some((steps, entry.path()))
        })
        .collect();
    found.sort_by_key(|&(steps, _)| std::cmp::Reverse(steps));
    Ok(found)
}

/// The step count of a cell's newest checkpoint, if it has one (for `status`).
#[must_use]
pub fn newest_step(cell_dir: &Path) -> Option<usize> {
    list(cell_dir).ok()?.first().map(|(steps, _)| *steps)
}

/// Writes `session`'s checkpoint into `cell_dir`, then prunes old ones; returns its path and size.
pub fn save(cell_dir: &Path, session: &Session) -> Result<(PathBuf, u64), CheckpointError> {
    let env_steps = session.env_steps();
    let path = path_for(cell_dir, env_steps);
    let dir = cell_dir.join(DIR);
    std::fs::create_dir_all(&dir).map_err(|source| CheckpointError::List { dir: dir.clone(), source })?;
    let size = file::write(&path, &Checkpoint::of(session))?;
    for (_, old) in list(cell_dir)?.into_iter().skip(KEEP) {
        let _ = std::fs::remove_file(old);
    }
    // A process killed mid-write leaves its partial file behind; this one is complete.
    crate::files::remove_partials(&dir);
    Ok((path, size))
}

/// Replaces a finished cell's checkpoints by its final state (`session` at its budget).
pub fn save_final(cell_dir: &Path, session: &Session) -> Result<(PathBuf, u64), CheckpointError> {
    remove_all(cell_dir);
    let dir = cell_dir.join(DIR);
    std::fs::create_dir_all(&dir).map_err(|source| CheckpointError::List { dir: dir.clone(), source })?;
    let cell = session.cell();
    let path = final_path(cell_dir, cell.total_steps);
    let kept = FinalState {
        lineage_hash: cell.lineage_hash(),
        total_steps: cell.total_steps,
        git_commit: env!("C2HRL_GIT_COMMIT").to_owned(),
        checkpoint: Checkpoint::of(session),
    };
    let size = file::write(&path, &kept)?;
    crate::files::remove_partials(&dir);
    Ok((path, size))
}

/// The session that extends `cell` from the kept final state of its run to a smaller
/// budget, or `None` if there is none. The state must be of `cell`'s lineage and its method
/// extendable; its history records the budget it was extended from. A state another build
/// wrote is passed to `warn`.
pub fn resume_extension(
    cell_dir: &Path,
    cell: &ResolvedCell,
    warn: &mut dyn FnMut(String),
) -> Result<Option<Session>, ResumeError> {
    let Some(budget) = final_budget(cell_dir) else { return Ok(None) };
    let path = final_path(cell_dir, budget);
    let kept: FinalState<MethodState> = file::read(&path).map_err(CheckpointError::from)?;
    let lineage = cell.lineage_hash();
    if kept.lineage_hash != lineage || kept.total_steps >= cell.total_steps {
        return Err(if kept.lineage_hash == lineage {
            ResumeError::KeptBudgetNotBelow { path, kept: kept.total_steps, budget: cell.total_steps }
        } else {
            ResumeError::KeptOtherCell { path }
        });
    }
    cell.extends().map_err(|source| ResumeError::NotExtension { path: path.clone(), source })?;
    let build = env!("C2HRL_GIT_COMMIT");
    if kept.git_commit != build {
        warn(format!(
            "extending a run that commit {} wrote with commit {build}; the two runs are one only if \
             both builds give the same numbers (`just regression` at both says whether)",
            kept.git_commit
        ));
    }
    let checkpoint = kept.checkpoint;
    let mut session = Session::restore(cell, checkpoint.state, &checkpoint.env)?;
    session.extend_to(cell.total_steps).map_err(|source| ResumeError::NotExtension { path, source })?;
    session.history = checkpoint.history;
    session.history.resumed_from.push(checkpoint.env_steps);
    Ok(Some(session))
}

/// The session to continue `cell` from: its newest valid checkpoint in `cell_dir`, or `None`
/// to start afresh. Unreadable checkpoints are passed to `warn` and skipped. With `force`, a
/// checkpoint of another configuration is deleted instead of refused.
pub fn resume(
    cell_dir: &Path,
    cell: &ResolvedCell,
    force: bool,
    warn: &mut dyn FnMut(String),
) -> Result<Option<Session>, ResumeError> {
    let config_hash = cell.hash();
    for (_, path) in list(cell_dir)? {
        match file::read::<Checkpoint<MethodState>>(&path) {
            Ok(checkpoint) if checkpoint.config_hash != config_hash => {
                if force {
                    remove_all(cell_dir);
                    return Ok(None);
                }
                return Err(CheckpointError::OtherConfig {
                    path,
                    found: checkpoint.config_hash,
                    expected: config_hash.clone(),
                }
                .into());
            }
            Ok(checkpoint) => {
                let mut session = Session::restore(cell, checkpoint.state, &checkpoint.env)?;
                session.history = checkpoint.history;
                session.history.resumed_from.push(checkpoint.env_steps);
                return Ok(Some(session));
            }
            Err(error) => warn(format!("skipping checkpoint {error}")),
        }
    }
    Ok(None)
}

/// Why [`resume`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error("{}: cannot extend this cell from its kept final state: {source}", path.display())]
    NotExtension { path: PathBuf, source: algorithms::methods::ExtendError },
    #[error("{}: cannot extend this cell from its kept final state: its budget {kept} is not below this cell's {budget}", path.display())]
    KeptBudgetNotBelow { path: PathBuf, kept: usize, budget: usize },
    #[error(
        "{}: cannot extend this cell from its kept final state: it is another cell's (its configuration, budget aside, differs)",
        path.display()
    )]
    KeptOtherCell { path: PathBuf },
}

/// Deletes a cell's checkpoints (it finished, or they belong to a replaced configuration).
pub fn remove_all(cell_dir: &Path) {
    let _ = std::fs::remove_dir_all(cell_dir.join(DIR));
}

/// When a cell stops to write a checkpoint: every `every` steps (0 = only on a stop request),
/// and as soon as `stop` is set.
#[derive(Debug)]
pub struct Schedule<'a> {
    every: Every,
    stop: &'a AtomicBool,
}

impl<'a> Schedule<'a> {
    /// The schedule of a run now at `env_steps`.
    #[must_use]
    pub fn new(every: usize, env_steps: usize, stop: &'a AtomicBool) -> Self {
        Self { every: Every::new(every, env_steps), stop }
    }

    /// A stop was requested.
    #[must_use]
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

impl Pause for Schedule<'_> {
    fn now(&mut self, env_steps: usize) -> bool {
        self.stopping() || self.every.now(env_steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_pauses_at_multiples_and_on_a_stop_request() {
        let stop = AtomicBool::new(false);
        let mut schedule = Schedule::new(1_000, 2_500, &stop);
        assert!(!schedule.now(2_999));
        assert!(schedule.now(3_000));
        assert!(!schedule.now(3_000), "asked again at the step it paused at, it goes on");
        assert!(!schedule.now(3_001));
        stop.store(true, Ordering::Relaxed);
        assert!(schedule.now(3_001));
        let never = AtomicBool::new(false);
        assert!(!Schedule::new(0, 5, &never).now(usize::MAX - 1));
    }

    #[test]
    fn checkpoints_are_listed_newest_first_by_their_step() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join(DIR)).unwrap();
        for steps in [900, 12_000, 3_000] {
            std::fs::write(path_for(dir.path(), steps), b"").unwrap();
        }
        std::fs::write(dir.path().join(DIR).join(".partial-step-000000013000"), b"").unwrap();
        let steps: Vec<usize> = list(dir.path()).unwrap().into_iter().map(|(s, _)| s).collect();
        assert_eq!(steps, vec![12_000, 3_000, 900], "partial files are not checkpoints");
        assert_eq!(newest_step(dir.path()), Some(12_000));
    }
}
