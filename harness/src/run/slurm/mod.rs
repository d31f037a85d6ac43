//! Running an experiment as a SLURM job array: one array task per cell that is not complete,
//! each executing `c2hrl run-cell` into the shared results folder, and a report job that
//! runs once the array is over (`afterany`). SLURM is the scheduler; this module only writes
//! the scripts a person would write, submits them with `sbatch --parsable`, and reads
//! `squeue` for status.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

pub mod submit;

use crate::experiment::Experiment;

/// The sbatch options of a submission.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// `HH:MM:SS` (or any form sbatch accepts); the partition's default if `None`.
    pub time: Option<String>,
    pub mem: Option<String>,
    /// Also each cell's `--threads-per-cell`: a cell uses the cores it is given.
    pub cpus_per_task: usize,
    /// At most this many array tasks at once (`--array=…%N`).
    pub max_parallel: Option<usize>,
    /// Extra `#SBATCH` lines, as given (`--account=lab`, `--qos=short`).
    pub sbatch_args: Vec<String>,
}

/// Why a submission did not happen.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error(
        "`sbatch` is not on PATH: this machine cannot submit SLURM jobs. Submit from the cluster's login node, or \
         run the experiment here with `c2hrl run FILE --profile P`"
    )]
    NoSbatch,
    #[error("sbatch refused {}: {message}", script.display())]
    Rejected { script: PathBuf, message: String },
    #[error("cannot write {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
}

/// `0-3,7,9-10` (+ `%N`): SLURM's compact form of a sorted list of array indices.
#[must_use]
pub fn array_spec(indices: &[usize], max_parallel: Option<usize>) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        while i + 1 < indices.len() && indices[i + 1] == indices[i] + 1 {
            i += 1;
        }
        parts.push(if indices[i] == start { start.to_string() } else { format!("{start}-{}", indices[i]) });
        i += 1;
    }
    let mut spec = parts.join(",");
    if let Some(n) = max_parallel {
        let _ = write!(spec, "%{n}");
    }
    spec
}

/// Shell-quotes `s` for a script line.
fn quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-=:,+@%".contains(c)) {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Everything both scripts start with.
fn header(job: &str, log: &Path, options: &SlurmOptions, what: &str) -> String {
    let mut text = format!(
        "#!/bin/bash\n# {what}\n# Written by `c2hrl submit --slurm`; edit the #SBATCH lines for your site.\n"
    );
    let _ = writeln!(text, "#SBATCH --job-name={job}");
    let _ = writeln!(text, "#SBATCH --output={}", log.display());
    let _ = writeln!(text, "#SBATCH --cpus-per-task={}", options.cpus_per_task.max(1));
    for (key, value) in [("partition", &options.partition), ("time", &options.time), ("mem", &options.mem)] {
        if let Some(v) = value {
            let _ = writeln!(text, "#SBATCH --{key}={v}");
        }
    }
    for arg in &options.sbatch_args {
        let _ = writeln!(text, "#SBATCH {arg}");
    }
    text
}

/// Paths the scripts use: the binary, the experiment file and the results folder, absolute
/// (array tasks start in another working directory, on another machine).
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptPaths {
    pub binary: PathBuf,
    pub experiment: PathBuf,
    pub out: PathBuf,
    /// Where the scripts and the per-task logs go.
    pub slurm_dir: PathBuf,
    /// The MuJoCo models (`C2HRL_ASSETS_DIR` of every task).
    pub assets: PathBuf,
}

/// The job-array script: task `$SLURM_ARRAY_TASK_ID` runs that cell.
#[must_use]
pub fn array_script(
    experiment: &Experiment,
    paths: &ScriptPaths,
    indices: &[usize],
    options: &SlurmOptions,
) -> String {
    let job = format!("c2hrl-{}", experiment.results_name);
    let what = format!(
        "{}: {} of its {} cells (profile {}), one array task per cell not yet complete.",
        experiment.name,
        indices.len(),
        experiment.cells.len(),
        experiment.profile
    );
    let mut text = header(&job, &paths.slurm_dir.join("cell-%a.log"), options, &what);
    let _ = writeln!(text, "#SBATCH --array={}", array_spec(indices, options.max_parallel));
    // SIGTERM two minutes before the time limit: the cell writes a checkpoint and exits (B:
    // signals the batch shell, which `exec` below makes the c2hrl process); resubmitting the
    // experiment resumes it from there.
    let _ = writeln!(text, "#SBATCH --signal=B:TERM@120");
    let _ = writeln!(text, "\nset -euo pipefail\n# Site setup (modules, environments) goes here.\n");
    let _ = writeln!(
        text,
        "export {}={}",
        crate::world::assets::ASSETS_DIR_VAR,
        quote(&paths.assets.display().to_string())
    );
    let _ = writeln!(
        text,
        "exec {} run-cell {} --profile {} --out {} --threads-per-cell {} --cell \"$SLURM_ARRAY_TASK_ID\"",
        quote(&paths.binary.display().to_string()),
        quote(&paths.experiment.display().to_string()),
        quote(&experiment.profile),
        quote(&paths.out.display().to_string()),
        options.cpus_per_task.max(1)
    );
    text
}

/// The report job's script (runs after the array, whatever its tasks' exit codes).
#[must_use]
pub fn report_script(experiment: &Experiment, paths: &ScriptPaths, options: &SlurmOptions) -> String {
    let job = format!("c2hrl-{}-report", experiment.results_name);
    let what = format!("{}: the report, after the cells' job array.", experiment.name);
    let options = SlurmOptions { time: Some("00:30:00".into()), max_parallel: None, ..options.clone() };
    let mut text = header(&job, &paths.slurm_dir.join("report.log"), &options, &what);
    let _ = writeln!(text, "\nset -euo pipefail\n");
    let _ = writeln!(
        text,
        "exec {} report {} --profile {} --out {} --dir {}",
        quote(&paths.binary.display().to_string()),
        quote(&paths.experiment.display().to_string()),
        quote(&experiment.profile),
        quote(&paths.out.display().to_string()),
        quote(&paths.out.join(&experiment.results_name).join("report").display().to_string())
    );
    text
}

/// Whether `sbatch` can be run here.
#[must_use]
pub fn sbatch_available() -> bool {
    Command::new("sbatch").arg("--version").output().is_ok_and(|o| o.status.success())
}

/// Submits `script` with `sbatch --parsable` (and `extra` arguments); returns the job id.
pub fn sbatch(script: &Path, extra: &[String]) -> Result<String, SlurmError> {
    let output = Command::new("sbatch").arg("--parsable").args(extra).arg(script).output().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            SlurmError::NoSbatch
        } else {
            SlurmError::Rejected { script: script.to_owned(), message: e.to_string() }
        }
    })?;
    if !output.status.success() {
        let message = String::from_utf8_lossy(&output.stderr).trim().to_owned();
        return Err(SlurmError::Rejected { script: script.to_owned(), message });
    }
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let stdout = String::from_utf8_lossy(&output.stdout);
    Ok(stdout.trim().split(';').next().unwrap_or_default().to_owned())
}

/// The array tasks of job `name` that SLURM still knows, as (index, state), from `squeue`;
/// `None` where `squeue` is not available.
#[must_use]
pub fn queued_cells(name: &str) -> Option<Vec<(usize, String)>> {
    let output = Command::new("squeue").args(["-h", "-r", "-n", name, "-o", "%K %T"]).output().ok()?;
    if !output.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&output.stdout);
    Some(
        text.lines()
            .filter_map(|l| {
                let (index, state) = l.trim().split_once(' ')?;
                Some((index.parse().ok()?, state.to_owned()))
            })
            .collect(),
    )
}

/// Writes `text` to `path` as an executable script.
pub fn write_script(path: &Path, text: &str) -> Result<(), SlurmError> {
    let io = |source| SlurmError::Io { path: path.to_owned(), source };
    crate::files::write_atomically(path, text.as_bytes()).map_err(io)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(io)?;
    }
    Ok(())
}

/// A warning if `out` looks node-local (compute nodes would not see the results).
#[must_use]
pub fn shared_filesystem_warning(out: &Path) -> Option<String> {
    let local = ["/tmp", "/var/tmp", "/dev/shm", "/scratch/local"];
    local.iter().any(|p| out.starts_with(p)).then(|| {
        format!(
            "warning: {} looks node-local; every compute node must see the results folder (put it on a shared \
             filesystem, e.g. under your home or project directory)",
            out.display()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_indices_are_written_in_slurms_compact_form() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10], Some(4)), "0-3,7,9-10%4");
        assert_eq!(array_spec(&[5], None), "5");
    }

    #[test]
    fn the_array_script_runs_one_cell_per_task_with_the_sites_options() {
        let experiment = Experiment::parse(
            "name = \"t\"\ntasks = [\"hopper\"]\nmethods = [\"td3\", \"sac\"]\nseeds = [0, 1]\ntotal_steps = 1000\n[profiles.smoke]\nscale = 0.5\n",
            Path::new("t.toml"),
            "smoke",
        )
        .unwrap();
        let paths = ScriptPaths {
            binary: "/opt/c2hrl/bin/c2hrl".into(),
            experiment: "/home/me/exp's/t.toml".into(),
            out: "/home/me/runs".into(),
            slurm_dir: "/home/me/runs/t-smoke/slurm".into(),
            assets: "/home/me/c2hrl/assets/mujoco".into(),
        };
        let options = SlurmOptions {
            partition: Some("cpu".into()),
            time: Some("02:00:00".into()),
            cpus_per_task: 1,
            max_parallel: Some(2),
            sbatch_args: vec!["--account=lab".into()],
            ..SlurmOptions::default()
        };
        let script = array_script(&experiment, &paths, &[0, 2, 3], &options);
        for line in [
            "#SBATCH --job-name=c2hrl-t-smoke",
            "#SBATCH --array=0,2-3%2",
            "#SBATCH --signal=B:TERM@120",
            "#SBATCH --partition=cpu",
            "#SBATCH --time=02:00:00",
            "#SBATCH --account=lab",
            "#SBATCH --output=/home/me/runs/t-smoke/slurm/cell-%a.log",
            "export C2HRL_ASSETS_DIR=/home/me/c2hrl/assets/mujoco",
            "exec /opt/c2hrl/bin/c2hrl run-cell '/home/me/exp'\\''s/t.toml' --profile smoke --out /home/me/runs --threads-per-cell 1 --cell \"$SLURM_ARRAY_TASK_ID\"",
        ] {
            assert!(script.lines().any(|l| l == line), "missing {line:?} in\n{script}");
        }
        assert!(script.contains("3 of its 4 cells"));
        let report = report_script(&experiment, &paths, &options);
        assert!(report.contains(" report '/home/me/exp'\\''s/t.toml' --profile smoke --out /home/me/runs --dir /home/me/runs/t-smoke/report"), "{report}");
        assert!(!report.contains("--array"));
    }

    #[test]
    fn node_local_results_folders_are_warned_about() {
        assert!(shared_filesystem_warning(Path::new("/tmp/runs")).is_some());
        assert!(shared_filesystem_warning(Path::new("/home/me/runs")).is_none());
    }
}
