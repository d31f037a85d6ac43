//! Why a report, an export, a summary of curves or of diagnostics could not be made. Each
//! message includes its cause's text; `source()` returns the cause.

use std::path::PathBuf;

use polars::prelude::PolarsError;

use super::gather::ResultFileError;
use super::report::figures::FigureError;
use crate::run::results::parquet::ReadError;
use crate::run::video::VideoError;
use crate::world::tasks::TaskError;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Building a frame or a table from the results.
    #[error("{what}: {source}")]
    Frame { what: &'static str, source: PolarsError },
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    #[error("cannot create {}: {source}", path.display())]
    CreateDir { path: PathBuf, source: std::io::Error },
    #[error("writing a table as CSV: {0}")]
    Csv(#[from] csv::Error),
    #[error(transparent)]
    Figure(#[from] FigureError),
    #[error(transparent)]
    Video(#[from] VideoError),
    /// A result file that cannot be read (the file is named).
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{cell}: {source}")]
    ResultFile { cell: String, source: ResultFileError },
    #[error("{cell}: {file} {reason}; `c2hrl run` moves it aside and reruns it")]
    Damaged { cell: String, file: String, reason: String },
    #[error("{}: not a learning curve ({source}); give a curve.parquet file or the folder that holds one", path.display())]
    NotACurve { path: PathBuf, source: PolarsError },
    #[error("{} has no evaluation{}", path.display(), if *after_step_0 { " after step 0" } else { "s" })]
    NoEvaluation { path: PathBuf, after_step_0: bool },
    /// A table the experiment lists but has no cells for.
    #[error(
        "{}: {table} needs cells of the tasks and methods it reports, and this experiment has none; remove it \
         from `report.tables`",
        path.display()
    )]
    EmptyTable { path: PathBuf, table: String },
    /// A bug: a section of the report asked for as a table.
    #[error("the {table} are a section of their own, not a table")]
    NotATable { table: String },
    #[error("cannot measure the random policy's return on {task}: {source}")]
    RandomPolicy { task: String, source: TaskError },
    #[error("the paper's Table 2 has no {task} row")]
    NoReference { task: String },
}

impl OutputError {
    /// A polars error while building `what`.
    pub fn frame(what: &'static str) -> impl Fn(PolarsError) -> Self {
        move |source| Self::Frame { what, source }
    }
}
