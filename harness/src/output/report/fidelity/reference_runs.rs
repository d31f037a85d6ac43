//! The references' published per-seed curves, embedded so that a report needs no file beside
//! the binary (`scripts/extract_reference_runs.py` wrote both files from their sources):
//! - `tianshou_runs.csv`: Tianshou's MuJoCo benchmark (gym v3), TD3 and SAC on the six tasks,
//!   10 seeds, an evaluation of 10 episodes every 5,000 of its own steps up to 300,000;
//! - `td3_paper_runs.csv`: the TD3 paper's `learning_curves` (gym v1), Hopper, Walker2d,
//!   HalfCheetah and Ant, 10 seeds, an evaluation of 10 episodes every 5,000 steps from step 0.
//!
//! Each curve is returned in environment steps, as ours count them: Tianshou's count starts
//! after its random warm-up (its MuJoCo scripts collect `start_timesteps` random transitions
//! before they call the trainer), so its own step s follows s + warm-up environment steps.

use serde::Deserialize;

use super::Reference;
use super::protocol::Curve;

const TIANSHOU: &str = include_str!("tianshou_runs.csv");
const TD3_PAPER: &str = include_str!("td3_paper_runs.csv");

#[derive(Debug, Deserialize)]
struct TianshouRow {
    algorithm: String,
    task: String,
    step: usize,
    seed: u64,
    #[serde(rename = "return")]
    value: f64,
}

#[derive(Debug, Deserialize)]
struct Td3PaperRow {
    task: String,
    step: usize,
    seed: u64,
    #[serde(rename = "return")]
    value: f64,
}

fn rows<T: for<'de> Deserialize<'de> + 'static>(text: &'static str) -> impl Iterator<Item = T> {
    // The embedded files are checked whole by the tests below; a row that did not parse
    // could only come from editing them, which those tests would catch.
    csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes())
        .into_deserialize::<T>()
        .filter_map(Result::ok)
}

/// Group `(seed, own step, return)` rows into one curve per seed, in seed order, with each
/// own step moved to environment steps by `uncounted`.
fn by_seed(points: impl Iterator<Item = (u64, usize, f64)>, uncounted: usize) -> Vec<Curve> {
    let mut seeds: std::collections::BTreeMap<u64, Curve> = std::collections::BTreeMap::new();
    for (seed, step, value) in points {
        seeds.entry(seed).or_default().push((step + uncounted, value));
    }
    seeds
        .into_values()
        .map(|mut curve| {
            curve.sort_by_key(|&(step, _)| step);
            curve
        })
        .collect()
}

/// Every seed's curve of `reference` on `task`, in environment steps (empty where it
/// published none).
#[must_use]
pub fn curves(reference: Reference, task: &str) -> Vec<Curve> {
    let uncounted = reference.uncounted_steps();
    match reference {
        Reference::Td3Paper => by_seed(
            rows::<Td3PaperRow>(TD3_PAPER).filter(|r| r.task == task).map(|r| (r.seed, r.step, r.value)),
            uncounted,
        ),
        Reference::TianshouTd3 | Reference::TianshouSac => {
            let algorithm = if reference == Reference::TianshouTd3 { "td3" } else { "sac" };
            by_seed(
                rows::<TianshouRow>(TIANSHOU)
                    .filter(|r| r.algorithm == algorithm && r.task == task)
                    .map(|r| (r.seed, r.step, r.value)),
                uncounted,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::report::stats::{mean, std_ddof0};

    const TASKS: [&str; 6] = ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"];

    fn data_rows(text: &str) -> usize {
        text.lines().filter(|l| !l.starts_with('#')).count() - 1
    }

    #[test]
    fn every_row_parses_and_each_seed_runs_every_5000_steps_to_300000_of_its_own() {
        let mut parsed = 0;
        for reference in [Reference::TianshouTd3, Reference::TianshouSac] {
            for task in TASKS {
                let seeds = curves(reference, task);
                assert_eq!(seeds.len(), 10, "{reference:?} {task}");
                // Tianshou's TD3 on HalfCheetah, Ant and Humanoid has no evaluation at its step 0.
                let late =
                    reference == Reference::TianshouTd3 && ["halfcheetah", "ant", "humanoid"].contains(&task);
                let first = if late { 5_000 } else { 0 };
                let expected: Vec<usize> =
                    (first / 5_000..=60).map(|k| k * 5_000 + reference.uncounted_steps()).collect();
                for curve in &seeds {
                    assert_eq!(
                        curve.iter().map(|p| p.0).collect::<Vec<_>>(),
                        expected,
                        "{reference:?} {task}"
                    );
                    parsed += curve.len();
                }
            }
        }
        assert_eq!(parsed, data_rows(TIANSHOU), "every row of the file is one of the curves");
        let mut paper = 0;
        for task in ["hopper", "walker2d", "halfcheetah", "ant"] {
            let seeds = curves(Reference::Td3Paper, task);
            assert_eq!(seeds.len(), 10);
            for curve in &seeds {
                assert_eq!(
                    curve.iter().map(|p| p.0).collect::<Vec<_>>(),
                    (0..=60).map(|k| k * 5_000).collect::<Vec<_>>()
                );
                paper += curve.len();
            }
        }
        assert_eq!(paper, data_rows(TD3_PAPER));
        assert!(
            curves(Reference::Td3Paper, "humanoid").is_empty()
                && curves(Reference::TianshouSac, "reacher").is_empty()
        );
    }

    /// The seeds reproduce the means and stds Tianshou published beside them (its CSVs' `rew`
    /// and `rew:shaded` columns, 4 decimals), and the TD3 paper's numbers at 100k steps.
    #[test]
    fn the_seeds_reproduce_the_published_means_and_stds() {
        let at = |reference: Reference, task: &str, env_step: usize| -> (f64, f64) {
            let values: Vec<f64> = curves(reference, task)
                .iter()
                .map(|c| c.iter().find(|p| p.0 == env_step).unwrap().1)
                .collect();
            (mean(&values), std_ddof0(&values))
        };
        let close = |(m, s): (f64, f64), (em, es): (f64, f64)| (m - em).abs() < 1e-3 && (s - es).abs() < 1e-3;
        // Tianshou TD3 Hopper, its step 5,000 (rew 181.1706, rew:shaded 11.8607); SAC Hopper at
        // its 85,000 (1787.7521).
        assert!(close(at(Reference::TianshouTd3, "hopper", 30_000), (181.1706, 11.8607)));
        assert!((at(Reference::TianshouSac, "hopper", 95_000).0 - 1787.7521).abs() < 1e-3);
        // The TD3 paper at 100k: Hopper 659 ± 752, Walker2d 770 ± 586 (gym v1).
        let rounded = |(m, s): (f64, f64)| (m.round(), s.round());
        assert_eq!(rounded(at(Reference::Td3Paper, "hopper", 100_000)), (659.0, 752.0));
        assert_eq!(rounded(at(Reference::Td3Paper, "walker2d", 100_000)), (770.0, 586.0));
    }
}
