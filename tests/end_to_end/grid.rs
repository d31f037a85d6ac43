//! The grid runner through the binary: results independent of the worker count, complete
//! cells skipped, changed configurations refused, and a run killed mid-grid resumed to the
//! same results as an uninterrupted one.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{c2hrl, names, result_files};

const TINY: &str = r#"
name = "tiny"
tasks = ["hopper", "swimmer"]
methods = ["td3", "ea", "c2hrl"]
seeds = [0, 1]
total_steps = 300

[eval]
episodes = 1
freq_steps = 100

[c2hrl]
iteration_steps = 100
"#;

/// Complete cells under `out` (completion markers).
fn complete_cells(out: &Path) -> usize {
    let mut count = 0;
    let mut stack = vec![out.to_owned()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.ends_with(harness::run::results::DONE_MARKER) {
                count += 1;
            }
        }
    }
    count
}

fn write_experiment(dir: &Path, text: &str) -> String {
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn results_do_not_depend_on_the_number_of_workers_and_reruns_skip_complete_cells() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_experiment(dir.path(), TINY);
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    for (out, jobs) in [(&one, "1"), (&two, "2")] {
        let output = c2hrl(&["run", &file, "--jobs", jobs, "--out", out.to_str().unwrap()]);
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        assert!(
            String::from_utf8_lossy(&output.stdout)
                .contains("12 cells ran, 0 were already complete, 0 failed")
        );
    }
    // Byte for byte, as `sha256sum` compares them: every file of every cell (curve, policy,
    // diagnostics; C2HRL's iteration log and pool policies).
    let (a, b) = (result_files(&one), result_files(&two));
    let count = |suffix: &str| names(&a).iter().filter(|n| n.ends_with(suffix)).count();
    assert_eq!((count("/curve.parquet"), count("/policy.safetensors")), (12, 12), "{:?}", names(&a));
    assert_eq!((count("/iterations.parquet"), count("-sac.safetensors")), (4, 4), "{:?}", names(&a));
    assert_eq!(names(&a), names(&b));
    assert!(a == b, "result files differ between --jobs 1 and --jobs 2");
    let again = c2hrl(&["run", &file, "--jobs", "2", "--out", two.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("0 cells ran, 12 were already complete"));
    let status = c2hrl(&["status", &file, "--out", two.to_str().unwrap()]);
    let status = String::from_utf8_lossy(&status.stdout).into_owned();
    assert!(
        status.contains("12 cells: 12 done, 0 running, 0 interrupted, 0 failed, 0 stale, 0 damaged, 0 to do"),
        "{status}"
    );
}

#[test]
fn a_changed_configuration_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let small = TINY
        .replace("methods = [\"td3\", \"ea\", \"c2hrl\"]", "methods = [\"ea\"]")
        .replace("seeds = [0, 1]", "seeds = [0]");
    let file = write_experiment(dir.path(), &small);
    assert!(c2hrl(&["run", &file, "--out", out.to_str().unwrap()]).status.success());
    let file = write_experiment(dir.path(), &small.replace("total_steps = 300", "total_steps = 400"));
    let refused = c2hrl(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("another configuration") && err.contains("--force"), "{err}");
    assert!(c2hrl(&["run", &file, "--out", out.to_str().unwrap(), "--force"]).status.success());
}

/// A real SIGKILL in the middle of a grid, then the same command again: the final results
/// equal those of an uninterrupted run, bit for bit.
#[test]
fn a_killed_run_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_experiment(dir.path(), TINY);
    let (whole, killed) = (dir.path().join("whole"), dir.path().join("killed"));
    assert!(c2hrl(&["run", &file, "--jobs", "1", "--out", whole.to_str().unwrap()]).status.success());

    let mut child = Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args(["run", &file, "--jobs", "1", "--out", killed.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once the first few cells are complete (bounded wait).
    let deadline = Instant::now() + Duration::from_secs(60);
    let done = || complete_cells(&killed);
    while Instant::now() < deadline && done() < 3 {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let completed_before = done();
    assert!((3..12).contains(&completed_before), "killed after {completed_before} cells");

    let resumed = c2hrl(&["run", &file, "--jobs", "1", "--out", killed.to_str().unwrap()]);
    assert!(resumed.status.success());
    let (resumed, whole) = (result_files(&killed), result_files(&whole));
    assert_eq!(names(&resumed), names(&whole));
    assert!(resumed == whole, "a resumed grid's result files differ from an uninterrupted one's");
}

/// A cell that fails (here: its results cannot be written, because a directory stands where
/// its curve file goes) is recorded as failed with the reason; the other cells complete; the
/// command exits non-zero with a summary; `status` shows the failure.
#[test]
fn a_failing_cell_does_not_stop_the_others_and_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let small = TINY.replace("methods = [\"td3\", \"ea\", \"c2hrl\"]", "methods = [\"ea\"]");
    let file = write_experiment(dir.path(), &small);
    let out = dir.path().join("runs");
    std::fs::create_dir_all(out.join("tiny/hopper/ea/seed1/curve.parquet")).unwrap();
    let output = c2hrl(&["run", &file, "--jobs", "2", "--out", out.to_str().unwrap()]);
    assert!(!output.status.success());
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("3 cells ran, 0 were already complete, 1 failed"), "{text}");
    assert!(text.contains("FAILED hopper ea seed 1: cannot write results"), "{text}");
    let status = String::from_utf8_lossy(&c2hrl(&["status", &file, "--out", out.to_str().unwrap()]).stdout)
        .into_owned();
    assert!(
        status.contains("4 cells: 3 done, 0 running, 0 interrupted, 1 failed")
            && status.contains("failed      hopper ea seed 1: cannot write results"),
        "{status}"
    );
}
