//! Each run's statistics under the protocol (`final`, `auc`, `at(x)`), from its fair curve or
//! from the paper's reading of C2HRL's iteration log.

use std::collections::BTreeMap;

use algorithms::evaluation::EvalPoint;

use super::super::runs::{Iteration, Runs};
use super::super::stats::mean;
use super::{FINAL_EVALUATIONS, Reading};

/// A run's statistics (the protocol's `final`, `auc` and `at(x)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerSeed {
    pub final_return: f64,
    pub auc: f64,
    /// at(x) for x = 100k, 200k, 300k (the budget's thirds): the mean of the evaluations at
    /// x − 2f, x − f and x.
    pub at: [f64; 3],
}

/// The budget's thirds on the evaluation grid: 100k, 200k and 300k at the protocol's 300k (a
/// reduced profile's thirds of its own budget), the x of `at(x)`.
pub(super) fn thirds(total: usize, freq: usize) -> [usize; 3] {
    [1, 2, 3].map(|k| k * total / 3 / freq * freq)
}

/// The latest score at or before `x` of a curve (§8's step function).
pub(super) fn latest(points: &[(usize, f64)], x: usize) -> Option<f64> {
    points.iter().take_while(|(s, _)| *s <= x).last().map(|(_, v)| *v)
}

/// `PerSeed` of a curve given as (step, score) in step order, on the grid of `freq` up to
/// `total`; `None` without the grid points of `final`. An `at(x)` whose window has no score
/// yet, and `auc` without every grid point, are NaN (the paper's reading has no score before
/// its forced generation ends).
pub(super) fn per_seed(points: &[(usize, f64)], total: usize, freq: usize) -> Option<PerSeed> {
    let grid: Vec<usize> = (1..=total / freq).map(|k| k * freq).collect();
    let scores: Vec<Option<f64>> = grid.iter().map(|&x| latest(points, x)).collect();
    let tail: Vec<f64> =
        scores[scores.len().saturating_sub(FINAL_EVALUATIONS)..].iter().copied().collect::<Option<_>>()?;
    let mut at = [f64::NAN; 3];
    for (slot, &x) in at.iter_mut().zip(&thirds(total, freq)) {
        let window: Option<Vec<f64>> = [x.saturating_sub(2 * freq), x.saturating_sub(freq), x]
            .iter()
            .map(|&s| latest(points, s))
            .collect();
        if let Some(window) = window {
            *slot = mean(&window);
        }
    }
    let auc = scores.iter().copied().collect::<Option<Vec<f64>>>().map_or(f64::NAN, |all| mean(&all));
    Some(PerSeed { final_return: mean(&tail), auc, at })
}

/// The fair reading: the measured curve itself.
pub(super) fn fair(curve: &[EvalPoint], total: usize, freq: usize) -> Option<PerSeed> {
    let points: Vec<(usize, f64)> = curve.iter().map(|p| (p.env_steps, p.mean_return)).collect();
    // Measured at exactly every grid step, or not read: nothing carried forward.
    let on_grid = (0..=total / freq).all(|k| points.iter().any(|(s, _)| *s == k * freq));
    if !on_grid {
        return None;
    }
    per_seed(&points, total, freq)
}

/// The paper's reading (D-24): after each iteration, the best of the agents' latest FITNESS.
/// Defined once every agent has a logged FITNESS (the untrained one is not logged).
pub(super) fn paper_reading(log: &[Iteration], total: usize, freq: usize) -> Option<PerSeed> {
    let mut latest_of: BTreeMap<&str, f64> = BTreeMap::new();
    let agents = log.iter().map(|i| i.agent_name.as_str()).collect::<std::collections::BTreeSet<_>>().len();
    let mut points = Vec::new();
    for iteration in log {
        latest_of.insert(&iteration.agent_name, iteration.fitness);
        if latest_of.len() == agents {
            // A FITNESS that is not a number makes the best one so too (a missing value,
            // never skipped): `f64::max` alone would pass over it.
            let best = latest_of
                .values()
                .copied()
                .reduce(|a, b| if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) })
                .unwrap_or(f64::NAN);
            points.push((iteration.total_steps as usize, best));
        }
    }
    per_seed(&points, total, freq)
}

/// Per-seed statistics by (task, variant), then by seed.
pub(super) type Statistics = BTreeMap<(String, String), BTreeMap<u64, PerSeed>>;

/// Per-seed statistics of every (task, variant), by seed, under `reading` for C2HRL's variants.
pub(super) fn statistics(runs: &Runs, total: usize, freq: usize, reading: Reading) -> Statistics {
    let mut out = Statistics::new();
    for (key, curve) in &runs.curves {
        let pooled = key.variant.starts_with("c2hrl");
        let value = match (reading, pooled) {
            (Reading::Paper, true) => {
                runs.selections.get(key).and_then(|log| paper_reading(log, total, freq))
            }
            _ => fair(curve, total, freq),
        };
        if let Some(value) = value {
            out.entry((key.task.clone(), key.variant.clone())).or_default().insert(key.seed, value);
        }
    }
    out
}
