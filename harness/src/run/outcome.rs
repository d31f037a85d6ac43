//! How one cell's turn ends, why a cell failed, and why a one-cell training run did not give
//! its result. Each message includes its cause's text (so that a warning line or the
//! `failure` of a `meta.json` reads whole), and `source()` returns the cause.

use std::path::PathBuf;

use crate::experiment::Cell;
use crate::run::checkpoint::ResumeError;
use crate::run::claim::ClaimError;
use crate::run::session::TrainError;

/// How one cell's turn ended.
#[derive(Debug)]
pub enum CellEnd {
    /// It was complete already, with this configuration.
    AlreadyComplete,
    /// It ran to its end and its results are written.
    Ran,
    /// It failed; its folder records why (`meta.json`'s `failure`) unless that too failed.
    Failed(CellFailure),
    /// Stopped by a signal; it resumes from its checkpoint at this step (0: none yet).
    Interrupted(usize),
    /// A stop was requested before it started.
    NotStarted,
    /// Another process has claimed it (its host and pid).
    RunningElsewhere(String),
}

/// Why a cell failed. The other cells of the run go on.
#[derive(Debug, thiserror::Error)]
pub enum CellFailure {
    #[error(transparent)]
    Claim(#[from] ClaimError),
    /// A result file was damaged, and the folder could not be moved aside to keep it.
    #[error("{file} {reason}, and the folder cannot be moved aside: {source}")]
    DamagedAndStuck { file: String, reason: String, source: std::io::Error },
    #[error("cannot start the cell's {threads} threads: {source}")]
    Threads { threads: usize, source: rayon::ThreadPoolBuildError },
    #[error(transparent)]
    Resume(#[from] ResumeError),
    /// The run could not start, or a method stopped it (a diverging learner, a NaN action).
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error("cannot save the policy of step {step}: {source}")]
    SavePolicy { step: usize, source: std::io::Error },
    #[error("cannot write results: {source}")]
    WriteResults { source: std::io::Error },
    /// A bug: the cell's code panicked (the message is the panic's).
    #[error("panicked: {0}")]
    Panicked(String),
    /// The cell failed, and writing its failure into its folder failed too.
    #[error("{failure} (and its failure could not be recorded: {source})")]
    NotRecorded { failure: Box<CellFailure>, source: std::io::Error },
}

/// Why a one-cell training run (`c2hrl train`) did not give its result.
#[derive(Debug, thiserror::Error)]
pub enum TrainInError {
    #[error("a training run is one cell; this experiment has {cells}")]
    NotOneCell { cells: usize },
    #[error("{} holds a complete run of another configuration ({difference}): choose another --out", dir.display())]
    OtherConfiguration { dir: PathBuf, difference: String },
    #[error("{} holds a complete run of {cell} already: choose another --out, or remove it to rerun", dir.display())]
    AlreadyComplete { dir: PathBuf, cell: Cell },
    #[error(transparent)]
    Failed(#[from] CellFailure),
    #[error("{}", interrupted(*checkpoint))]
    Interrupted { checkpoint: Option<usize> },
    #[error("{} is being run by {holder}", dir.display())]
    RunningElsewhere { dir: PathBuf, holder: String },
}

fn interrupted(checkpoint: Option<usize>) -> String {
    match checkpoint {
        Some(step) => format!(
            "stopped by a signal; rerun the same command to resume from its checkpoint at step {step}"
        ),
        None => "stopped by a signal before any checkpoint was kept; rerun to start again".to_owned(),
    }
}
