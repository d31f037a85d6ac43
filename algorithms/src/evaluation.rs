//! The evaluation protocol shared by every method (spec/ALGORITHMS.md §8): the method's
//! deterministic policy, on a separate evaluation environment whose start states come from
//! their own stream (seed s + 100, reseeded at every evaluation by default, so every
//! evaluation sees the same start states). Evaluation steps are never stored or counted.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agents::AgentError;
use crate::env::{Env, EnvError};
use crate::seeding::stream;

/// The evaluation protocol (`eval.*` keys).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Deterministic episodes per evaluation (the seed paper: 5).
    pub episodes: usize,
    /// Evaluate every `freq_steps` environment steps, plus at step 0 and at the end (D-28).
    pub freq_steps: usize,
    /// Restart the evaluation start-state stream at every evaluation (TD3-repo convention).
    pub reseed_each_eval: bool,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { episodes: 5, freq_steps: 10_000, reseed_each_eval: true }
    }
}

/// One point of a learning curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalPoint {
    /// Environment steps taken when the evaluation ran.
    pub env_steps: usize,
    /// Mean undiscounted return over the evaluation episodes (the curve's value).
    pub mean_return: f64,
    /// Each episode's undiscounted return, in the order the episodes ran.
    pub episode_returns: Vec<f64>,
    /// Each episode's length in environment steps (1,000 unless it terminated early: a
    /// Hopper that falls, say).
    pub episode_lengths: Vec<usize>,
}

/// Why an evaluation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("evaluation: {0}")]
    Env(#[from] EnvError),
    #[error("evaluation: {0}")]
    Agent(#[from] AgentError),
}

/// A deterministic policy: observation in, action out.
pub type Policy<'a> = dyn FnMut(&[f64], &mut [f64]) -> Result<(), AgentError> + 'a;

/// The offset of the evaluation seed from the run seed (TD3's `seed + 100`).
pub const EVAL_SEED_OFFSET: u64 = 100;

/// Runs evaluations of a policy on its own environment: `episodes` deterministic episodes
/// each, from start states of its own stream. *When* to evaluate is the method's business
/// (its `Every` schedule of `eval.freq_steps`).
pub struct Evaluator {
    env: Box<dyn Env + Send>,
    episodes: usize,
    /// Restart the start-state stream at every evaluation (`eval.reseed_each_eval`).
    reseed_each_eval: bool,
    seed: u64,
    rng: ChaCha8Rng,
    action: Vec<f64>,
}

impl std::fmt::Debug for Evaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluator")
            .field("env", &self.env.name())
            .field("episodes", &self.episodes)
            .field("reseed_each_eval", &self.reseed_each_eval)
            .finish_non_exhaustive()
    }
}

impl Evaluator {
    /// An evaluator of `episodes` episodes for the run with seed `run_seed`, on `env` (a
    /// separate instance from the training environment).
    #[must_use]
    pub fn new(env: Box<dyn Env + Send>, episodes: usize, reseed_each_eval: bool, run_seed: u64) -> Self {
        let seed = run_seed + EVAL_SEED_OFFSET;
        let rng = stream(seed, "eval/reset");
        Self { action: vec![0.0; env.action_dim()], rng, env, episodes, reseed_each_eval, seed }
    }

    /// The start-state stream at its current position (a checkpoint keeps it; evaluations
    /// run whole episodes, so nothing else of the evaluator outlives one).
    #[must_use]
    pub fn stream(&self) -> &ChaCha8Rng {
        &self.rng
    }

    /// Continues from a saved stream position.
    pub fn set_stream(&mut self, rng: ChaCha8Rng) {
        self.rng = rng;
    }

    /// Runs `episodes` deterministic episodes of `policy` and returns the curve point.
    pub fn evaluate(&mut self, env_steps: usize, policy: &mut Policy<'_>) -> Result<EvalPoint, EvalError> {
        if self.reseed_each_eval {
            self.rng = stream(self.seed, "eval/reset");
        }
        let mut returns = Vec::with_capacity(self.episodes);
        let mut lengths = Vec::with_capacity(self.episodes);
        for _ in 0..self.episodes {
            self.env.reset(&mut self.rng)?;
            let (mut total, mut length) = (0.0, 0);
            loop {
                policy(self.env.observation(), &mut self.action)?;
                let outcome = self.env.step(&self.action)?;
                total += outcome.reward;
                length += 1;
                if outcome.done() {
                    break;
                }
            }
            returns.push(total);
            lengths.push(length);
        }
        let mean_return = returns.iter().sum::<f64>() / returns.len().max(1) as f64;
        Ok(EvalPoint { env_steps, mean_return, episode_returns: returns, episode_lengths: lengths })
    }
}
