//! Checkpoints through the binary, with real processes: for every method a cell
//! killed with SIGKILL at a random step resumes and ends bit-identical to an uninterrupted run
//! (curve, C2HRL selection log, final agents); SIGTERM makes every running cell checkpoint and
//! the run exit 75; a corrupt or truncated newest checkpoint falls back to the previous one
//! with a warning naming it; a checkpoint of another configuration is refused.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};

use crate::common::{METHODS, c2hrl, names, result_files, spawn, text};

/// Every method on Hopper, 2,000 steps with small networks (about 25 s for all seven cells
/// on two cores): past the warm-ups, into C2HRL's UCB selection and several CERL generations.
const EXPERIMENT: &str = r#"
name = "resume"
tasks = ["hopper"]
methods = ["td3", "sac", "ea", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"]
seeds = [0]
total_steps = 2_000

[eval]
episodes = 2
freq_steps = 250

[td3]
start_steps = 200
hidden = [64, 64]
batch_size = 64

[sac]
start_steps = 200
update_after = 200
hidden = [64, 64]
batch_size = 64

[cerl]
burn_in = 256
grad_per_step = 0.25

[c2hrl]
iteration_steps = 100
hm = { capacity = 400, min_size = 100 }
"#;

/// The experiment file, and the uninterrupted run every test compares with (made once).
fn reference() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static REFERENCE: OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("resume.toml");
        std::fs::write(&file, EXPERIMENT).unwrap();
        let out = dir.path().join("reference");
        let output =
            c2hrl(&["run", path(&file), "--out", path(&out), "--jobs", "2", "--checkpoint-every-steps", "0"]);
        assert!(output.status.success(), "{}", text(&output));
        (dir, file, out)
    })
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn cell_dir(out: &Path, method: &str) -> PathBuf {
    out.join("resume").join("hopper").join(method).join("seed0")
}

fn meta(out: &Path, method: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(cell_dir(out, method).join("meta.json")).unwrap()).unwrap()
}

/// Waits until `dir` has a checkpoint at `steps` or later; false if `child` ended first.
fn wait_for_checkpoint(dir: &Path, steps: usize, child: &mut Child) -> bool {
    let deadline = Instant::now() + Duration::from_secs(300);
    while Instant::now() < deadline {
        if harness::run::checkpoint::newest_step(dir).is_some_and(|s| s >= steps) {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("no checkpoint at step {steps} in {} after 300 s", dir.display());
}

/// The results under `out` equal the reference's: every result file byte for byte and, cell
/// by cell, the final agents.
fn assert_same_as_reference(out: &Path, methods: &[&str]) {
    let (_, _, reference) = reference();
    let (files, expected) = (result_files(out), result_files(reference));
    assert_eq!(names(&files), names(&expected));
    assert!(files == expected, "result files differ from the uninterrupted run's");
    for method in methods {
        assert_eq!(
            meta(out, method)["final_agents_sha256"],
            meta(reference, method)["final_agents_sha256"],
            "{method}: final agents differ"
        );
    }
}

/// How a test stops a cell.
#[derive(Clone, Copy, PartialEq)]
enum Stop {
    /// SIGKILL: no chance to clean up; the cell resumes from its last periodic checkpoint.
    Kill,
    /// SIGTERM: the cell writes a checkpoint at its next step and exits 75.
    Term,
}

/// Runs every method's cell with checkpoints every 100 steps, stops each (two at a time) once
/// it has passed a step drawn from `seed`, then reruns the experiment and checks that each cell
/// resumed from where it stopped and ended as the uninterrupted reference.
fn stop_every_method_and_resume(stop: Stop, seed: u64, out: &Path) {
    let (_, file, _) = reference();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let stop_at: Vec<usize> = METHODS.iter().map(|_| rng.random_range(3..16) * 100).collect();
    let mut resume_at = vec![0; METHODS.len()];
    for pair in (0..METHODS.len()).collect::<Vec<_>>().chunks(2) {
        let mut children: Vec<(usize, Child)> = pair
            .iter()
            .map(|&i| {
                let cell = i.to_string();
                let args = [
                    "run-cell",
                    path(file),
                    "--cell",
                    &cell,
                    "--out",
                    path(out),
                    "--checkpoint-every-steps",
                    "100",
                ];
                (i, spawn(&args))
            })
            .collect();
        for (i, mut child) in children.drain(..) {
            let dir = cell_dir(out, METHODS[i]);
            let reached = wait_for_checkpoint(&dir, stop_at[i], &mut child);
            assert!(reached, "{} finished before step {}", METHODS[i], stop_at[i]);
            if stop == Stop::Kill {
                child.kill().unwrap();
                child.wait().unwrap();
            } else {
                let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
                assert!(kill.success());
                let output = child.wait_with_output().unwrap();
                assert_eq!(output.status.code(), Some(75), "{}: {}", METHODS[i], text(&output));
                assert!(
                    text(&output).contains("stopped by a signal; checkpoint at step"),
                    "{}",
                    text(&output)
                );
            }
            resume_at[i] = harness::run::checkpoint::newest_step(&dir).unwrap();
        }
    }
    let status = text(&c2hrl(&["status", path(file), "--out", path(out)]));
    assert!(status.contains("7 cells: 0 done, 0 running, 7 interrupted"), "{status}");
    assert!(status.contains("checkpoint at step"), "{status}");

    let output =
        c2hrl(&["run", path(file), "--out", path(out), "--jobs", "2", "--checkpoint-every-steps", "100"]);
    assert!(output.status.success(), "{}", text(&output));
    assert!(text(&output).contains("resuming from its checkpoint at step"), "{}", text(&output));
    for (i, method) in METHODS.iter().enumerate() {
        let resumed: Vec<usize> = serde_json::from_value(meta(out, method)["resumed_from"].clone()).unwrap();
        assert_eq!(resumed, vec![resume_at[i]], "{method} resumed from the checkpoint it stopped at");
        assert!(resumed[0] >= stop_at[i], "{method}");
        assert!(
            !cell_dir(out, method).join("checkpoints").exists(),
            "{method}: a finished cell keeps no checkpoints"
        );
    }
    assert_same_as_reference(out, &METHODS);
}

#[test]
fn every_method_killed_at_a_random_step_resumes_bit_identically() {
    let (dir, _, _) = reference();
    stop_every_method_and_resume(Stop::Kill, 8, &dir.path().join("killed"));
}

#[test]
fn every_method_stopped_by_sigterm_at_a_random_step_resumes_bit_identically() {
    let (dir, _, _) = reference();
    stop_every_method_and_resume(Stop::Term, 9, &dir.path().join("sigterm"));
}

/// The grid on SIGTERM: its running cells checkpoint, it starts no other, and exits 75.
#[test]
fn sigterm_stops_a_grid_run_which_the_rerun_completes() {
    let (dir, file, _) = reference();
    let out = dir.path().join("terminated");
    // No periodic checkpoints: whatever resumes was written on SIGTERM.
    let args = ["run", path(file), "--out", path(&out), "--jobs", "2", "--checkpoint-every-steps", "0"];
    let child = spawn(&args);
    let progress = cell_dir(&out, "td3").join("progress.json");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !progress.exists() {
        assert!(Instant::now() < deadline, "td3 never started");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(75), "{}", text(&output));
    assert!(text(&output).contains("stopped by a signal"), "{}", text(&output));
    let checkpointed = METHODS
        .iter()
        .filter(|m| harness::run::checkpoint::newest_step(&cell_dir(&out, m)).is_some())
        .count();
    assert!(checkpointed >= 1, "no cell wrote a checkpoint on SIGTERM:\n{}", text(&output));
    let status = text(&c2hrl(&["status", path(file), "--out", path(&out)]));
    assert!(status.contains("interrupted") && status.contains("checkpoint at step"), "{status}");

    let output =
        c2hrl(&["run", path(file), "--out", path(&out), "--jobs", "2", "--checkpoint-every-steps", "0"]);
    assert!(output.status.success(), "{}", text(&output));
    assert_same_as_reference(&out, &METHODS);
}

/// Runs `method`'s cell with checkpoints every 200 steps and kills it once it has two.
fn killed_with_two_checkpoints(out: &Path, method: &str) -> Vec<(usize, PathBuf)> {
    let (_, file, _) = reference();
    let cell = METHODS.iter().position(|m| *m == method).unwrap().to_string();
    let mut child = spawn(&[
        "run-cell",
        path(file),
        "--cell",
        &cell,
        "--out",
        path(out),
        "--checkpoint-every-steps",
        "200",
    ]);
    assert!(wait_for_checkpoint(&cell_dir(out, method), 800, &mut child), "{method} finished too soon");
    child.kill().unwrap();
    child.wait().unwrap();
    let checkpoints = harness::run::checkpoint::list(&cell_dir(out, method)).unwrap();
    // Two are kept; a third exists between a new one's rename and the pruning.
    assert!((2..=3).contains(&checkpoints.len()), "{checkpoints:?}");
    checkpoints
}

#[test]
fn a_corrupt_or_truncated_newest_checkpoint_falls_back_to_the_previous_one() {
    let (dir, file, _) = reference();
    let out = dir.path().join("corrupt");
    for (method, damage) in [("td3", "flip"), ("c2hrl", "truncate")] {
        let checkpoints = killed_with_two_checkpoints(&out, method);
        let (newest, previous) = (&checkpoints[0].1, checkpoints[1].0);
        let mut bytes = std::fs::read(newest).unwrap();
        if damage == "flip" {
            let middle = bytes.len() / 2;
            bytes[middle] ^= 0x40;
        } else {
            bytes.truncate(bytes.len() - 1_000);
        }
        std::fs::write(newest, bytes).unwrap();
        let cell = METHODS.iter().position(|m| *m == method).unwrap().to_string();
        let output = c2hrl(&["run-cell", path(file), "--cell", &cell, "--out", path(&out)]);
        assert!(output.status.success(), "{}", text(&output));
        let said = text(&output);
        assert!(said.contains("skipping checkpoint") && said.contains(path(newest)), "{method}: {said}");
        assert!(said.contains(if damage == "flip" { "checksum mismatch" } else { "truncated" }), "{said}");
        let resumed: Vec<u64> = serde_json::from_value(meta(&out, method)["resumed_from"].clone()).unwrap();
        assert_eq!(resumed, vec![previous as u64], "{method} resumed from the previous checkpoint");
    }
    // Only two of the seven cells ran: compare those.
    let (_, _, reference) = reference();
    for method in ["td3", "c2hrl"] {
        let curve = |out: &Path| std::fs::read(cell_dir(out, method).join("curve.parquet")).unwrap();
        assert_eq!(curve(&out), curve(reference), "{method}: curves differ");
        assert_eq!(meta(&out, method)["final_agents_sha256"], meta(reference, method)["final_agents_sha256"]);
    }
}

#[test]
fn a_checkpoint_of_another_configuration_is_refused() {
    let (dir, file, _) = reference();
    let out = dir.path().join("changed");
    killed_with_two_checkpoints(&out, "sac");
    let changed = dir.path().join("changed.toml");
    std::fs::write(&changed, EXPERIMENT.replace("episodes = 2", "episodes = 3")).unwrap();
    let output = c2hrl(&["run-cell", path(&changed), "--cell", "1", "--out", path(&out)]);
    assert!(!output.status.success());
    let said = text(&output);
    assert!(said.contains("written by another configuration") && said.contains("--force"), "{said}");
    assert!(
        harness::run::checkpoint::newest_step(&cell_dir(&out, "sac")).is_some(),
        "a refused checkpoint stays"
    );
    let _ = file;
}
