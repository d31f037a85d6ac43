//! Normalised scores, for aggregating over tasks whose returns differ by orders of magnitude
//! (rliable's convention, as for Atari's human-normalised scores): per task,
//! `(score − random) / (reference − random)`, so that 0 is a uniform random policy and 1 the
//! reference. The random policy's return is measured here (uniform actions in the task's
//! bounds, [`RANDOM_EPISODES`] episodes from a fixed ChaCha stream per task); the reference
//! is one of the paper's Table 2 numbers (ALGORITHM.md §9), chosen by
//! `report.normalise_to`.

use std::collections::BTreeMap;

use algorithms::seeding::stream;

use super::paper;
use crate::experiment::NormaliseTo;
use crate::output::error::OutputError;
use crate::world::demo::random_episode;
use crate::world::tasks::{self, TaskId, TaskOptions};

/// Random-policy episodes per task behind the 0 of the normalised scale.
pub const RANDOM_EPISODES: usize = 10;

/// One task's two anchors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchors {
    /// Mean return of the uniform random policy.
    pub random: f64,
    /// The reference's return, and which method of the paper it is.
    pub reference: f64,
    pub reference_method: &'static str,
}

/// The normalisation of every task of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct Normaliser {
    pub to: NormaliseTo,
    pub anchors: BTreeMap<String, Anchors>,
}

/// The mean return of [`RANDOM_EPISODES`] uniform-random episodes of `task`.
pub fn random_policy_return(task: TaskId) -> Result<f64, OutputError> {
    let fail = |source| OutputError::RandomPolicy { task: task.to_string(), source };
    let mut env = tasks::make(task, TaskOptions::default()).map_err(fail)?;
    let mut rng = stream(0, &format!("report/random-policy/{task}"));
    let mut total = 0.0;
    for _ in 0..RANDOM_EPISODES {
        total += random_episode(&mut env, &mut rng).map_err(fail)?.1;
    }
    Ok(total / RANDOM_EPISODES as f64)
}

/// The paper's Table 2 value `to` names on `task`: the best of CERL, SAC and TD3 there, or
/// C2HRL's own.
#[must_use]
pub fn reference(to: NormaliseTo, task: &str) -> Option<(f64, &'static str)> {
    let candidates: &[&'static str] = match to {
        NormaliseTo::BestBaseline => &["cerl", "sac", "td3"],
        NormaliseTo::PaperC2hrl => &["c2hrl"],
    };
    candidates
        .iter()
        .filter_map(|&m| paper::mean_std(paper::TABLE2, task, m).map(|(mean, _)| (mean, m)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

impl Normaliser {
    /// Measures the random policy on each of `tasks` and looks up its reference.
    pub fn measure(to: NormaliseTo, tasks: &[&str]) -> Result<Self, OutputError> {
        let mut anchors = BTreeMap::new();
        for &name in tasks {
            let task: TaskId =
                name.parse().map_err(|source| OutputError::RandomPolicy { task: name.to_owned(), source })?;
            let (reference, reference_method) =
                reference(to, name).ok_or_else(|| OutputError::NoReference { task: name.to_owned() })?;
            anchors.insert(
                name.to_owned(),
                Anchors { random: random_policy_return(task)?, reference, reference_method },
            );
        }
        Ok(Self { to, anchors })
    }

    /// `score` of `task` on the normalised scale (`None` for a task without anchors).
    #[must_use]
    pub fn score(&self, task: &str, score: f64) -> Option<f64> {
        self.anchors.get(task).map(|a| (score - a.random) / (a.reference - a.random))
    }

    /// One sentence for captions: what 0 and 1 are.
    #[must_use]
    pub fn describe(&self) -> String {
        let references: Vec<String> = self
            .anchors
            .iter()
            .map(|(task, a)| {
                format!(
                    "{task} {} {:.0} (random {:.0})",
                    a.reference_method.to_uppercase(),
                    a.reference,
                    a.random
                )
            })
            .collect();
        format!(
            "Scores normalised per task as (score − random) / (reference − random): 0 is a uniform random policy \
             (mean of {RANDOM_EPISODES} episodes, measured), 1 is {} in the paper's Table 2: {}.",
            self.to.describe(),
            references.join("; ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_are_the_papers_best_baseline_or_its_c2hrl() {
        assert_eq!(reference(NormaliseTo::BestBaseline, "hopper"), Some((3599.0, "sac")));
        assert_eq!(reference(NormaliseTo::BestBaseline, "ant"), Some((4608.0, "td3")));
        assert_eq!(reference(NormaliseTo::BestBaseline, "swimmer"), Some((227.0, "cerl")));
        assert_eq!(reference(NormaliseTo::PaperC2hrl, "hopper"), Some((3741.0, "c2hrl")));
        let n = Normaliser {
            to: NormaliseTo::BestBaseline,
            anchors: [(
                "hopper".to_owned(),
                Anchors { random: 20.0, reference: 3620.0, reference_method: "sac" },
            )]
            .into(),
        };
        assert_eq!(n.score("hopper", 20.0), Some(0.0));
        assert_eq!(n.score("hopper", 1820.0), Some(0.5));
        assert_eq!(n.score("ant", 1.0), None);
    }
}
