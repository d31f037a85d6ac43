//! The EA's hyper-parameters (`ea.*` keys, ALGORITHM.md §5.2), per source: ERL's for
//! the C2HRL EA agent, CERL's for its population.

use serde::{Deserialize, Serialize};

use super::ssne::SsneVariant;

/// Where a C2HRL iteration of the EA ends (`ea.iteration_mode`, D-2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IterationMode {
    /// At the step budget T (after the running episode), like an RL agent's; a generation may
    /// span iterations.
    StepBudget,
    /// Only at a generation's end, once the budget is spent.
    WholeGenerations,
}

/// SSNE's hyper-parameters (`ea.*` keys, §5.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EaConfig {
    /// Population size N. 10.
    pub pop_size: usize,
    /// Elite fraction; elites e = max(1, ⌊fraction·N⌋). Per task (§2): Hopper 0.3, Walker2d
    /// 0.2, Ant 0.3, others 0.1.
    pub elite_fraction: f64,
    /// Fitness episodes per individual. Per task (§2): Hopper 5, Walker2d 3, others 1.
    pub num_evals: usize,
    /// Tournament size. 3.
    pub tournament_size: usize,
    /// Crossover probability of selected pairs. 0.0.
    pub crossover_prob: f64,
    /// Probability that a non-elite individual is mutated. 0.9.
    pub mutation_prob: f64,
    /// Fraction of a matrix's entries perturbed at most. 0.1.
    pub mut_frac: f64,
    /// Relative noise of an ordinary mutation. 0.1.
    pub mut_strength: f64,
    /// Probability and relative noise of a super-mutation. 0.05 and 10.
    pub super_mut_prob: f64,
    pub super_mut_strength: f64,
    /// Probability of a reset to N(0, 1) (after the super-mutation window). 0.05.
    pub reset_prob: f64,
    /// Weights are clamped to ±weight_limit. 1e6.
    pub weight_limit: f64,
    /// Hidden sizes. 128, 128 (CERL: 400, 300).
    pub hidden: Vec<usize>,
    /// At least this many elites. 1 (CERL: 2).
    pub min_elites: usize,
    /// ERL's SSNE, or CERL's (architecture, operators, migration; §6.5).
    pub variant: SsneVariant,
    /// Where its C2HRL iterations end (D-2; standalone and in CERL it has no effect).
    pub iteration_mode: IterationMode,
}

impl EaConfig {
    /// ERL's values for `task` (our task names; ERL's default branch for the others, D-31).
    #[must_use]
    pub fn for_task(task: &str) -> Self {
        let (elite_fraction, num_evals) = match task {
            "hopper" => (0.3, 5),
            "walker2d" => (0.2, 3),
            "ant" => (0.3, 1),
            _ => (0.1, 1),
        };
        Self {
            pop_size: 10,
            elite_fraction,
            num_evals,
            tournament_size: 3,
            crossover_prob: 0.0,
            mutation_prob: 0.9,
            mut_frac: 0.1,
            mut_strength: 0.1,
            super_mut_prob: 0.05,
            super_mut_strength: 10.0,
            reset_prob: 0.05,
            weight_limit: 1e6,
            hidden: vec![128, 128],
            min_elites: 1,
            variant: SsneVariant::Erl,
            iteration_mode: IterationMode::StepBudget,
        }
    }

    /// CERL's population (§6.1, §6.5; intel/cerl @ 3f6909f, `cerl.ea_constants = icml2019`):
    /// 10 actors `linear → ELU → LN-STD` (400, 300) with a sigmoid output, 2 elites, selected
    /// pairs crossed with probability 0.15, mutation fraction 0.05, reset window 0.02, clamp ±1e7.
    #[must_use]
    pub fn cerl() -> Self {
        Self {
            pop_size: 10,
            elite_fraction: 0.2,
            num_evals: 1,
            tournament_size: 3,
            crossover_prob: 0.15,
            mutation_prob: 0.9,
            mut_frac: 0.05,
            mut_strength: 0.1,
            super_mut_prob: 0.05,
            super_mut_strength: 10.0,
            reset_prob: 0.02,
            weight_limit: 1e7,
            hidden: vec![400, 300],
            min_elites: 2,
            variant: SsneVariant::Cerl,
            iteration_mode: IterationMode::StepBudget,
        }
    }

    /// CERL's population with the repository's later constants (`cerl.ea_constants =
    /// late2019`, §6.5): crossover 0.01, mutation probability 0.2, strength 0.02, fraction
    /// 0.03, super-mutation strength 1.0 and probability 0.1, reset window 0.1.
    #[must_use]
    pub fn cerl_late2019() -> Self {
        Self {
            crossover_prob: 0.01,
            mutation_prob: 0.2,
            mut_strength: 0.02,
            mut_frac: 0.03,
            super_mut_strength: 1.0,
            super_mut_prob: 0.1,
            reset_prob: 0.1,
            ..Self::cerl()
        }
    }

    /// Number of elites e = max(min_elites, ⌊elite_fraction · N⌋).
    #[must_use]
    pub fn elites(&self) -> usize {
        ((self.elite_fraction * self.pop_size as f64).floor() as usize).max(self.min_elites)
    }
}

impl EaConfig {
    /// Every number in its range (keys relative to `ea`).
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{MAX_COUNT, MAX_STEPS, count, non_negative, unit};
        count("pop_size", self.pop_size, 2, MAX_COUNT)?;
        unit("elite_fraction", self.elite_fraction)?;
        count("num_evals", self.num_evals, 1, MAX_COUNT)?;
        count("tournament_size", self.tournament_size, 1, MAX_COUNT)?;
        unit("crossover_prob", self.crossover_prob)?;
        unit("mutation_prob", self.mutation_prob)?;
        unit("mut_frac", self.mut_frac)?;
        non_negative("mut_strength", self.mut_strength)?;
        unit("super_mut_prob", self.super_mut_prob)?;
        non_negative("super_mut_strength", self.super_mut_strength)?;
        unit("reset_prob", self.reset_prob)?;
        non_negative("weight_limit", self.weight_limit)?;
        crate::check::widths("hidden", &self.hidden)?;
        count("min_elites", self.min_elites, 0, MAX_STEPS)
    }
}
