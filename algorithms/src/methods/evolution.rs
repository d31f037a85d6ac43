//! The EA agent on its own (the `ea` method, Table 1): generations of fitness episodes
//! until the budget is spent, the champion of the last completed generation evaluated per §8.
//!
//! The EA can only pause between episodes, so it evaluates at the first episode end at or
//! after each multiple of `eval.freq_steps` and records the actual step count (§8), and its
//! last episode may run past the budget.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::diagnostics::Diagnostics;
use super::{Advance, Every, MethodError, Observer, Pause, Record, Resumable, evaluate_and_report};
use crate::agents::ea::Ea;
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};

/// A standalone EA run's whole state between two environment steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Evolution {
    pub ea: Ea,
    reset_rng: ChaCha8Rng,
    total_steps: usize,
    curve: Vec<EvalPoint>,
    steps: usize,
    /// When to evaluate: at the first episode end at or after each multiple of `eval.freq_steps`.
    eval_at: Every,
    /// The return so far of the episode in progress (`None` between episodes), and its steps.
    episode_return: Option<f64>,
    episode_len: usize,
    started: bool,
    /// Every fitness episode and generation (the EA has no gradient updates).
    pub diagnostics: Diagnostics,
}

impl Evolution {
    /// A run of `ea` for `total_steps` steps, evaluating its champion after each
    /// `eval_freq_steps` steps (and at 0 and at the end).
    #[must_use]
    pub fn new(ea: Ea, reset_rng: ChaCha8Rng, total_steps: usize, eval_freq_steps: usize) -> Self {
        Self {
            ea,
            reset_rng,
            total_steps,
            curve: Vec::new(),
            steps: 0,
            eval_at: Every::new(eval_freq_steps, 0),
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
        let ea = &mut self.ea;
        let mut evaluate = |steps: usize, ea: &mut Ea, observer: &mut dyn Observer| {
            evaluate_and_report(evaluator, steps, &mut |obs, action| ea.policy_action(obs, action), observer)
        };
        if !self.started {
            self.curve.push(evaluate(0, ea, observer)?);
            self.started = true;
        }
        let mut action = vec![0.0; env.action_dim()];
        while self.episode_return.is_some() || self.steps < self.total_steps {
            if self.episode_return.is_none() {
                env.reset(&mut self.reset_rng)?;
            }
            let episode_return = self.episode_return.get_or_insert(0.0);
            loop {
                if pause.now(self.steps) {
                    return Ok(Advance::Paused);
                }
                ea.act(env.observation(), &mut action)?;
                let outcome = env.step(&action)?;
                *episode_return += outcome.reward;
                self.episode_len += 1;
                self.steps += 1;
                if outcome.done() {
                    break;
                }
            }
            self.diagnostics.episode(self.steps, "ea", *episode_return, self.episode_len);
            if let Some(summary) = ea.finish_episode(*episode_return) {
                self.diagnostics.generation(self.steps, "ea", &summary);
                observer.record(Record::EaGeneration(&summary));
            }
            self.episode_return = None;
            self.episode_len = 0;
            observer.progress(self.steps);
            if self.eval_at.now(self.steps) {
                self.curve.push(evaluate(self.steps, ea, observer)?);
            }
        }
        if self.curve.last().is_some_and(|p| p.env_steps != self.steps) {
            self.curve.push(evaluate(self.steps, ea, observer)?);
        }
        Ok(Advance::Done(self.curve.clone()))
    }
}
