//! What a cell leaves besides its curve, through the binary, for all seven methods: the
//! policy its curve reports (C2HRL: every pool member too), which `c2hrl eval` reloads and
//! evaluates to the cell's last returns, bit for bit; and the training diagnostics (every
//! training episode, the learners' update windows, EA generations), consistent with each
//! other and summarised by `c2hrl diagnostics`.

use std::path::Path;

use harness::polars::prelude::DataFrame;
use harness::run::results::parquet::{EA_GENERATIONS_FILE, EPISODES_FILE, UPDATES_FILE, read_parquet};

use crate::common::{METHODS, c2hrl, text};

const ALL_METHODS: &str = r#"
name = "policies"
tasks = ["hopper"]
methods = ["td3", "sac", "ea", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"]
seeds = [3]
total_steps = 1000

[eval]
episodes = 2
freq_steps = 100

[c2hrl]
iteration_steps = 100

# Generations short enough to complete within this budget, and CERL's learners training
# from the first generation.
[ea]
pop_size = 5
num_evals = 1

[cerl]
burn_in = 100
grad_per_step = 0.05
"#;

fn u64s(frame: &DataFrame, name: &str) -> Vec<u64> {
    frame.column(name).unwrap().u64().unwrap().into_no_null_iter().collect()
}

fn f64s(frame: &DataFrame, name: &str) -> Vec<f64> {
    frame.column(name).unwrap().f64().unwrap().into_no_null_iter().collect()
}

fn strings(frame: &DataFrame, name: &str) -> Vec<String> {
    frame.column(name).unwrap().str().unwrap().iter().map(|s| s.unwrap_or_default().to_owned()).collect()
}

/// One run of every method for all the checks (the run is most of the time).
#[test]
fn every_method_saves_its_policies_and_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("policies.toml");
    std::fs::write(&file, ALL_METHODS).unwrap();
    let out = dir.path().join("runs");
    let run = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run));
    policies_reproduce_the_recorded_evaluations(&out);
    diagnostics_are_consistent(&out);
    let summary = c2hrl(&["diagnostics", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let summary = text(&summary);
    for line in
        ["hopper td3 seed 3", "hopper cerl seed 3", "  learner3 ", "  population ", "entropy", "generation"]
    {
        assert!(summary.contains(line), "{line:?} missing from:\n{summary}");
    }
    let one = c2hrl(&[
        "diagnostics",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cell",
        "method=sac",
    ]);
    assert!(text(&one).contains("hopper sac seed 3") && !text(&one).contains("hopper td3"), "{}", text(&one));
}

/// Every training episode is logged once, in order: the steps at each episode's end are the
/// running sum of the lengths (standalone methods, whose steps are all episode steps); every
/// learner's update windows add up to its iteration count; a generation's best ≥ mean ≥ worst.
fn diagnostics_are_consistent(out: &Path) {
    for method in METHODS {
        let cell = out.join("policies/hopper").join(method).join("seed3");
        let episodes = read_parquet(&cell.join(EPISODES_FILE)).unwrap();
        assert!(episodes.height() > 0, "{method}: no training episode logged");
        if ["td3", "sac", "ea"].contains(&method) {
            let ends = u64s(&episodes, "env_steps");
            let running: Vec<u64> = u64s(&episodes, "length")
                .iter()
                .scan(0, |sum, length| {
                    *sum += length;
                    Some(*sum)
                })
                .collect();
            assert_eq!(ends, running, "{method}: episodes missing or counted twice");
        }
        if method != "ea" {
            let updates = read_parquet(&cell.join(UPDATES_FILE)).unwrap();
            let (agents, counts, totals) =
                (strings(&updates, "agent"), u64s(&updates, "updates"), u64s(&updates, "iterations"));
            let mut names = agents.clone();
            names.sort();
            names.dedup();
            for agent in &names {
                let rows: Vec<usize> = (0..agents.len()).filter(|&i| &agents[i] == agent).collect();
                let sum: u64 = rows.iter().map(|&i| counts[i]).sum();
                assert_eq!(sum, totals[*rows.last().unwrap()], "{method} {agent}: windows do not add up");
            }
            assert!(f64s(&updates, "critic_loss").iter().all(|l| l.is_finite() && *l >= 0.0), "{method}");
        }
        if ["ea", "cerl"].contains(&method) {
            let generations = read_parquet(&cell.join(EA_GENERATIONS_FILE)).unwrap();
            assert!(generations.height() > 0, "{method}: no generation logged");
            let (best, mean, worst) =
                (f64s(&generations, "best"), f64s(&generations, "mean"), f64s(&generations, "worst"));
            assert!((0..best.len()).all(|i| best[i] >= mean[i] && mean[i] >= worst[i]), "{method}");
        }
    }
}

fn policies_reproduce_the_recorded_evaluations(out: &Path) {
    for method in METHODS {
        let cell = out.join("policies/hopper").join(method).join("seed3");
        let policy = cell.join("policy.safetensors");
        let eval = c2hrl(&["eval", policy.to_str().unwrap()]);
        assert!(eval.status.success(), "{method}: {}", text(&eval));
        assert!(
            text(&eval).contains("equal, to the bit, to the evaluation the cell recorded"),
            "{method}: {}",
            text(&eval)
        );
        let manifest = std::fs::read_to_string(cell.join("DONE")).unwrap();
        assert!(manifest.contains("policy.safetensors"), "{method}: the manifest covers the policy");
        if method.starts_with("c2hrl") {
            for member in ["policy-pool0-td3", "policy-pool1-sac", "policy-pool2-ea"] {
                let path = cell.join(format!("{member}.safetensors"));
                let eval = c2hrl(&["eval", path.to_str().unwrap(), "--episodes", "1"]);
                assert!(eval.status.success(), "{method} {member}: {}", text(&eval));
            }
        }
    }
    // Another seed's start states: a valid evaluation, not the recorded one.
    let td3 = out.join("policies/hopper/td3/seed3/policy.safetensors");
    let other = c2hrl(&["eval", td3.to_str().unwrap(), "--seed", "9", "--episodes", "1"]);
    assert!(other.status.success() && !text(&other).contains("equal, to the bit"), "{}", text(&other));
    // A policy cannot act in a task of other dimensions.
    let wrong = c2hrl(&["eval", td3.to_str().unwrap(), "--task", "humanoid"]);
    assert!(!wrong.status.success() && text(&wrong).contains("cannot act in humanoid"), "{}", text(&wrong));
}

#[test]
fn a_file_that_is_not_a_policy_is_named_with_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("policy.safetensors");
    std::fs::write(&bad, b"not a policy").unwrap();
    let output = c2hrl(&["eval", bad.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(text(&output).contains("not a safetensors file"), "{}", text(&output));
    let missing = c2hrl(&["eval", Path::new("no/such/policy.safetensors").to_str().unwrap()]);
    assert!(text(&missing).contains("cannot read it"), "{}", text(&missing));
}

/// With `policies.every_evaluation`, every point of the curve has its policy, each of which
/// `c2hrl eval` takes back to that point's returns, to the bit; and pausing to save them
/// changes no other result.
#[test]
fn the_policy_of_every_evaluation_reproduces_its_point() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = "name = \"every\"\ntasks = [\"hopper\"]\nmethods = [\"td3\", \"c2hrl\"]\nseeds = [1]\n\
                      total_steps = 300\n[eval]\nepisodes = 1\nfreq_steps = 100\n[c2hrl]\niteration_steps = 100\n";
    let (plain, every) = (dir.path().join("plain.toml"), dir.path().join("every.toml"));
    std::fs::write(&plain, experiment).unwrap();
    std::fs::write(&every, format!("{experiment}[policies]\nevery_evaluation = true\n")).unwrap();
    let (plain_out, every_out) = (dir.path().join("plain"), dir.path().join("every"));
    for (file, out) in [(&plain, &plain_out), (&every, &every_out)] {
        let run = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(run.status.success(), "{}", text(&run));
    }
    for method in ["td3", "c2hrl"] {
        let cell = every_out.join("every/hopper").join(method).join("seed1");
        let curve = harness::output::curves_summary::read_curve(&cell).unwrap();
        for point in &curve {
            let policy = cell.join(format!("policies/step-{:09}.safetensors", point.env_steps));
            let eval = c2hrl(&["eval", policy.to_str().unwrap()]);
            assert!(
                text(&eval).contains("equal, to the bit"),
                "{method} step {}: {}",
                point.env_steps,
                text(&eval)
            );
        }
        let manifest = std::fs::read_to_string(cell.join("DONE")).unwrap();
        assert_eq!(
            manifest.matches("policies/step-").count(),
            curve.len(),
            "{method}: the manifest covers them"
        );
        let plain_cell = plain_out.join("every/hopper").join(method).join("seed1");
        for file in ["curve.parquet", "train_episodes.parquet", "policy.safetensors"] {
            assert!(
                std::fs::read(cell.join(file)).unwrap() == std::fs::read(plain_cell.join(file)).unwrap(),
                "{method}: {file} differs when policies are saved"
            );
        }
    }
}

/// A policy trained on a task with other options (here Ant as it ran under mujoco-py 2.x,
/// whose 84 contact-force observations were zeros) carries them in its header, so that
/// `c2hrl eval` rebuilds that task and reproduces the recorded evaluation.
#[test]
fn a_policy_of_a_task_with_options_replays_in_that_task() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("v2era.toml");
    std::fs::write(
        &file,
        "name = \"v2era\"\ntasks = [\"ant\"]\nmethods = [\"td3\"]\nseeds = [0]\ntotal_steps = 200\n\
         [eval]\nepisodes = 1\nfreq_steps = 100\n[env.ant]\ncompat = \"v2-mujoco-py-2.x\"\n",
    )
    .unwrap();
    let out = dir.path().join("runs");
    let run = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run));
    let policy = out.join("v2era/ant/td3/seed0/policy.safetensors");
    let eval = c2hrl(&["eval", policy.to_str().unwrap()]);
    assert!(text(&eval).contains("equal, to the bit"), "{}", text(&eval));
}
