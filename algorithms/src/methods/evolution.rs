//! The EA agent on its own (the `ea` method, Table 1): generations of fitness episodes
//! until the budget is spent, the champion of the last completed generation evaluated per §8.
//!
//! The EA can only pause between episodes, so it evaluates at the first episode end at or
//! after each multiple of `eval.freq_steps` and records the actual step count (§8). Its last
//! episode may run past the budget (`eval.budget = finish_unit`), or is cut at it (`hard`:
//! the cut episode counts its steps but gives no fitness, so its generation stays
//! incomplete, and the final evaluation is at the budget). Either way the last episode's
//! end depends on the budget, so a run is not extended past it.
//!
//! A generation's fitness episodes are independent of each other, so they run side by side
//! on the cell's threads ([`crate::side_by_side`]) and are then counted one by one in order,
//! exactly as if they had run one after another: the budget, the evaluations and the
//! generation's end fall on the same episodes. Episodes past the budget are dropped uncounted.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::diagnostics::Diagnostics;
use super::{Advance, Every, MethodError, Observer, Pause, Record, Resumable, evaluate_and_report};
use crate::agents::AgentError;
use crate::agents::ea::{ActScratch, Ea};
use crate::env::Env;
use crate::evaluation::{BudgetRule, EvalPoint, Evaluator};
use crate::side_by_side::{self, Failure, Forks, Ran};

/// A standalone EA run's whole state between two environment steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Evolution {
    pub ea: Ea,
    reset_rng: ChaCha8Rng,
    total_steps: usize,
    #[serde(default)]
    budget_rule: BudgetRule,
    curve: Vec<EvalPoint>,
    steps: usize,
    /// When to evaluate: at the first episode end at or after each multiple of `eval.freq_steps`.
    eval_at: Every,
    /// Fitness episodes of this generation that ran side by side, still to be counted.
    #[serde(default)]
    ran: VecDeque<Ran>,
    #[serde(skip)]
    forks: Forks,
    /// The return so far of an episode in progress (`None` between episodes), and its steps:
    /// only in a checkpoint an earlier version wrote mid-episode, which resumes step by step.
    episode_return: Option<f64>,
    episode_len: usize,
    started: bool,
    /// Every fitness episode and generation (the EA has no gradient updates).
    pub diagnostics: Diagnostics,
}

impl Evolution {
    /// A run of `ea` for `total_steps` steps under `budget_rule`, evaluating its champion
    /// after each `eval_freq_steps` steps (and at 0 and at the end).
    #[must_use]
    pub fn new(ea: Ea, reset_rng: ChaCha8Rng, budget: (usize, BudgetRule), eval_freq_steps: usize) -> Self {
        let (total_steps, budget_rule) = budget;
        Self {
            ea,
            reset_rng,
            total_steps,
            budget_rule,
            curve: Vec::new(),
            steps: 0,
            eval_at: Every::new(eval_freq_steps, 0),
            ran: VecDeque::new(),
            forks: Forks::default(),
            episode_return: None,
            episode_len: 0,
            started: false,
            diagnostics: Diagnostics::default(),
        }
    }
}

/// The champion's curve, until `total_steps` are spent.
impl Resumable for Evolution {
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
        if !self.started {
            let point = self.evaluate(0, evaluator, observer)?;
            self.curve.push(point);
            self.started = true;
        }
        while self.episode_return.is_some() || !self.ran.is_empty() || self.steps < self.total_steps {
            if pause.now(self.steps) {
                return Ok(Advance::Paused);
            }
            if self.episode_return.is_some() {
                if !self.resume_episode(env, pause)? {
                    return Ok(Advance::Paused);
                }
                let episode_return = self.episode_return.take().unwrap_or(0.0);
                let length = std::mem::take(&mut self.episode_len);
                self.count(episode_return, length, evaluator, observer)?;
            } else if let Some(ran) = self.ran.pop_front() {
                if self.steps >= self.total_steps {
                    // Past the budget: one after another, these episodes would not have started.
                    self.ran.clear();
                    continue;
                }
                let left = self.total_steps - self.steps;
                if self.budget_rule == BudgetRule::Hard && ran.length > left {
                    // Cut at the budget: its steps count, its partial return is no fitness.
                    self.steps += left;
                    self.ea.count_steps(left);
                    self.ran.clear();
                    continue;
                }
                if let Some(failure) = ran.failure {
                    return Err(match failure {
                        Failure::Env(error) => error.into(),
                        Failure::Action { step, value } => {
                            let step = self.ea.env_steps() + step;
                            AgentError::NonFiniteAction { agent: "ea", step, value }.into()
                        }
                    });
                }
                self.steps += ran.length;
                self.ea.count_steps(ran.length);
                self.count(ran.episode_return, ran.length, evaluator, observer)?;
            } else {
                let ea = &self.ea;
                let actors: Vec<(usize, ActScratch)> =
                    ea.episodes_left().into_iter().map(|slot| (slot, ActScratch::default())).collect();
                let act = |(slot, scratch): &mut (usize, ActScratch), obs: &[f64], action: &mut [f64]| {
                    ea.act_in(*slot, obs, action, scratch);
                };
                self.ran =
                    side_by_side::episodes(env, &mut self.forks, &mut self.reset_rng, actors, &act)?.into();
            }
        }
        if self.curve.last().is_some_and(|p| p.env_steps != self.steps) {
            let point = self.evaluate(self.steps, evaluator, observer)?;
            self.curve.push(point);
        }
        Ok(Advance::Done(self.curve.clone()))
    }
}

impl Evolution {
    /// The champion's evaluation at `steps`.
    fn evaluate(
        &mut self,
        steps: usize,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
    ) -> Result<EvalPoint, MethodError> {
        evaluate_and_report(evaluator, steps, &self.ea.deterministic_policy(), observer)
    }

    /// Counts a finished fitness episode: its diagnostics, the EA's bookkeeping (a generation
    /// may end), progress and a due evaluation.
    fn count(
        &mut self,
        episode_return: f64,
        length: usize,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
    ) -> Result<(), MethodError> {
        self.diagnostics.episode(self.steps, "ea", episode_return, length);
        if let Some(summary) = self.ea.finish_episode(episode_return) {
            self.diagnostics.generation(self.steps, "ea", &summary);
            observer.record(Record::EaGeneration(&summary));
        }
        observer.progress(self.steps);
        if self.eval_at.now(self.steps) {
            let point = self.evaluate(self.steps, evaluator, observer)?;
            self.curve.push(point);
        }
        Ok(())
    }

    /// Runs the episode a checkpoint stopped in to its end on `env`, one step at a time;
    /// `false` if `pause` stopped it again.
    fn resume_episode(&mut self, env: &mut dyn Env, pause: &mut dyn Pause) -> Result<bool, MethodError> {
        let mut action = vec![0.0; env.action_dim()];
        let episode_return = self.episode_return.get_or_insert(0.0);
        loop {
            self.ea.act(env.observation(), &mut action)?;
            let outcome = env.step(&action)?;
            *episode_return += outcome.reward;
            self.episode_len += 1;
            self.steps += 1;
            if outcome.done() {
                return Ok(true);
            }
            if pause.now(self.steps) {
                return Ok(false);
            }
        }
    }
}
