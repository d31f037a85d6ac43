//! A learner on its own (the `td3` and `sac` methods; §3.5, §4): its behaviour policy
//! collects experience into its own replay memory and it trains on its native schedule.
//! It is measured by [`super::Measured`] (its deterministic policy per §8, at step 0, every
//! `eval.freq_steps` and at the budget), which also stops it; nothing here depends on the
//! budget, so a run continued past its budget is the longer run.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::diagnostics::Diagnostics;
use super::measurement::Deployable;
use super::{Advance, MethodError, Observer, Pause, Resumable};
use crate::agents::Learner;
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::policy::DeterministicPolicy;
use crate::replay::ReplayMemory;

/// Progress is reported every this many steps.
const PROGRESS_EVERY: usize = 1_000;

/// A standalone run's whole state between two environment steps: with the environment's
/// and the evaluator's, everything its future depends on (what a checkpoint holds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Standalone<L> {
    pub learner: L,
    pub memory: ReplayMemory,
    reset_rng: ChaCha8Rng,
    /// Steps taken, and steps and return of the episode in progress.
    steps: usize,
    episode_len: usize,
    episode_return: f64,
    /// The first episode has started.
    started: bool,
    pub diagnostics: Diagnostics,
}

impl<L: Learner> Standalone<L> {
    /// A run of `learner`, storing into `memory`.
    #[must_use]
    pub fn new(learner: L, memory: ReplayMemory, reset_rng: ChaCha8Rng) -> Self {
        Self {
            learner,
            memory,
            reset_rng,
            steps: 0,
            episode_len: 0,
            episode_return: 0.0,
            started: false,
            diagnostics: Diagnostics::default(),
        }
    }

    /// The same run, closing a window of update diagnostics every `every_steps` steps.
    #[must_use]
    pub fn with_diagnostics(self, every_steps: usize) -> Self {
        Self { diagnostics: Diagnostics::every(every_steps), ..self }
    }
}

/// Steps until the pause (the measurement's, at the latest its budget) says stop; it never
/// ends by itself.
impl<L: Learner> Resumable for Standalone<L> {
    type Output = Vec<EvalPoint>;

    fn env_steps(&self) -> usize {
        self.steps
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        _evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<Vec<EvalPoint>>, MethodError> {
        let learner = &mut self.learner;
        if !self.started {
            env.reset(&mut self.reset_rng)?;
            self.started = true;
        }
        let mut obs = vec![0.0; env.observation_dim()];
        let mut action = vec![0.0; env.action_dim()];
        loop {
            if pause.now(self.steps) {
                return Ok(Advance::Paused);
            }
            let step = self.steps;
            obs.copy_from_slice(env.observation());
            learner.behaviour_action(&obs, &mut action)?;
            let outcome = env.step(&action)?;
            // d = 1 only at a true terminal state; time-limit ends bootstrap (§1.2).
            self.memory.push(&obs, &action, outcome.reward, env.observation(), outcome.terminated);
            self.episode_len += 1;
            self.episode_return += outcome.reward;
            let iterations = learner.schedule().iterations_due(step, outcome.done(), self.episode_len);
            if iterations > 0 {
                let mut source: &ReplayMemory = &self.memory;
                learner.train(iterations, &mut source)?;
            }
            if outcome.done() {
                self.diagnostics.episode(step + 1, learner.name(), self.episode_return, self.episode_len);
                env.reset(&mut self.reset_rng)?;
                self.episode_len = 0;
                self.episode_return = 0.0;
            }
            self.steps = step + 1;
            if self.diagnostics.window_ends(self.steps) {
                self.diagnostics.take(self.steps, learner.name(), learner);
            }
            if self.steps % PROGRESS_EVERY == 0 {
                observer.progress(self.steps);
            }
        }
    }
}

impl<L: Learner> Deployable for Standalone<L> {
    fn deployed_policy(&self) -> DeterministicPolicy {
        self.learner.deterministic_policy()
    }

    fn stopped_output(&self, curve: Vec<EvalPoint>) -> Vec<EvalPoint> {
        curve
    }

    fn closed_diagnostics(&self) -> Diagnostics {
        let learner: &dyn Learner = &self.learner;
        self.diagnostics.closed_at(self.steps, [(learner.name().to_owned(), learner)])
    }
}
