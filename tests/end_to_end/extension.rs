//! Cells that extend, through the binary: an experiment run to 1,000 steps with
//! `checkpoint.keep_final`, then rerun with `total_steps = 2,000`, continues every cell from
//! its kept final state, and its result files are byte-identical to a run to 2,000 steps
//! from the start, for every method whose schedule does not depend on its budget (the EA's
//! does: its raised cell is refused as stale).

use std::path::Path;

use crate::common::{c2hrl, result_files, text};

/// Every extendable method on Hopper under the one measurement rule, small networks.
fn experiment(total_steps: usize) -> String {
    format!(
        r#"
name = "extend"
tasks = ["hopper"]
methods = ["td3", "sac", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"]
seeds = [0]
total_steps = {total_steps}

[eval]
episodes = 2
freq_steps = 250
budget = "hard"

[td3]
start_steps = 200
hidden = [32, 32]
batch_size = 32

[sac]
start_steps = 200
update_after = 200
hidden = [32, 32]
batch_size = 32

[cerl]
burn_in = 256
grad_per_step = 0.25

[c2hrl]
iteration_steps = 100
eval_policy = "deployed"
growth_horizon_steps = 10_000
hm = {{ capacity = 400, min_size = 100 }}

[checkpoint]
keep_final = true
"#
    )
}

fn run(dir: &Path, name: &str, total_steps: usize, out: &Path) -> String {
    let file = dir.join(name);
    std::fs::write(&file, experiment(total_steps)).unwrap();
    let output = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2"]);
    assert!(output.status.success(), "{}", text(&output));
    text(&output)
}

#[test]
fn a_complete_cell_run_on_to_a_larger_budget_is_the_run_to_that_budget() {
    let dir = tempfile::tempdir().unwrap();
    let (extended, fresh) = (dir.path().join("extended"), dir.path().join("fresh"));
    run(dir.path(), "short.toml", 1_000, &extended);
    let kept = extended.join("extend/hopper/c2hrl/seed0/checkpoints/final-000000001000.ckpt");
    assert!(kept.exists(), "keep_final keeps the state at the budget");
    // The estimate prices only what is left: half of each cell.
    let planned = dir.path().join("planned.toml");
    std::fs::write(&planned, experiment(2_000)).unwrap();
    let planned = harness::experiment::Experiment::load(&planned, "paper").unwrap();
    let left: Vec<f64> =
        harness::run::estimate::work_left(&planned, Some(&extended)).iter().map(|(_, f)| *f).collect();
    assert_eq!(left, [0.5; 6], "each cell is half done");
    let log = run(dir.path(), "long.toml", 2_000, &extended);
    for method in ["td3", "sac", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"] {
        let line = format!("hopper {method} seed 0: extending its complete run from step 1000");
        assert!(log.contains(&line), "{method} was not extended:\n{log}");
    }
    run(dir.path(), "long.toml", 2_000, &fresh);
    let (extended_files, fresh_files) = (result_files(&extended), result_files(&fresh));
    assert_eq!(extended_files.keys().collect::<Vec<_>>(), fresh_files.keys().collect::<Vec<_>>());
    for (name, bytes) in &fresh_files {
        assert!(extended_files[name] == *bytes, "{name} differs between the extended and the fresh run");
    }
    assert!(!kept.exists() && kept.with_file_name("final-000000002000.ckpt").exists());
}

/// The EA's last episode ends at its budget: a raised budget is another cell, and the
/// complete one is refused as stale, as any changed configuration is.
#[test]
fn a_cell_whose_schedule_depends_on_its_budget_is_not_extended() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let experiment = |total: usize| {
        format!(
            "name = \"ea\"\ntasks = [\"hopper\"]\nmethods = [\"ea\"]\nseeds = [0]\ntotal_steps = {total}\n\
             [eval]\nepisodes = 1\nfreq_steps = 500\nbudget = \"hard\"\n[checkpoint]\nkeep_final = true\n"
        )
    };
    let file = dir.path().join("ea.toml");
    std::fs::write(&file, experiment(600)).unwrap();
    let output = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", text(&output));
    std::fs::write(&file, experiment(1_200)).unwrap();
    let output = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(text(&output).contains("total_steps: 600 → 1200"), "{}", text(&output));
}
