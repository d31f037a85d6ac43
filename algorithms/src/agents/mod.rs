//! The learners, one file each, and what they share: when to train, where minibatches come
//! from, their random streams, and how they fail.

pub mod ea;
pub mod sac;
mod squashed_gaussian;
pub mod stats;
pub mod td3;

use rand::RngCore;
use rand_chacha::ChaCha8Rng;

use crate::replay::{Batch, ReplayMemory};
use crate::seeding::stream;

pub use sac::{Sac, SacConfig, SacPreset};
pub use td3::{Td3, Td3Config, Td3Preset};

/// A learner that cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentError {
    #[error(
        "{agent}: {quantity} became {value} at gradient step {step}; the run diverged \
         (lower the learning rate, or check the rewards and observations for extreme values)"
    )]
    NonFinite { agent: &'static str, step: u64, quantity: &'static str, value: f64 },
    #[error("{agent}: the policy produced a non-finite action ({value}) at environment step {step}")]
    NonFiniteAction { agent: &'static str, step: usize, value: f64 },
    #[error("{agent}: the replay memory has {have} transitions; a gradient step needs at least 1")]
    EmptyMemory { agent: &'static str, have: usize },
}

/// When a learner trains, in terms of its own environment steps (§3.1, §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainSchedule {
    /// At every episode end, as many iterations as the episode had steps (TD3 paper2018,
    /// SAC spinup2018; from the first episode on, warm-up included).
    EndOfEpisode,
    /// One iteration after every step whose 0-based index is ≥ `after` (TD3 repo presets).
    EveryStep { after: usize },
    /// `every` iterations after each step whose 0-based index t has t ≥ `after` and
    /// t mod `every` = 0 (SAC spinup2020).
    Blocks { after: usize, every: usize },
}

impl TrainSchedule {
    /// Gradient iterations due after the step with 0-based index `step_index`, which was
    /// the `episode_len`-th step of its episode and ended it if `episode_over`.
    #[must_use]
    pub fn iterations_due(self, step_index: usize, episode_over: bool, episode_len: usize) -> usize {
        match self {
            Self::EndOfEpisode => {
                if episode_over {
                    episode_len
                } else {
                    0
                }
            }
            Self::EveryStep { after } => usize::from(step_index >= after),
            Self::Blocks { after, every } => {
                if step_index >= after && step_index % every == 0 {
                    every
                } else {
                    0
                }
            }
        }
    }
}

/// Where an agent's minibatches come from. Standalone agents sample their replay memory;
/// C2HRL routes each gradient step to the shared or the high-value memory.
pub trait BatchSource {
    /// Fills `batch` (uniformly, with replacement, from `rng`).
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch);
    /// Transitions available.
    fn len(&self) -> usize;
    /// Nothing to sample from.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl BatchSource for &ReplayMemory {
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch) {
        self.sample(rng, true, batch);
    }
    fn len(&self) -> usize {
        ReplayMemory::len(self)
    }
}

/// The random streams an agent owns, all derived from the run seed and the agent's name.
/// Each serialises with its position, so a restored agent draws what it would have drawn.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AgentStreams {
    /// Network initialisation.
    pub init: ChaCha8Rng,
    /// Uniform warm-up actions.
    pub warmup: ChaCha8Rng,
    /// Exploration noise (TD3) or policy sampling while acting (SAC).
    pub explore: ChaCha8Rng,
    /// Noise inside the update (TD3 target smoothing, SAC reparameterisation).
    pub update: ChaCha8Rng,
    /// Minibatch indices.
    pub sample: ChaCha8Rng,
}

impl AgentStreams {
    /// The streams of agent `name` in the run with seed `seed`.
    #[must_use]
    pub fn new(seed: u64, name: &str) -> Self {
        Self {
            init: stream(seed, &format!("{name}/init")),
            warmup: stream(seed, &format!("{name}/warmup")),
            explore: stream(seed, &format!("{name}/explore")),
            update: stream(seed, &format!("{name}/update")),
            sample: stream(seed, &format!("{name}/sample")),
        }
    }
}

/// What the methods need of a gradient-based agent (TD3, SAC).
pub trait Learner: std::fmt::Debug {
    /// The agent's name in logs and errors.
    fn name(&self) -> &'static str;
    /// Its behaviour policy for its next own environment step (uniform during warm-up,
    /// then noisy or sampled), written into `action`; counts the step.
    fn behaviour_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError>;
    /// Its deterministic policy's action: what evaluation computes with
    /// [`Self::deterministic_policy`], here on the agent's own buffers.
    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError>;
    /// Environment steps this agent has taken with its behaviour policy.
    fn env_steps(&self) -> usize;
    /// Its native training schedule.
    fn schedule(&self) -> TrainSchedule;
    /// One training call of `iterations` gradient iterations, minibatches from `source`.
    fn train(&mut self, iterations: usize, source: &mut dyn BatchSource) -> Result<(), AgentError>;
    /// Gradient iterations done so far.
    fn iterations(&self) -> u64;
    /// Floating-point operations of one gradient iteration (ALGORITHM.md §10).
    fn flops_per_iteration(&self) -> f64;
    /// Its deterministic policy as a stand-alone value, computing what `policy_action` does.
    fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy;
    /// What its updates measured since the last call, which starts a new window.
    fn take_stats(&mut self) -> stats::UpdateStats;
    /// What its updates measured in the window still open.
    fn stats(&self) -> &stats::UpdateStats;
}

/// A borrowed learner is a learner (the uninterrupted `run_standalone` lends its agent).
impl<L: Learner + ?Sized> Learner for &mut L {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn behaviour_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        (**self).behaviour_action(obs, action)
    }
    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        (**self).policy_action(obs, action)
    }
    fn env_steps(&self) -> usize {
        (**self).env_steps()
    }
    fn schedule(&self) -> TrainSchedule {
        (**self).schedule()
    }
    fn train(&mut self, iterations: usize, source: &mut dyn BatchSource) -> Result<(), AgentError> {
        (**self).train(iterations, source)
    }
    fn iterations(&self) -> u64 {
        (**self).iterations()
    }
    fn flops_per_iteration(&self) -> f64 {
        (**self).flops_per_iteration()
    }
    fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy {
        (**self).deterministic_policy()
    }
    fn stats(&self) -> &stats::UpdateStats {
        (**self).stats()
    }
    fn take_stats(&mut self) -> stats::UpdateStats {
        (**self).take_stats()
    }
}

/// Fails with `NonFinite` unless `value` is finite.
pub(crate) fn ensure_finite(
    agent: &'static str,
    step: u64,
    quantity: &'static str,
    value: f64,
) -> Result<(), AgentError> {
    if value.is_finite() { Ok(()) } else { Err(AgentError::NonFinite { agent, step, quantity, value }) }
}

/// Fails with `NonFiniteAction` unless every element of `action` is finite.
pub(crate) fn ensure_finite_action(
    agent: &'static str,
    step: usize,
    action: &[f64],
) -> Result<(), AgentError> {
    match action.iter().find(|a| !a.is_finite()) {
        Some(&value) => Err(AgentError::NonFiniteAction { agent, step, value }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::TrainSchedule;

    #[test]
    fn end_of_episode_trains_as_many_iterations_as_the_episode_had_steps() {
        let schedule = TrainSchedule::EndOfEpisode;
        assert_eq!(schedule.iterations_due(10, false, 11), 0);
        assert_eq!(schedule.iterations_due(10, true, 11), 11);
    }

    #[test]
    fn every_step_starts_at_the_warm_up_index() {
        let schedule = TrainSchedule::EveryStep { after: 10_000 };
        assert_eq!(schedule.iterations_due(9_999, false, 1), 0);
        assert_eq!(schedule.iterations_due(10_000, false, 1), 1);
    }

    #[test]
    fn blocks_run_every_nth_step_after_the_start() {
        let schedule = TrainSchedule::Blocks { after: 1_000, every: 50 };
        let total: usize = (0..2_000).map(|t| schedule.iterations_due(t, false, 1)).sum();
        // t = 1000, 1050, …, 1950: 20 blocks of 50.
        assert_eq!(total, 1_000);
        assert_eq!(schedule.iterations_due(950, false, 1), 0);
    }
}
