//! The evaluation protocol shared by every method (ALGORITHM.md §8): the method's
//! deterministic policy, on a separate evaluation environment whose start states come from
//! their own stream (seed s + 100, reseeded at every evaluation by default, so every
//! evaluation sees the same start states). Evaluation steps are never stored or counted.
//!
//! An evaluation's episodes run side by side on the cell's threads, each on its own fork of
//! the evaluation environment, the forks reset in episode order from that one stream: the
//! returns are the ones the episodes give one after another, whatever the thread count.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::{Env, EnvError};
use crate::policy::{DeterministicPolicy, PolicyScratch};
use crate::seeding::stream;
use crate::side_by_side::{self, Failure, Forks};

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
    /// What the budget means for methods that work in units (generations, iterations):
    /// recorded only when it is not `finish_unit`, so that earlier cells keep their hashes.
    #[serde(skip_serializing_if = "BudgetRule::is_finish_unit")]
    pub budget: BudgetRule,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { episodes: 5, freq_steps: 10_000, reseed_each_eval: true, budget: BudgetRule::FinishUnit }
    }
}

impl EvalConfig {
    /// Every number in its range (keys relative to `eval`).
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{MAX_COUNT, MAX_STEPS, count};
        count("episodes", self.episodes, 1, MAX_COUNT)?;
        count("freq_steps", self.freq_steps, 1, MAX_STEPS)
    }
}

/// Where a run stops and when its curve is measured (`eval.budget`).
///
/// TD3 and SAC stop at `total_steps` and are measured at every multiple of `eval.freq_steps`
/// under either rule; the rules differ for the methods that work in units.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BudgetRule {
    /// Spec §8 as written: a generation (CERL, the EA) or iteration (C2HRL) running at the
    /// budget finishes, and such methods are evaluated at the first unit end at or after each
    /// multiple of `eval.freq_steps`, so their last points may lie past the budget.
    #[default]
    FinishUnit,
    /// No environment step past `total_steps`: the unit in progress at the budget ends
    /// there, its partial work never becoming a new champion, and every method is evaluated
    /// at exactly every multiple of `eval.freq_steps` and at `total_steps`, the policy it
    /// would deploy at that step ([`crate::methods::Measured`]).
    Hard,
}

impl BudgetRule {
    /// Whether this is the default rule (serde's `skip_serializing_if` passes a reference).
    #[allow(clippy::trivially_copy_pass_by_ref)]
    #[must_use]
    pub fn is_finish_unit(&self) -> bool {
        *self == Self::FinishUnit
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
    #[error(
        "evaluation at environment step {env_steps}: the {agent} policy's action became {value} at \
         step {step} of evaluation episode {episode}; the run diverged (lower the learning rate, or \
         check the rewards and observations for extreme values)"
    )]
    NonFiniteAction { agent: String, env_steps: usize, episode: usize, step: usize, value: f64 },
}

/// The name of the curve's start-state stream under the evaluation seed.
const START_STATES: &str = "eval/reset";

/// The offset of the evaluation seed from the run seed (TD3's `seed + 100`).
pub const EVAL_SEED_OFFSET: u64 = 100;

/// Where each evaluation's episodes start (`eval.reseed_each_eval`, §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartStates {
    /// Every evaluation restarts the start-state stream: the same start states each time, so
    /// two points of a curve differ only by the policy (`reseed_each_eval = true`).
    SameEachEvaluation,
    /// One stream continues across evaluations: new start states each time.
    FreshEachEvaluation,
}

impl StartStates {
    /// The reading of `eval.reseed_each_eval`.
    #[must_use]
    pub fn reseeded(reseed_each_eval: bool) -> Self {
        if reseed_each_eval { Self::SameEachEvaluation } else { Self::FreshEachEvaluation }
    }
}

/// Runs evaluations of a policy on its own environment: `episodes` deterministic episodes
/// each, from start states of its own stream. *When* to evaluate is the method's business
/// (its `Every` schedule of `eval.freq_steps`).
pub struct Evaluator {
    env: Box<dyn Env + Send>,
    episodes: usize,
    starts: StartStates,
    seed: u64,
    rng: ChaCha8Rng,
    /// What the episodes run on (not state: each starts from a reset).
    forks: Forks,
}

impl std::fmt::Debug for Evaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluator")
            .field("env", &self.env.name())
            .field("episodes", &self.episodes)
            .field("starts", &self.starts)
            .finish_non_exhaustive()
    }
}

impl Evaluator {
    /// An evaluator of `episodes` episodes for the run with seed `run_seed`, on `env` (a
    /// separate instance from the training environment).
    #[must_use]
    pub fn new(env: Box<dyn Env + Send>, episodes: usize, starts: StartStates, run_seed: u64) -> Self {
        let seed = run_seed + EVAL_SEED_OFFSET;
        let rng = stream(seed, START_STATES);
        Self { rng, env, episodes, starts, seed, forks: Forks::default() }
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

    /// Runs `episodes` deterministic episodes of `policy`, side by side on the cell's
    /// threads, and returns the curve point.
    ///
    /// # Errors
    /// If an episode's action is not finite or the environment fails; the first such episode
    /// in order is the one reported, as if they had run one after another.
    pub fn evaluate(
        &mut self,
        env_steps: usize,
        policy: &DeterministicPolicy,
    ) -> Result<EvalPoint, EvalError> {
        if self.starts == StartStates::SameEachEvaluation {
            self.rng = stream(self.seed, START_STATES);
        }
        run_episodes(&mut *self.env, &mut self.forks, &mut self.rng, self.episodes, env_steps, policy)
    }

    /// As [`Self::evaluate`], but leaving the start-state stream where it was: a point the
    /// run's future must not depend on (the budget's own point, which an extension of the
    /// run does not have).
    ///
    /// # Errors
    /// As [`Self::evaluate`].
    pub fn evaluate_aside(
        &mut self,
        env_steps: usize,
        policy: &DeterministicPolicy,
    ) -> Result<EvalPoint, EvalError> {
        let mut starts = match self.starts {
            StartStates::SameEachEvaluation => stream(self.seed, START_STATES),
            StartStates::FreshEachEvaluation => self.rng.clone(),
        };
        run_episodes(&mut *self.env, &mut self.forks, &mut starts, self.episodes, env_steps, policy)
    }

    /// The stream of start states of another evaluation of this run, independent of the
    /// curve's (`name` under seed s + 100): C2HRL's FITNESS under `c2hrl.eval_policy =
    /// deployed`, so that selecting the agent and reporting its score share no noise.
    #[must_use]
    pub fn independent_starts(&self, name: &str) -> ChaCha8Rng {
        stream(self.seed, name)
    }

    /// As [`Self::evaluate`], but `episodes` episodes from start states drawn from `starts`
    /// (the evaluator's environment, none of its stream).
    ///
    /// # Errors
    /// As [`Self::evaluate`].
    pub fn evaluate_from(
        &mut self,
        starts: &mut ChaCha8Rng,
        episodes: usize,
        env_steps: usize,
        policy: &DeterministicPolicy,
    ) -> Result<EvalPoint, EvalError> {
        run_episodes(&mut *self.env, &mut self.forks, starts, episodes, env_steps, policy)
    }
}

/// `episodes` deterministic episodes of `policy` side by side on forks of `env`, their start
/// states drawn in episode order from `starts`: the curve point.
fn run_episodes(
    env: &mut dyn Env,
    forks: &mut Forks,
    starts: &mut ChaCha8Rng,
    episodes: usize,
    env_steps: usize,
    policy: &DeterministicPolicy,
) -> Result<EvalPoint, EvalError> {
    let scratches = (0..episodes).map(|_| PolicyScratch::default()).collect();
    let act = |scratch: &mut PolicyScratch, obs: &[f64], action: &mut [f64]| {
        policy.write_action(obs, action, scratch);
    };
    let ran = side_by_side::episodes(env, forks, starts, scratches, &act)?;
    let mut returns = Vec::with_capacity(ran.len());
    let mut lengths = Vec::with_capacity(ran.len());
    for (episode, ran) in ran.into_iter().enumerate() {
        match ran.failure {
            None => {}
            Some(Failure::Env(error)) => return Err(error.into()),
            Some(Failure::Action { step, value }) => {
                let agent = policy.agent.clone();
                return Err(EvalError::NonFiniteAction { agent, env_steps, episode, step, value });
            }
        }
        returns.push(ran.episode_return);
        lengths.push(ran.length);
    }
    let mean_return = returns.iter().sum::<f64>() / returns.len().max(1) as f64;
    Ok(EvalPoint { env_steps, mean_return, episode_returns: returns, episode_lengths: lengths })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Pendulum;
    use crate::nn::{Activation, Init, Mlp, Norm};
    use crate::policy::ActionMap;

    fn policy() -> DeterministicPolicy {
        let network = Mlp::with_sizes(
            &[3, 16, 1],
            Activation::Relu,
            Norm::None,
            Activation::Tanh,
            Init::Torch,
            &mut stream(5, "init"),
        );
        DeterministicPolicy {
            agent: "td3".into(),
            networks: vec![network],
            map: ActionMap::Scaled { scale: 2.0, onto: None },
        }
    }

    fn evaluate_on(threads: usize, policy: &DeterministicPolicy) -> Result<EvalPoint, EvalError> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 4, StartStates::SameEachEvaluation, 9);
        pool.install(|| evaluator.evaluate(3_000, policy))
    }

    /// Side by side, the episodes start where they would one after another and return what
    /// they would: the reference here is that loop, written out on one environment.
    #[test]
    fn episodes_side_by_side_return_what_they_return_one_after_another() {
        let policy = policy();
        let mut env = Pendulum::new();
        let mut rng = stream(9 + EVAL_SEED_OFFSET, "eval/reset");
        let (mut scratch, mut action) = (PolicyScratch::default(), vec![0.0]);
        let mut expected = Vec::new();
        for _ in 0..4 {
            env.reset(&mut rng).unwrap();
            let mut total = 0.0;
            loop {
                policy.act(env.observation(), &mut action, &mut scratch).unwrap();
                let outcome = env.step(&action).unwrap();
                total += outcome.reward;
                if outcome.done() {
                    break;
                }
            }
            expected.push(total.to_bits());
        }
        for threads in [1, 2, 4] {
            let point = evaluate_on(threads, &policy).unwrap();
            let got: Vec<u64> = point.episode_returns.iter().map(|r| r.to_bits()).collect();
            assert_eq!(got, expected, "{threads} threads");
            assert_eq!(point.env_steps, 3_000);
        }
    }

    #[test]
    fn a_non_finite_action_names_the_policy_the_episode_and_the_step() {
        let mut policy = policy();
        policy.networks[0].params_mut().fill(f32::NAN);
        let error = evaluate_on(2, &policy).unwrap_err();
        assert!(
            matches!(error, EvalError::NonFiniteAction { env_steps: 3_000, episode: 0, step: 0, .. }),
            "{error}"
        );
        let message = error.to_string();
        assert!(
            message.contains("the td3 policy's action became NaN at step 0 of evaluation episode 0"),
            "{message}"
        );
    }
}
