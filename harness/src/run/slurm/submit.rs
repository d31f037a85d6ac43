//! `c2hrl submit --slurm`: the cells that are not complete, as one job array plus a report
//! job that waits for it, written as scripts and submitted with `sbatch`, or, in a dry run,
//! shown exactly as they would be submitted.

use std::path::{Path, PathBuf};

use super::{
    ScriptPaths, SlurmError, SlurmOptions, array_script, report_script, sbatch, sbatch_available,
    write_script,
};
use crate::experiment::Experiment;
use crate::run::grid::{GridError, pending_cells};

/// What `submit` did or, in a dry run, would do.
#[derive(Debug, Clone, PartialEq)]
pub enum Submission {
    /// Every cell is complete.
    NothingToDo,
    /// The two scripts and the two commands that would submit them, in order.
    DryRun {
        scripts: Vec<(PathBuf, String)>,
        commands: Vec<String>,
    },
    Submitted {
        cells: usize,
        array_job: String,
        report_job: String,
        slurm_dir: PathBuf,
    },
}

/// The placeholder for the array's job id in a dry run's second command.
pub const ARRAY_ID: &str = "<array job id>";

/// Why `submit` stopped.
#[derive(Debug, thiserror::Error)]
pub enum SubmitError {
    #[error(transparent)]
    Grid(#[from] GridError),
    #[error(transparent)]
    Slurm(#[from] SlurmError),
    #[error("{what} {}: {source}", path.display())]
    Path { what: &'static str, path: PathBuf, source: std::io::Error },
}

/// Submits (or with `dry_run` describes) the incomplete cells of `experiment` into `out`, run
/// by `binary`. `warn` hears about a results folder compute nodes may not see.
pub fn submit(
    experiment: &Experiment,
    out: &Path,
    binary: &Path,
    options: &SlurmOptions,
    dry_run: bool,
    warn: &mut dyn FnMut(String),
) -> Result<Submission, SubmitError> {
    let (pending, _) = pending_cells(experiment, out, false)?;
    let indices: Vec<usize> =
        experiment.cells.iter().enumerate().filter(|(_, c)| pending.contains(c)).map(|(k, _)| k).collect();
    if indices.is_empty() {
        return Ok(Submission::NothingToDo);
    }
    let path_error = |what, path: &Path| {
        let path = path.to_owned();
        move |source| SubmitError::Path { what, path, source }
    };
    std::fs::create_dir_all(out).map_err(path_error("cannot create the results folder", out))?;
    let out = std::fs::canonicalize(out).map_err(path_error("cannot resolve the results folder", out))?;
    if let Some(warning) = super::shared_filesystem_warning(&out) {
        warn(warning);
    }
    let assets = crate::world::assets::assets_dir();
    let paths = ScriptPaths {
        binary: binary.to_owned(),
        experiment: std::fs::canonicalize(&experiment.path)
            .map_err(path_error("cannot find the experiment file", &experiment.path))?,
        slurm_dir: out.join(&experiment.results_name).join("slurm"),
        assets: std::fs::canonicalize(&assets)
            .map_err(path_error("cannot find the MuJoCo models (run `just setup`) in", &assets))?,
        out,
    };
    let (cells_path, report_path) =
        (paths.slurm_dir.join("cells.sbatch"), paths.slurm_dir.join("report.sbatch"));
    let cells_script = array_script(experiment, &paths, &indices, options);
    let report = report_script(experiment, &paths, options);
    let dependency = |array: &str| format!("--dependency=afterany:{array}");
    if dry_run {
        let commands = vec![
            format!("sbatch --parsable {}", cells_path.display()),
            format!("sbatch --parsable {} {}", dependency(ARRAY_ID), report_path.display()),
        ];
        return Ok(Submission::DryRun {
            scripts: vec![(cells_path, cells_script), (report_path, report)],
            commands,
        });
    }
    if !sbatch_available() {
        return Err(SlurmError::NoSbatch.into());
    }
    write_script(&cells_path, &cells_script)?;
    write_script(&report_path, &report)?;
    let array_job = sbatch(&cells_path, &[])?;
    let report_job = sbatch(&report_path, &[dependency(&array_job)])?;
    Ok(Submission::Submitted { cells: indices.len(), array_job, report_job, slurm_dir: paths.slurm_dir })
}
