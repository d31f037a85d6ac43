//! The one measurement rule (spec §8, under `eval.budget = hard`): a curve point is an
//! evaluation, at exactly that environment step, of the one policy the method would deploy
//! then, chosen without looking at that evaluation, on the evaluator's start states (the same
//! for every method). Points fall at step 0, at every multiple of `eval.freq_steps`, and at
//! the budget; no method takes a step past the budget.
//!
//! [`Measured`] owns all of it: the schedule, the step-0 point, the final point and the
//! budget. It drives a method through the [`Pause`] every method already asks before each
//! environment step (a pause changes no state: the checkpoint contract), so a method measured
//! this way never evaluates for its curve itself, and nothing in its future depends on the
//! budget: a run stopped at B and continued to B′ is exactly the run to B′ (an extension),
//! because the final point at B, when B is off the schedule, is in the output only.

use serde::{Deserialize, Serialize};

use super::diagnostics::Diagnostics;
use super::{Advance, Every, ExtendError, MethodError, Observer, Pause, Resumable, evaluate_and_report};
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::policy::DeterministicPolicy;

/// What [`Measured`] needs of a method.
pub trait Deployable: Resumable {
    /// The policy the method would deploy now: TD3's actor, SAC's mean action, the champion
    /// of CERL's last complete generation, C2HRL's agent with the best latest FITNESS as it
    /// was when that FITNESS was measured. Never chosen by a curve evaluation.
    fn deployed_policy(&self) -> DeterministicPolicy;

    /// The output of the run stopped here by its budget, with `curve` as its learning curve:
    /// the units it completed (a unit in progress is left out). The state is left as it is,
    /// for an extension to continue from.
    fn stopped_output(&self, curve: Vec<EvalPoint>) -> Self::Output;

    /// The training diagnostics of the run stopped here, its learners' last windows of update
    /// statistics closed (on copies: the state is left as it is).
    fn closed_diagnostics(&self) -> Diagnostics;
}

/// A method measured by the one rule, stopping at its budget; or, for a cell of the methods
/// that can measure themselves the spec's way (`eval.budget = finish_unit`: CERL, C2HRL),
/// passing through to it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Measured<R> {
    pub run: R,
    /// `None`: the method measures itself and ends at its own budget.
    schedule: Option<Schedule>,
}

/// Where the measurement stands.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Schedule {
    budget: usize,
    every: Every,
    /// Points so far (the budget's own point, when off the schedule, is never stored here).
    curve: Vec<EvalPoint>,
}

/// Why the measured run's pause said stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Evaluate,
    Budget,
    Outer,
}

/// The pause a measured method is advanced with: a due evaluation first (so that a point
/// on the schedule at the budget is a regular point, stored in the state), then the budget,
/// then the caller's own pause (a checkpoint).
struct Stops<'a> {
    budget: usize,
    every: &'a mut Every,
    outer: &'a mut dyn Pause,
    why: Option<Stop>,
}

impl Pause for Stops<'_> {
    fn now(&mut self, env_steps: usize) -> bool {
        self.why = if self.every.now(env_steps) {
            Some(Stop::Evaluate)
        } else if env_steps >= self.budget {
            Some(Stop::Budget)
        } else if self.outer.now(env_steps) {
            Some(Stop::Outer)
        } else {
            None
        };
        self.why.is_some()
    }
}

impl<R: Deployable> Measured<R> {
    /// `run`, evaluated every `freq_steps` steps, stopped at `budget`.
    #[must_use]
    pub fn new(run: R, budget: usize, freq_steps: usize) -> Self {
        // Due at step 0 as well: the method is asked before its first step, once what it
        // deploys exists (C2HRL's untrained agents have their FITNESS then).
        let schedule = Schedule { budget, every: Every::from_zero(freq_steps), curve: Vec::new() };
        Self { run, schedule: Some(schedule) }
    }

    /// `run` measuring itself.
    #[must_use]
    pub fn by_itself(run: R) -> Self {
        Self { run, schedule: None }
    }

    /// The budget it stops at (`None` if the method measures itself).
    #[must_use]
    pub fn budget(&self) -> Option<usize> {
        self.schedule.as_ref().map(|s| s.budget)
    }

    /// The same run with a larger budget: the extension of a run stopped at its budget.
    ///
    /// # Errors
    /// If the method measures itself (its schedule has its own budget), or `budget` is below
    /// the steps already taken.
    pub fn extend_to(&mut self, budget: usize) -> Result<(), ExtendError> {
        let taken = self.run.env_steps();
        let Some(schedule) = self.schedule.as_mut() else {
            return Err(ExtendError::MeasuresItself);
        };
        if budget < taken {
            return Err(ExtendError::Shrinks { taken, budget });
        }
        schedule.budget = budget;
        Ok(())
    }
}

impl<R: Deployable> Resumable for Measured<R> {
    type Output = R::Output;

    fn env_steps(&self) -> usize {
        self.run.env_steps()
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<R::Output>, MethodError> {
        let Some(schedule) = self.schedule.as_mut() else {
            return self.run.advance(env, evaluator, observer, pause);
        };
        let run = &mut self.run;
        loop {
            let Schedule { budget, every, curve } = &mut *schedule;
            let mut stops = Stops { budget: *budget, every, outer: pause, why: None };
            let advanced = run.advance(env, evaluator, observer, &mut stops)?;
            let why = stops.why;
            match (advanced, why) {
                // Under `Stops` a measured method never ends by itself.
                (Advance::Done(output), _) => return Ok(Advance::Done(output)),
                (Advance::Paused, Some(Stop::Evaluate)) => {
                    let point =
                        evaluate_and_report(evaluator, run.env_steps(), &run.deployed_policy(), observer)?;
                    curve.push(point);
                }
                (Advance::Paused, Some(Stop::Budget)) => {
                    let mut curve = curve.clone();
                    if curve.last().is_some_and(|p| p.env_steps != *budget) {
                        let point = evaluator.evaluate_aside(*budget, &run.deployed_policy())?;
                        observer.evaluation(&point);
                        curve.push(point);
                    }
                    return Ok(Advance::Done(run.stopped_output(curve)));
                }
                (Advance::Paused, Some(Stop::Outer) | None) => return Ok(Advance::Paused),
            }
        }
    }
}
