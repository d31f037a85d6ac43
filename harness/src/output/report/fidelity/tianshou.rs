//! Tianshou's published MuJoCo curves for TD3 and SAC on the six tasks (gym v3, 10 seeds, an
//! evaluation of 10 episodes every 5,000 steps), as its benchmark CSVs
//! give them: the mean over seeds at each evaluation and the std (ddof 0) there, up to step
//! 300,000. `tianshou_curves.csv` holds them, with their source.
//!
//! Tianshou's step count starts after its random warm-up: its MuJoCo scripts collect
//! `start_timesteps` random transitions (25,000 for TD3, 10,000 for SAC) before they call the
//! trainer, whose `env_step` starts at 0. Its evaluation at its step s therefore follows
//! s + warm-up environment steps, where ours count every step from the first.

use serde::Deserialize;

use super::Statistics;
use crate::output::report::stats::Summary;

/// The curves, embedded so that a report needs no file beside the binary.
const CURVES: &str = include_str!("tianshou_curves.csv");

/// Seeds behind every mean and std of the curves.
const SEEDS: usize = 10;

#[derive(Debug, Deserialize)]
struct Evaluation {
    algorithm: String,
    task: String,
    step: usize,
    mean: f64,
    std: f64,
}

/// Every evaluation of `algorithm` (`td3` or `sac`) on `task`, in step order.
fn curve(algorithm: &str, task: &str) -> Vec<Evaluation> {
    let mut reader = csv::ReaderBuilder::new().comment(Some(b'#')).from_reader(CURVES.as_bytes());
    // The embedded file is checked whole by the tests below; a row that did not parse
    // could only come from editing it, which they would catch.
    reader
        .deserialize::<Evaluation>()
        .filter_map(Result::ok)
        .filter(|e| e.algorithm == algorithm && e.task == task)
        .collect()
}

/// At Tianshou's own step `step`: the largest mean over its evaluations after step 0 and up
/// to `step`, with the std there, and the evaluation at `step`; `None` where the curves do
/// not reach `step` or it is 0.
#[must_use]
pub fn statistics(algorithm: &str, task: &str, step: usize) -> Option<Statistics> {
    let evaluations = curve(algorithm, task);
    let summary = |e: &Evaluation| Summary { mean: e.mean, std_ddof0: e.std, n: SEEDS };
    let at_budget = evaluations.iter().find(|e| e.step == step && step > 0)?;
    let best = evaluations
        .iter()
        .filter(|e| e.step > 0 && e.step <= step)
        .max_by(|a, b| a.mean.total_cmp(&b.mean))?;
    Some(Statistics { max: summary(best), at_budget: summary(at_budget) })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TASKS: [&str; 6] = ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"];

    #[test]
    fn every_row_parses_and_each_curve_runs_every_5000_steps_to_300000() {
        let rows = CURVES.lines().filter(|l| !l.starts_with('#')).count() - 1;
        let mut parsed = 0;
        for algorithm in ["td3", "sac"] {
            for task in TASKS {
                let steps: Vec<usize> = curve(algorithm, task).iter().map(|e| e.step).collect();
                // Tianshou's TD3 on HalfCheetah, Ant and Humanoid has no evaluation at step 0.
                let first = steps[0];
                let late = algorithm == "td3" && ["halfcheetah", "ant", "humanoid"].contains(&task);
                assert_eq!(first, if late { 5_000 } else { 0 }, "{algorithm} {task}");
                let expected: Vec<usize> = (first / 5_000..=60).map(|k| k * 5_000).collect();
                assert_eq!(steps, expected, "{algorithm} {task}");
                parsed += steps.len();
            }
        }
        assert_eq!(parsed, rows, "every row of the file is one of the six curves");
    }

    /// REFERENCE_RESULTS C.3's anchors, computed there from the same CSVs at Tianshou's own
    /// steps 100,000 and 300,000: (at, max ≤) as mean and std, rounded.
    #[test]
    fn the_curves_reproduce_the_published_anchors_at_their_own_steps() {
        let anchors = [
            ("td3", "hopper", [(597, 288), (711, 550), (1583, 639), (1697, 968)]),
            ("td3", "walker2d", [(483, 174), (483, 174), (1663, 445), (1663, 445)]),
            ("td3", "halfcheetah", [(5336, 376), (5336, 376), (7546, 717), (7652, 744)]),
            ("td3", "ant", [(828, 224), (919, 227), (2836, 523), (2978, 827)]),
            ("td3", "humanoid", [(503, 43), (503, 43), (2311, 776), (2311, 776)]),
            ("td3", "swimmer", [(45, 7), (45, 6), (59, 17), (59, 17)]),
            ("sac", "hopper", [(2613, 991), (2613, 991), (3388, 115), (3403, 95)]),
            ("sac", "walker2d", [(1305, 795), (1305, 795), (3387, 1182), (3583, 1225)]),
            ("sac", "halfcheetah", [(6515, 514), (6515, 514), (9059, 1051), (9150, 1051)]),
            ("sac", "ant", [(1020, 450), (1020, 450), (3561, 780), (3599, 707)]),
            ("sac", "humanoid", [(629, 106), (644, 102), (2045, 1311), (2045, 1311)]),
            ("sac", "swimmer", [(40, 1), (40, 1), (41, 2), (43, 1)]),
        ];
        let rounded = |s: Summary| (s.mean.round() as i64, s.std_ddof0.round() as i64);
        for (algorithm, task, expected) in anchors {
            let at = |step| statistics(algorithm, task, step).unwrap();
            let (a, b) = (at(100_000), at(300_000));
            let got = [rounded(a.at_budget), rounded(a.max), rounded(b.at_budget), rounded(b.max)];
            assert_eq!(got, expected.map(|(m, s)| (m, s)), "{algorithm} {task}");
        }
        assert!(statistics("sac", "hopper", 0).is_none() && statistics("sac", "hopper", 305_000).is_none());
        assert!(statistics("sac", "reacher", 100_000).is_none());
    }
}
