//! What a cell will compute, counted from its resolved configuration before it runs: the
//! environment steps each of its policies acts for (training and evaluation) and the gradient
//! iterations each of its learners runs. Times per unit come from [`super::calibrate`].
//!
//! Counts follow the methods' schedules (ALGORITHM.md §3.1, §4, §7, §10):
//! - a TD3 or SAC learner runs one iteration per own step past its warm-up (`EveryStep`,
//!   `Blocks`), or one per step of every finished episode (`EndOfEpisode`);
//! - CERL's learners each run `grad_per_step` iterations per frame once the buffer holds
//!   `burn_in` transitions;
//! - evaluations (at step 0, every `eval.freq_steps`, at the end; C2HRL: one FITNESS
//!   evaluation per iteration and one per agent before the first) are counted at the full
//!   1,000 steps per episode, an upper bound where episodes terminate early.
//!
//! Only C2HRL's work is uncertain before the run: which agent UCB selects decides how many of
//! its iterations train a learner. Its counts are a range, from "every iteration after the
//! forced generation goes to the cheapest member" to "… to the costliest".

use algorithms::agents::ea::EaConfig;
use algorithms::agents::{SacConfig, Td3Config, TrainSchedule};
use algorithms::methods::c2hrl::{C2hrlConfig, InitFitness, PoolMember};

use crate::experiment::{MethodConfig, ResolvedCell};
use crate::world::tasks::MAX_EPISODE_STEPS;

/// A part of a cell whose cost is measured on its own: one agent's configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    Td3(Td3Config),
    Sac(SacConfig),
    Ea(EaConfig),
}

impl Part {
    /// The key calibrations are shared under: configurations equal but for their discount
    /// (CERL's four learners) cost the same.
    #[must_use]
    pub fn key(&self) -> String {
        let json = match self {
            Self::Td3(c) => serde_json::to_string(&Td3Config { gamma: 0.0, ..c.clone() }),
            Self::Sac(c) => serde_json::to_string(&SacConfig { gamma: 0.0, ..c.clone() }),
            Self::Ea(c) => serde_json::to_string(c),
        };
        format!("{}:{}", self.kind(), json.unwrap_or_default())
    }

    /// `td3`, `sac` or `ea`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Td3(_) => "td3",
            Self::Sac(_) => "sac",
            Self::Ea(_) => "ea",
        }
    }
}

/// A cell's work: steps acted by each part's policy and iterations trained by each part.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Work {
    pub parts: Vec<Part>,
    /// (index into `parts`, environment steps with that policy acting).
    pub acting: Vec<(usize, f64)>,
    /// (index into `parts`, gradient iterations of that learner).
    pub updates: Vec<(usize, f64)>,
    /// The learners' updates run side by side on the cell's threads (CERL's portfolio);
    /// otherwise one after another.
    pub concurrent_updates: bool,
}

impl Work {
    fn part(&mut self, part: Part) -> usize {
        if let Some(i) = self.parts.iter().position(|p| *p == part) {
            return i;
        }
        self.parts.push(part);
        self.parts.len() - 1
    }
}

/// Gradient iterations a learner on `schedule` runs over `steps` of its own environment steps.
#[must_use]
pub fn iterations_over(schedule: TrainSchedule, steps: f64) -> f64 {
    match schedule {
        TrainSchedule::EndOfEpisode => steps,
        TrainSchedule::EveryStep { after } | TrainSchedule::Blocks { after, .. } => {
            (steps - after as f64).max(0.0)
        }
    }
}

/// Evaluations of a learning curve over `total` steps: at 0, every `freq`, and at the end.
#[must_use]
pub fn curve_evaluations(total: usize, freq: usize) -> usize {
    let freq = freq.max(1);
    1 + total / freq + usize::from(total % freq != 0)
}

/// The work of `cell`, as the possible works when the run decides it (C2HRL: one per pool
/// member that UCB could send every free iteration to; cost is linear in the allocation, so
/// these are its extremes), else one.
#[must_use]
pub fn of_cell(cell: &ResolvedCell) -> Vec<Work> {
    let total = cell.total_steps as f64;
    let eval_steps = (curve_evaluations(cell.total_steps, cell.eval.freq_steps)
        * cell.eval.episodes
        * MAX_EPISODE_STEPS) as f64;
    let mut work = Work::default();
    match &cell.config {
        MethodConfig::Td3(config) => {
            let me = work.part(Part::Td3(config.clone()));
            work.acting.push((me, total + eval_steps));
            work.updates.push((me, iterations_over(config.train_schedule(), total)));
        }
        MethodConfig::Sac(config) => {
            let me = work.part(Part::Sac(config.clone()));
            work.acting.push((me, total + eval_steps));
            work.updates.push((me, iterations_over(config.train_schedule(), total)));
        }
        MethodConfig::Ea(config) => {
            let me = work.part(Part::Ea(config.clone()));
            work.acting.push((me, total + eval_steps));
        }
        MethodConfig::Cerl { cerl, learners, population } => {
            // The population and the learners' rollouts share the budget; both act with
            // actors of one architecture, so the population's stands for both.
            let actors = work.part(Part::Ea(population.clone()));
            work.acting.push((actors, total + eval_steps));
            let trained = (total - cerl.burn_in as f64).max(0.0) * cerl.grad_per_step;
            work.concurrent_updates = true;
            for learner in learners {
                let me = work.part(Part::Td3(learner.clone()));
                work.updates.push((me, trained));
            }
        }
        MethodConfig::C2hrl { c2hrl, td3, sac, ea } => {
            return (0..c2hrl.agents.len()).map(|to| c2hrl_work(c2hrl, (td3, sac, ea), to)).collect();
        }
    }
    vec![work]
}

/// C2HRL (§7) when every iteration after the forced generation goes to member `to`:
/// iterations of T steps, each ending with a FITNESS evaluation; the running RL member trains
/// on its own schedule (every RL member, with `learn_non_chosen`).
fn c2hrl_work(c2hrl: &C2hrlConfig, (td3, sac, ea): (&Td3Config, &SacConfig, &EaConfig), to: usize) -> Work {
    let mut work = Work::default();
    let iteration = c2hrl.iteration_steps.max(1) as f64;
    let iterations = (c2hrl.total_steps as f64 / iteration).ceil();
    let forced = (c2hrl.agents.len() as f64).min(iterations);
    let fitness_steps = (c2hrl.fitness_eval_episodes * MAX_EPISODE_STEPS) as f64;
    // Before the first iteration every member is evaluated once (D-6's eval_untrained).
    let initial = if c2hrl.init_fitness == InitFitness::EvalUntrained { fitness_steps } else { 0.0 };
    for (i, member) in c2hrl.agents.iter().enumerate() {
        let (part, schedule) = match member {
            PoolMember::Td3 => (work.part(Part::Td3(td3.clone())), Some(td3.train_schedule())),
            PoolMember::Sac => (work.part(Part::Sac(sac.clone())), Some(sac.train_schedule())),
            PoolMember::Ea => (work.part(Part::Ea(ea.clone())), None),
        };
        let own = f64::from(u8::from((i as f64) < forced)) + if i == to { iterations - forced } else { 0.0 };
        work.acting.push((part, initial + own * (iteration + fitness_steps)));
        if let Some(schedule) = schedule {
            let updates = if c2hrl.learn_non_chosen {
                iterations * iteration
            } else {
                iterations_over(schedule, own * iteration)
            };
            work.updates.push((part, updates));
        }
    }
    work
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_count_iterations_past_their_warm_up() {
        assert_eq!(iterations_over(TrainSchedule::EndOfEpisode, 1_000.0), 1_000.0);
        assert_eq!(iterations_over(TrainSchedule::EveryStep { after: 100 }, 1_000.0), 900.0);
        assert_eq!(iterations_over(TrainSchedule::Blocks { after: 1_000, every: 50 }, 500.0), 0.0);
    }

    #[test]
    fn a_curve_evaluates_at_zero_every_freq_and_at_the_end() {
        assert_eq!(curve_evaluations(1_000, 100), 11);
        assert_eq!(curve_evaluations(1_050, 100), 12);
    }
}
