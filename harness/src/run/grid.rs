//! Running an experiment: its cells on a rayon pool, one cell per worker, each cell on its own
//! pool of `threads_per_cell` threads, so results are bit-identical whatever the number of
//! workers or threads. Complete cells are skipped on a rerun; a complete cell whose
//! configuration changed is refused unless forced; a cell that
//! fails (an error or a panic) is recorded with its reason and the others go on. A cell writes
//! checkpoints as it runs and resumes from its newest one ([`crate::run::checkpoint`]); on SIGTERM
//! or SIGINT every running cell checkpoints and the run stops, starting no new cell.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget};
use rayon::prelude::*;

use algorithms::methods::Advance;

use crate::experiment::ResolvedCell;
use crate::experiment::{Cell, Experiment};
use crate::run::checkpoint::{self, Schedule, signals};
use crate::run::claim::{self, ClaimError};
use crate::run::evaluation_taps::{EvaluationTaps, Tapped};
pub use crate::run::outcome::{CellEnd, CellFailure, TrainInError};
use crate::run::progress::ProgressObserver;
use crate::run::results::heartbeat::Heartbeat;
use crate::run::results::{self, CellState};
use crate::run::session::{Session, TrainResult};

/// How to run an experiment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOptions {
    /// Worker threads (cells in parallel); each cell has its own threads besides.
    pub jobs: usize,
    /// Where cell folders go.
    pub out: PathBuf,
    /// Rerun complete cells even if their configuration differs.
    pub force: bool,
}

/// What a run did.
#[derive(Debug, Default)]
pub struct RunSummary {
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<(Cell, CellFailure)>,
    /// Cells stopped by a signal, with the step of the checkpoint they will resume from.
    pub interrupted: Vec<(Cell, usize)>,
    /// Cells not started because a stop was requested.
    pub not_started: usize,
}

/// Why a run did not start.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    #[error(
        "{} already holds a complete result of {cell} from another configuration ({difference}); it is stale: \
         use a new experiment name, another --out, or --force to rerun it", dir.display()
    )]
    ConfigChanged { dir: PathBuf, cell: Cell, difference: String },
    #[error("cannot start {jobs} workers: {message}")]
    Pool { jobs: usize, message: String },
    #[error("{file}: there is no cell {index}; this experiment (with this profile) has cells 0 to {last}")]
    NoSuchCell { file: PathBuf, index: usize, last: usize },
}

/// Runs cell `index` of `experiment` (its position in `experiment.cells`, the order of the
/// file's lists) into the same folder layout as [`run_experiment`], unless it is complete:
/// what one task of a cluster job array executes. A cell is a pure function of the resolved
/// configuration and its index, so any executor gives the same results.
pub fn run_one(experiment: &Experiment, index: usize, out: &Path, force: bool) -> Result<CellEnd, GridError> {
    let cell = experiment.cells.get(index).ok_or_else(|| GridError::NoSuchCell {
        file: experiment.path.clone(),
        index,
        last: experiment.cells.len().saturating_sub(1),
    })?;
    let mut single = experiment.clone();
    single.cells = vec![cell.clone()];
    let (pending, _) = pending_cells(&single, out, force)?;
    if pending.is_empty() {
        return Ok(CellEnd::AlreadyComplete);
    }
    let bars = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
    Ok(match run_cell(experiment, cell, out, &bars, force, Claiming::Now) {
        CellEnd::NotStarted => CellEnd::Interrupted(
            checkpoint::newest_step(&results::cell_dir(out, &experiment.results_name, cell)).unwrap_or(0),
        ),
        end => end,
    })
}

/// The cells that still need to run, or an error if a complete one would be silently mixed
/// with a changed configuration.
pub fn pending_cells(
    experiment: &Experiment,
    out: &Path,
    force: bool,
) -> Result<(Vec<Cell>, usize), GridError> {
    let mut pending = Vec::new();
    let mut skipped = 0;
    for cell in &experiment.cells {
        let dir = results::cell_dir(out, &experiment.results_name, cell);
        let resolved = experiment.resolved(cell);
        if results::cell_state(&dir).complete_for(resolved) {
            skipped += 1;
            continue;
        }
        match stale_in(&dir, resolved) {
            Some(difference) if !force => {
                return Err(GridError::ConfigChanged { dir, cell: cell.clone(), difference });
            }
            _ => pending.push(cell.clone()),
        }
    }
    Ok((pending, skipped))
}

/// How the complete run in `dir` differs from `cell`, if `dir` holds one of another
/// configuration that `cell` does not extend: a run over it would mix or lose results.
fn stale_in(dir: &Path, cell: &ResolvedCell) -> Option<String> {
    let state = results::cell_state(dir);
    let stale = matches!(state, CellState::Done { .. }) && !state.complete_for(cell) && !extends(dir, cell);
    stale.then(|| results::stale_difference(results::read_meta(dir).as_ref(), cell))
}

/// Whether the complete cell in `dir` is `cell`'s run to a smaller budget, kept to be
/// extended: the same configuration but for the budget, a method whose schedule does not
/// depend on it, and its final state kept (`checkpoint.keep_final`).
pub(crate) fn extends(dir: &Path, cell: &ResolvedCell) -> bool {
    let Some(meta) = results::read_meta(dir) else { return false };
    let stored_budget = meta.config.get("total_steps").and_then(serde_json::Value::as_u64);
    let same_lineage = crate::experiment::lineage_of(meta.config) == cell.lineage_hash();
    let smaller = stored_budget.is_some_and(|b| (b as usize) < cell.total_steps);
    same_lineage
        && smaller
        && cell.extends().is_ok()
        && checkpoint::final_budget(dir).is_some_and(|b| Some(b as u64) == stored_budget)
}

/// Runs every pending cell of `experiment` on `options.jobs` workers.
pub fn run_experiment(experiment: &Experiment, options: &RunOptions) -> Result<RunSummary, GridError> {
    let (pending, skipped) = pending_cells(experiment, &options.out, options.force)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|e| GridError::Pool { jobs: options.jobs, message: e.to_string() })?;
    let bars = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
    let overall = bars.add(ProgressBar::new(pending.len() as u64));
    overall.set_message("cells");
    let mut outcomes: Vec<(Cell, CellEnd)> = pool.install(|| {
        pending
            .par_iter()
            .map(|cell| {
                let end = run_cell(experiment, cell, &options.out, &bars, options.force, Claiming::Now);
                overall.inc(1);
                (cell.clone(), end)
            })
            .collect()
    });
    // Cells another runner claimed: wait for each claim, then run the cell if that runner
    // did not finish it (it died or was stopped); a finished one counts as complete.
    let elsewhere: Vec<Cell> = outcomes
        .iter()
        .filter(|(_, end)| matches!(end, CellEnd::RunningElsewhere(_)))
        .map(|(c, _)| c.clone())
        .collect();
    if !elsewhere.is_empty() {
        say(&bars, &format!("waiting for {} cells that another runner is working on", elsewhere.len()));
        let waited: Vec<(Cell, CellEnd)> = pool.install(|| {
            elsewhere
                .par_iter()
                .map(|cell| {
                    (
                        cell.clone(),
                        run_cell(experiment, cell, &options.out, &bars, options.force, Claiming::Wait),
                    )
                })
                .collect()
        });
        outcomes.retain(|(_, end)| !matches!(end, CellEnd::RunningElsewhere(_)));
        outcomes.extend(waited);
    }
    overall.finish_and_clear();
    let mut summary = RunSummary { skipped, ..RunSummary::default() };
    for (cell, end) in outcomes {
        match end {
            CellEnd::Ran => summary.ran += 1,
            CellEnd::AlreadyComplete => summary.skipped += 1,
            CellEnd::Failed(reason) => summary.failed.push((cell, reason)),
            CellEnd::Interrupted(steps) => summary.interrupted.push((cell, steps)),
            CellEnd::NotStarted => summary.not_started += 1,
            // The second pass waits for every claim, so this is only a lock that could not wait.
            CellEnd::RunningElsewhere(holder) => {
                summary.failed.push((cell, CellFailure::Claim(ClaimError::Elsewhere { holder })));
            }
        }
    }
    Ok(summary)
}

/// Runs `f` on a plain thread and waits for it. Writing results calls polars, which runs on
/// its own rayon pool; a worker of *our* pool that waits for another pool keeps executing our
/// pool's jobs meanwhile (rayon's cross-pool `install`), so without this a finished cell's
/// files would reach the disk only after some other whole cell, started in the wait, ended.
fn off_the_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|scope| scope.spawn(f).join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
}

/// The threads one cell's parallel parts run on (CERL's learners' training, the EA's fitness
/// episodes). Each cell has its own, even with one thread, so that its parallel parts never
/// spread onto the workers running other cells.
///
/// # Errors
/// If the operating system refuses the threads.
pub fn cell_pool(threads: usize) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|index| format!("cell-thread-{index}"))
        .build()
}

/// Whether a cell's printed events (C2HRL's selections) name the cell: a grid's cells print
/// side by side, a training run's one cell alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Events {
    Labelled,
    Plain,
}

/// Whether a cell another process has claimed is skipped or waited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Claiming {
    Now,
    Wait,
}

/// Claims one cell and runs it into its folder under `out`, resuming from its newest
/// checkpoint if it has one; a cell found complete once claimed (another runner finished it)
/// is left as is.
fn run_cell(
    experiment: &Experiment,
    cell: &Cell,
    out: &Path,
    bars: &MultiProgress,
    force: bool,
    claiming: Claiming,
) -> CellEnd {
    let dir = results::cell_dir(out, &experiment.results_name, cell);
    run_cell_in(experiment, cell, &dir, bars, (force, claiming, Events::Labelled)).0
}

/// Runs the one cell of `experiment` into `dir` exactly as the grid runs each of its cells
/// (claimed, checkpointed and resumed, the same files and records) and returns its result:
/// `c2hrl train`, which is a grid of one cell in a folder of the user's choosing.
///
/// # Errors
/// If the cell fails, is stopped by a signal, is complete in `dir` already, or is claimed by
/// another process; the text says which.
pub fn train_in(experiment: &Experiment, dir: &Path) -> Result<TrainResult, TrainInError> {
    let [cell] = experiment.cells.as_slice() else {
        return Err(TrainInError::NotOneCell { cells: experiment.cells.len() });
    };
    // The grid's own guard: a complete run of another configuration is not run over.
    if let Some(difference) = stale_in(dir, experiment.resolved(cell)) {
        return Err(TrainInError::OtherConfiguration { dir: dir.to_owned(), difference });
    }
    let bars = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
    match run_cell_in(experiment, cell, dir, &bars, (false, Claiming::Now, Events::Plain)) {
        (CellEnd::Ran, Some(result)) => Ok(result),
        (CellEnd::AlreadyComplete, _) => {
            Err(TrainInError::AlreadyComplete { dir: dir.to_owned(), cell: cell.clone() })
        }
        (CellEnd::Failed(failure), _) => Err(failure.into()),
        (CellEnd::Interrupted(_) | CellEnd::NotStarted, _) => {
            Err(TrainInError::Interrupted { checkpoint: checkpoint::newest_step(dir) })
        }
        (CellEnd::RunningElsewhere(holder), _) => {
            Err(TrainInError::RunningElsewhere { dir: dir.to_owned(), holder })
        }
        (CellEnd::Ran, None) => unreachable!("a cell that ran has its result"),
    }
}

/// [`run_cell`] into `dir`, with the result of a cell that ran.
fn run_cell_in(
    experiment: &Experiment,
    cell: &Cell,
    dir: &Path,
    bars: &MultiProgress,
    (force, claiming, events): (bool, Claiming, Events),
) -> (CellEnd, Option<TrainResult>) {
    let stop = signals::stop_flag();
    if stop.load(std::sync::atomic::Ordering::Relaxed) {
        return (CellEnd::NotStarted, None);
    }
    let resolved = experiment.resolved(cell);
    let label = cell.to_string();
    let dir = dir.to_path_buf();
    let claimed = match claiming {
        Claiming::Now => claim::try_claim(&dir),
        Claiming::Wait => claim::wait_for(&dir),
    };
    let _claim = match claimed {
        Ok(claim) => claim,
        Err(ClaimError::Elsewhere { holder }) => return (CellEnd::RunningElsewhere(holder), None),
        Err(error) => return (CellEnd::Failed(error.into()), None),
    };
    if results::cell_state(&dir).complete_for(resolved) {
        return (CellEnd::AlreadyComplete, None);
    }
    let started = SystemTime::now();
    let mut warn = |message: String| say(bars, &format!("warning: {label}: {message}"));
    if let CellState::Damaged { file, reason } = results::cell_state(&dir) {
        // Nothing is deleted: the damaged folder is kept beside the fresh one.
        match results::move_aside(&dir) {
            Ok(kept) => warn(format!(
                "{file} {reason}; moved the folder to {} and running the cell afresh",
                kept.display()
            )),
            Err(source) => {
                return (CellEnd::Failed(CellFailure::DamagedAndStuck { file, reason, source }), None);
            }
        }
    }
    let keys = results::keys::CellKeys::of(experiment, cell);
    let training = CellTraining {
        cell: resolved,
        keys,
        dir: &dir,
        every: experiment.checkpoint_every,
        keep_final: experiment.keep_final,
        force,
        events,
    };
    let threads = experiment.threads_per_cell;
    let cell_pool = match cell_pool(threads) {
        Ok(pool) => pool,
        Err(source) => return (CellEnd::Failed(CellFailure::Threads { threads, source }), None),
    };
    // A panic inside one cell must not take the other cells down. The cell runs on its own
    // pool, entered from a plain thread: a worker of the grid's pool waiting for it would run
    // other cells meanwhile (see `off_the_pool`).
    let outcome = off_the_pool(|| {
        cell_pool.install(|| catch_unwind(AssertUnwindSafe(|| training.drive(&label, bars, stop, &mut warn))))
    });
    let failure = match outcome {
        Ok(Ok(Some(Finished { result, seconds, session }))) => {
            let mut meta = results::meta(experiment, cell, None, started);
            meta.final_agents_sha256 = Some(session.state().agents_sha256());
            meta.resumed_from.clone_from(&session.history.resumed_from);
            meta.record_timing(&result, resolved.total_steps, seconds);
            let keys = &training.keys;
            match off_the_pool(|| results::write_done(&dir, keys, resolved, &result, &meta)) {
                Ok(()) => {
                    if experiment.keep_final {
                        // The results are written; a final state that cannot be is a warning.
                        if let Err(e) = checkpoint::save_final(&dir, &session) {
                            warn(format!("cannot keep the final state for an extension: {e}"));
                        }
                    } else {
                        checkpoint::remove_all(&dir);
                    }
                    return (CellEnd::Ran, Some(result));
                }
                Err(source) => CellFailure::WriteResults { source },
            }
        }
        Ok(Ok(None)) => return (CellEnd::Interrupted(checkpoint::newest_step(&dir).unwrap_or(0)), None),
        Ok(Err(error)) => error,
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()));
            CellFailure::Panicked(message.unwrap_or_else(|| "(no message)".into()))
        }
    };
    let meta = results::meta(experiment, cell, Some(failure.to_string()), started);
    if let Err(source) = results::write_failed(&dir, &meta) {
        return (CellEnd::Failed(CellFailure::NotRecorded { failure: Box::new(failure), source }), None);
    }
    (CellEnd::Failed(failure), None)
}

/// Prints a line to stderr above the progress bars (which a hidden draw target would drop).
fn say(bars: &MultiProgress, line: &str) {
    bars.suspend(|| eprintln!("{line}"));
}

/// A cell that ran to its end: its result, the seconds it took, and its state at the budget
/// (its agents' digest and history for `meta.json`, kept with `checkpoint.keep_final`).
struct Finished {
    result: TrainResult,
    seconds: f64,
    session: Box<Session>,
}

/// One cell's training with its checkpoints.
struct CellTraining<'a> {
    cell: &'a ResolvedCell,
    keys: results::keys::CellKeys,
    dir: &'a Path,
    every: usize,
    keep_final: bool,
    force: bool,
    events: Events,
}

impl CellTraining<'_> {
    /// Resumes or starts the cell, then advances it to its end or to a stop request, writing
    /// a checkpoint at every pause; `None` if a stop request ended it (the checkpoint is on disk).
    fn drive(
        &self,
        label: &str,
        bars: &MultiProgress,
        stop: &std::sync::atomic::AtomicBool,
        warn: &mut dyn FnMut(String),
    ) -> Result<Option<Finished>, CellFailure> {
        let resumed = checkpoint::resume(self.dir, self.cell, self.force, warn)?;
        let extended = if resumed.is_none() && self.keep_final {
            checkpoint::resume_extension(self.dir, self.cell, warn)?
        } else {
            None
        };
        let mut session = if let Some(session) = resumed {
            say(bars, &format!("{label}: resuming from its checkpoint at step {}", session.env_steps()));
            session
        } else if let Some(session) = extended {
            let from = session.env_steps();
            say(bars, &format!("{label}: extending its complete run from step {from}"));
            session
        } else {
            // A fresh start: policies of evaluations an earlier, abandoned run saved are not
            // this run's.
            let _ = std::fs::remove_dir_all(self.dir.join(results::policy_file::EVALUATED_DIR));
            Session::new(self.cell)?
        };
        let mut bar = ProgressObserver::new(label, self.cell.total_steps);
        bar.attach(bars, self.events == Events::Labelled);
        let taps = EvaluationTaps::new(self.cell.policies_every_evaluation);
        let mut observer = Tapped::new(Heartbeat::new(self.dir, self.cell.total_steps, bar), &taps);
        observer.inner.resumed_at(session.env_steps(), checkpoint::newest_step(self.dir));
        let mut schedule = Tapped::new(Schedule::new(self.every, session.env_steps(), stop), &taps);
        loop {
            let advanced = session.advance(&mut observer, &mut schedule);
            if let Some(point) = taps.take() {
                // The state still holds the policy just evaluated (it paused, or it ended).
                let policies = session.state().final_policies();
                let keys = &self.keys;
                results::policy_file::save_evaluated(self.dir, keys, self.cell, &policies, &point)
                    .map_err(|source| CellFailure::SavePolicy { step: point.env_steps, source })?;
            }
            match advanced {
                Ok(Advance::Done(result)) => {
                    observer.inner.finish().finish();
                    return Ok(Some(Finished {
                        result,
                        seconds: session.seconds(),
                        session: Box::new(session),
                    }));
                }
                // Paused only to save the policy of an evaluation: go on.
                Ok(Advance::Paused) if !schedule.inner_due => {}
                Ok(Advance::Paused) => {
                    let steps = session.env_steps();
                    match checkpoint::save(self.dir, &session) {
                        Ok(_) => observer.inner.checkpointed(steps),
                        // A run that cannot checkpoint can still finish: say so, go on.
                        Err(e) => warn(format!("cannot write a checkpoint at step {steps}: {e}")),
                    }
                    if schedule.inner.stopping() {
                        // The heartbeat stays: the cell shows as interrupted, with its checkpoint
                        // (this one, or if it could not be written the newest there is).
                        observer.inner.keep().finish();
                        return Ok(None);
                    }
                }
                Err(error) => {
                    observer.inner.finish().finish();
                    return Err(error.into());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use algorithms::evaluation::EvalPoint;

    use super::*;

    /// With one worker, a cell's results are on disk before the next cell starts.
    #[test]
    fn a_cell_finishes_writing_before_the_worker_takes_the_next_cell() {
        let dir = tempfile::tempdir().unwrap();
        let events = Mutex::new(Vec::new());
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        pool.install(|| {
            (0..2).into_par_iter().for_each(|cell| {
                events.lock().unwrap().push(format!("start {cell}"));
                let path = dir.path().join(format!("{cell}.parquet"));
                let curve: Vec<_> = (0..200)
                    .map(|k| EvalPoint {
                        env_steps: k,
                        mean_return: 1.0,
                        episode_returns: vec![1.0; 5],
                        episode_lengths: vec![1000],
                    })
                    .collect();
                let mut frame = results::parquet::curve_frame(&curve).unwrap();
                off_the_pool(|| results::parquet::write_parquet(&path, &mut frame)).unwrap();
                events.lock().unwrap().push(format!("written {cell}"));
            });
        });
        let events = events.into_inner().unwrap();
        assert_eq!(events, ["start 0", "written 0", "start 1", "written 1"]);
    }
}
