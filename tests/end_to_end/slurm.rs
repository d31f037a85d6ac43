//! `c2hrl submit --slurm` against a real SLURM: a single-node cluster on 127.0.0.1 brought up
//! by scripts/slurm-local.sh (Debian's slurm-wlm; installed if missing). The results of the
//! job array equal, bit for bit, a local run of the same experiment; a cancelled array task
//! is the only cell a resubmission runs. Skipped, saying why, only where SLURM cannot be
//! installed (no root, no sudo).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::common::{result_files, text};

const TINY: &str = r#"
name = "tiny"
tasks = ["hopper"]
methods = ["td3", "ea", "c2hrl"]
seeds = [0, 1]
total_steps = 300

[eval]
episodes = 1
freq_steps = 100

[c2hrl]
iteration_steps = 100
"#;

/// A local SLURM that lives as long as this value.
struct LocalSlurm {
    dir: tempfile::TempDir,
}

impl LocalSlurm {
    fn script() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-local.sh")
    }

    fn start() -> Result<Self, String> {
        let dir = tempfile::tempdir().unwrap();
        let output = Command::new("bash")
            .arg(Self::script())
            .arg("start")
            .env("C2HRL_SLURM_DIR", dir.path())
            // Ports of their own, so that a SLURM the user runs on this machine is untouched.
            .env("C2HRL_SLURMCTLD_PORT", "6917")
            .env("C2HRL_SLURMD_PORT", "6918")
            .output()
            .map_err(|e| e.to_string())?;
        if output.status.success() {
            Ok(Self { dir })
        } else {
            Err(String::from_utf8_lossy(&output.stderr).into_owned())
        }
    }

    fn conf(&self) -> PathBuf {
        self.dir.path().join("slurm.conf")
    }

    fn command(&self, program: &str) -> Command {
        let mut command = Command::new(program);
        command.env("SLURM_CONF", self.conf());
        command
    }

    /// Waits (bounded) until SLURM knows no job of ours.
    fn wait_until_idle(&self, limit: Duration) {
        let deadline = Instant::now() + limit;
        loop {
            let out = self.command("squeue").args(["-h", "-o", "%i"]).output().unwrap();
            if String::from_utf8_lossy(&out.stdout).trim().is_empty() {
                return;
            }
            assert!(Instant::now() < deadline, "jobs still queued after {limit:?}");
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

impl Drop for LocalSlurm {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(Self::script())
            .arg("stop")
            .env("C2HRL_SLURM_DIR", self.dir.path())
            .output();
    }
}

fn c2hrl(slurm: &LocalSlurm, args: &[&str]) -> Output {
    slurm.command(env!("CARGO_BIN_EXE_c2hrl")).args(args).output().expect("the binary runs")
}

#[test]
fn a_slurm_job_array_gives_the_local_results_and_resubmission_runs_only_the_missing_cell() {
    let slurm = match LocalSlurm::start() {
        Ok(slurm) => slurm,
        Err(why) => {
            eprintln!(
                "SKIPPED: a local SLURM cannot be started here (needs root or sudo to install slurm-wlm): {why}"
            );
            return;
        }
    };
    let work = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let file = work.path().join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    let f = file.to_str().unwrap();

    // A partition SLURM does not have: SLURM's own message comes through.
    let rejected = c2hrl(
        &slurm,
        &["submit", f, "--slurm", "--out", work.path().join("x").to_str().unwrap(), "--partition", "nosuch"],
    );
    assert!(
        !rejected.status.success() && text(&rejected).contains("invalid partition"),
        "{}",
        text(&rejected)
    );

    let local = work.path().join("local");
    assert!(c2hrl(&slurm, &["run", f, "--jobs", "2", "--out", local.to_str().unwrap()]).status.success());

    // The whole experiment as a job array, then the report job after it.
    let cluster = work.path().join("cluster");
    let submit =
        c2hrl(&slurm, &["submit", f, "--slurm", "--out", cluster.to_str().unwrap(), "--time", "00:10:00"]);
    assert!(submit.status.success(), "{}", text(&submit));
    assert!(text(&submit).contains("submitted 6 cells as job array"), "{}", text(&submit));
    slurm.wait_until_idle(Duration::from_secs(300));
    assert!(cluster.join("tiny/report/README.md").exists(), "the report job ran after the array");
    assert!(result_files(&cluster) == result_files(&local), "SLURM and local results differ");
    let again = c2hrl(&slurm, &["submit", f, "--slurm", "--out", cluster.to_str().unwrap()]);
    assert!(text(&again).contains("every cell is complete; nothing to submit"), "{}", text(&again));

    // Cancel one array task before it can finish: only that cell is left, and resubmitting
    // runs exactly it.
    let partial = work.path().join("partial");
    let submit =
        c2hrl(&slurm, &["submit", f, "--slurm", "--out", partial.to_str().unwrap(), "--max-parallel", "1"]);
    let stdout = text(&submit);
    let array =
        stdout.split("job array ").nth(1).and_then(|s| s.split_whitespace().next()).unwrap().to_owned();
    let cancel = slurm.command("scancel").arg(format!("{array}_5")).output().unwrap();
    assert!(cancel.status.success(), "{}", text(&cancel));
    slurm.wait_until_idle(Duration::from_secs(300));
    let status = text(&c2hrl(&slurm, &["status", f, "--out", partial.to_str().unwrap()]));
    assert!(status.contains("6 cells: 5 done"), "{status}");
    let resubmit = c2hrl(&slurm, &["submit", f, "--slurm", "--out", partial.to_str().unwrap()]);
    assert!(text(&resubmit).contains("submitted 1 cells"), "{}", text(&resubmit));
    slurm.wait_until_idle(Duration::from_secs(300));
    assert!(result_files(&partial) == result_files(&local));
}

#[test]
fn submitting_without_sbatch_names_the_local_alternative() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args([
            "submit",
            file.to_str().unwrap(),
            "--slurm",
            "--out",
            dir.path().join("runs").to_str().unwrap(),
        ])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = text(&output);
    assert!(message.contains("`sbatch` is not on PATH") && message.contains("c2hrl run FILE"), "{message}");
    let dry = Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args([
            "submit",
            file.to_str().unwrap(),
            "--slurm",
            "--dry-run",
            "--out",
            dir.path().join("runs").to_str().unwrap(),
        ])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(dry.status.success() && text(&dry).contains("#SBATCH --array=0-5"), "{}", text(&dry));
    // The dry run shows exactly what would be submitted: both sbatch commands, the report's
    // dependency on the array included.
    let dry_text = text(&dry);
    let commands: Vec<&str> = dry_text.lines().filter(|l| l.starts_with("sbatch ")).collect();
    assert_eq!(commands.len(), 2, "{dry_text}");
    assert!(
        commands[0].starts_with("sbatch --parsable ") && commands[0].ends_with("cells.sbatch"),
        "{dry_text}"
    );
    assert!(
        commands[1].contains("--dependency=afterany:<array job id>")
            && commands[1].ends_with("report.sbatch"),
        "{dry_text}"
    );
}
