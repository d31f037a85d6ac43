//! A learner on its own (the `td3` and `sac` methods; §3.5, §4): its behaviour policy
//! collects experience into its own replay memory, it trains on its native schedule, and
//! its deterministic policy is evaluated per §8.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::diagnostics::Diagnostics;
use super::{Advance, Every, MethodError, Observer, Pause, Resumable, evaluate_and_report};
use crate::agents::Learner;
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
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
    total_steps: usize,
    /// When to evaluate: every `eval.freq_steps` steps.
    eval_at: Every,
    curve: Vec<EvalPoint>,
    /// Steps taken, and steps and return of the episode in progress.
    steps: usize,
    episode_len: usize,
    episode_return: f64,
    /// The step-0 evaluation is done and the first episode has started.
    started: bool,
    pub diagnostics: Diagnostics,
}

impl<L: Learner> Standalone<L> {
    /// A run of `learner` for `total_steps` steps, storing into `memory`, evaluating every
    /// `eval_freq_steps` steps (and at 0 and at the end).
    #[must_use]
    pub fn new(
        learner: L,
        memory: ReplayMemory,
        reset_rng: ChaCha8Rng,
        total_steps: usize,
        eval_freq_steps: usize,
    ) -> Self {
        Self {
            learner,
            memory,
            reset_rng,
            total_steps,
            eval_at: Every::new(eval_freq_steps, 0),
            curve: Vec::new(),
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

/// The learning curve: an evaluation before training, one every `eval.freq_steps`, one at
/// the end.
impl<L: Learner> Resumable for Standalone<L> {
    type Output = Vec<EvalPoint>;

    fn env_steps(&self) -> usize {
        self.steps
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<Vec<EvalPoint>>, MethodError> {
        let learner = &mut self.learner;
        let mut evaluate = |steps: usize, learner: &mut L, observer: &mut dyn Observer| {
            evaluate_and_report(evaluator, steps, &learner.deterministic_policy(), observer)
        };
        if !self.started {
            self.curve.push(evaluate(0, learner, observer)?);
            env.reset(&mut self.reset_rng)?;
            self.started = true;
        }
        let mut obs = vec![0.0; env.observation_dim()];
        let mut action = vec![0.0; env.action_dim()];
        while self.steps < self.total_steps {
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
            if self.eval_at.now(self.steps) {
                self.curve.push(evaluate(self.steps, learner, observer)?);
            }
            if self.steps % PROGRESS_EVERY == 0 {
                observer.progress(self.steps);
            }
        }
        if self.curve.last().is_some_and(|p| p.env_steps != self.total_steps) {
            self.curve.push(evaluate(self.total_steps, learner, observer)?);
        }
        self.diagnostics.take(self.total_steps, learner.name(), learner);
        Ok(Advance::Done(self.curve.clone()))
    }
}
