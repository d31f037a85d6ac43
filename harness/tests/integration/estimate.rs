//! The cost estimate's work model against what runs do: the gradient iterations it counts
//! before a run, for every schedule (TD3's per-step and end-of-episode presets, SAC's blocks
//! and episodes, CERL's four learners, C2HRL's range over its selections), against the
//! iterations the run's own diagnostics record.

use harness::experiment::{Experiment, MethodConfig};
use harness::run::estimate::work;
use harness::run::session::Session;

const EXPERIMENT: &str = r#"
name = "estimate"
tasks = ["hopper"]
seeds = [1]
total_steps = 1_200
[eval]
episodes = 1
freq_steps = 600
[diagnostics]
every_steps = 100
[td3]
start_steps = 200
hidden = [16, 16]
batch_size = 16
[sac]
start_steps = 200
update_after = 200
update_every = 50
hidden = [16, 16]
batch_size = 16
[ea]
hidden = [8, 8]
[cerl]
burn_in = 256
grad_per_step = 0.05
[c2hrl]
iteration_steps = 200
fitness_eval_episodes = 1
[[variants]]
name = "td3-paper2018"
method = "td3"
[[variants]]
name = "td3-repo2019"
method = "td3"
td3.preset = "repo2019"
[[variants]]
name = "sac-spinup2018"
method = "sac"
[[variants]]
name = "sac-spinup2020"
method = "sac"
sac.preset = "spinup2020"
[[variants]]
name = "cerl"
method = "cerl"
[[variants]]
name = "c2hrl"
method = "c2hrl"
[[variants]]
name = "c2hrl-all-learn"
method = "c2hrl"
c2hrl.learn_non_chosen = true
"#;

/// Every learner's gradient iterations in the run, from its last update window.
fn iterations_run(result: &harness::run::session::TrainResult) -> f64 {
    let mut last: std::collections::BTreeMap<&str, u64> = std::collections::BTreeMap::new();
    for row in &result.diagnostics.updates {
        last.insert(row.agent.as_str(), row.iterations);
    }
    last.values().sum::<u64>() as f64
}

#[test]
fn counted_iterations_match_what_runs_do() {
    let experiment = Experiment::parse(EXPERIMENT, std::path::Path::new("estimate.toml"), "paper").unwrap();
    for cell in &experiment.cells {
        let resolved = experiment.resolved(cell);
        let counted: Vec<f64> =
            work::of_cell(resolved).iter().map(|w| w.updates.iter().map(|(_, n)| n).sum()).collect();
        let low = counted.iter().copied().fold(f64::INFINITY, f64::min);
        let high = counted.iter().copied().fold(0.0, f64::max);
        let result = Session::run_to_end(resolved, &mut algorithms::methods::Silent).unwrap();
        let ran = iterations_run(&result);
        let total = resolved.total_steps as f64;
        let last_episode_end = result.diagnostics.episodes.last().map_or(0, |e| e.env_steps) as f64;
        let name = cell.variant.as_str();
        let shown = format!("{name}: {ran} iterations ran, {low}–{high} counted");
        match name {
            // Per step past the warm-up (SAC's blocks of 50 fall on the budget here): exact.
            "td3-repo2019" | "sac-spinup2020" => assert_eq!(ran, high, "{shown}"),
            // One per step of every finished episode: all but the unfinished last one's steps.
            "td3-paper2018" | "sac-spinup2018" => {
                assert_eq!(ran, high - (total - last_episode_end), "{shown}");
            }
            // Learners train when a generation ends, on its frames once the buffer is past its
            // burn-in: the generation that crosses the burn-in and the unfinished last one
            // are the difference, at most two generations' frames per learner.
            "cerl" => {
                let ends: Vec<f64> =
                    result.diagnostics.generations.iter().map(|g| g.env_steps as f64).collect();
                let longest =
                    ends.windows(2).map(|w| w[1] - w[0]).fold(ends.first().copied().unwrap_or(0.0), f64::max);
                let MethodConfig::Cerl { cerl, learners, .. } = &resolved.config else { unreachable!() };
                let slack = 2.0 * longest * cerl.grad_per_step * learners.len() as f64;
                assert!(ran <= high && ran >= high - slack, "{shown} (generations up to {longest} steps)");
            }
            // Between every free iteration going to the EA and all going to the costliest
            // learner; iterations end on whole episodes, so the run may pass its budget a little.
            "c2hrl" => assert!(ran >= low && ran <= high * last_episode_end / total, "{shown}"),
            "c2hrl-all-learn" => {
                assert!(ran >= high && ran <= high * last_episode_end / total, "{shown}");
            }
            other => panic!("no expectation for {other}"),
        }
    }
}
