//! What a table row names: a method spends an environment-step budget and reports its
//! learning curve to an [`Observer`]. Methods never write files.

pub mod c2hrl;
pub mod cerl;
pub mod diagnostics;
mod evolution;
mod measurement;
mod standalone;
mod trajectory;

use serde::{Deserialize, Serialize};

pub use evolution::Evolution;
pub use measurement::{Deployable, Measured};
pub use standalone::Standalone;

pub(crate) use trajectory::Trajectory;

use crate::agents::AgentError;
use crate::env::Env;
use crate::env::EnvError;
use crate::evaluation::{EvalError, EvalPoint, Evaluator};
use crate::named::{Named, parse_named};
use crate::policy::DeterministicPolicy;

/// Receives what a running method reports.
pub trait Observer {
    /// A new point of the learning curve.
    fn evaluation(&mut self, _point: &EvalPoint) {}
    /// Environment steps taken so far (called about every 1,000 steps, for progress bars).
    fn progress(&mut self, _env_steps: usize) {}
    /// A unit of the method's own structure finished (an iteration, a generation).
    fn record(&mut self, _record: Record<'_>) {}
}

/// A method's own record of its run, reported as each unit finishes: what its log files and
/// Table 3 are made of. One enum for every method, so that an observer sees them all.
#[derive(Debug, Clone, Copy)]
pub enum Record<'a> {
    /// A C2HRL iteration, with the selection that followed its generation (§7.13).
    C2hrlIteration(&'a c2hrl::IterationRecord),
    /// A CERL generation: its rollout allocation, fitness, training and UCB scores (§6.6).
    CerlGeneration(&'a cerl::GenerationRecord),
    /// A generation of the standalone EA (§5.4): every individual's fitness.
    EaGeneration(&'a crate::agents::ea::GenerationSummary),
}

/// Where a run may stop so that its state can be saved: asked before every training
/// environment step (with the steps taken so far). Stopping there and going on later, in this
/// process or after a checkpoint round trip, gives the same run bit for bit: a pause changes
/// no state (the checkpoint contract, tested for every method).
pub trait Pause {
    /// Stop before the next step?
    fn now(&mut self, env_steps: usize) -> bool;
}

/// Never pauses: an uninterrupted run.
#[derive(Debug, Default, Clone, Copy)]
pub struct Never;
impl Pause for Never {
    fn now(&mut self, _env_steps: usize) -> bool {
        false
    }
}

/// Due once at (or, if a step count is skipped, just after) every multiple of `every` steps;
/// `every` = 0 is never due. It is the one schedule of the code base: a method's evaluations
/// (a method state owns one, built from `eval.freq_steps`) and, with a stop flag, the
/// harness's checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Every {
    every: usize,
    next: usize,
}

impl Every {
    /// For a run now at `env_steps`: the first pause is at the next multiple of `every`.
    #[must_use]
    pub fn new(every: usize, env_steps: usize) -> Self {
        let mut pause = Self { every, next: 0 };
        pause.next_after(env_steps);
        pause
    }

    /// Due at step 0 too, then at every multiple of `every`.
    #[must_use]
    pub fn from_zero(every: usize) -> Self {
        Self { every, next: 0 }
    }

    fn next_after(&mut self, env_steps: usize) {
        self.next = env_steps.checked_div(self.every).map_or(usize::MAX, |k| (k + 1) * self.every);
    }
}

impl Pause for Every {
    fn now(&mut self, env_steps: usize) -> bool {
        let due = env_steps >= self.next;
        if due {
            // Asked again at this step (the resumed run's first question), it says go on.
            self.next_after(env_steps);
        }
        due
    }
}

/// A method's run in progress: everything its future depends on (with the environment's and
/// the evaluator's state), advanced until its budget is spent or a [`Pause`] says stop. Every
/// implementation serialises, so that a stopped run can be saved and resumed.
pub trait Resumable {
    /// What a finished run produced.
    type Output;

    /// Runs on from where the last call stopped, on `env` (the training environment, in the
    /// state the last call left it or restored to it) with `evaluator`.
    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<Self::Output>, MethodError>;

    /// Environment steps taken so far.
    fn env_steps(&self) -> usize;
}

/// Runs `run` from where it stands to the end of its budget, never pausing: the one way to run
/// a method uninterrupted (a paused run is advanced with [`Resumable::advance`] itself).
pub fn run_to_end<R: Resumable + ?Sized>(
    run: &mut R,
    env: &mut dyn Env,
    evaluator: &mut Evaluator,
    observer: &mut dyn Observer,
) -> Result<R::Output, MethodError> {
    Ok(run.advance(env, evaluator, observer, &mut Never)?.done())
}

/// Evaluates `policy` at `env_steps` and reports the point to `observer`.
pub(crate) fn evaluate_and_report(
    evaluator: &mut Evaluator,
    env_steps: usize,
    policy: &DeterministicPolicy,
    observer: &mut dyn Observer,
) -> Result<EvalPoint, MethodError> {
    let point = evaluator.evaluate(env_steps, policy)?;
    observer.evaluation(&point);
    Ok(point)
}

/// How far a call of a method's `advance` got.
#[derive(Debug, Clone, PartialEq)]
pub enum Advance<T> {
    /// The budget is spent: the run's result.
    Done(T),
    /// [`Pause`] said stop; the state is consistent and can be saved or advanced again.
    Paused,
}

impl<T> Advance<T> {
    /// The result of a run that cannot pause.
    ///
    /// # Panics
    /// If it paused.
    #[must_use]
    pub fn done(self) -> T {
        match self {
            Self::Done(result) => result,
            Self::Paused => panic!("a run advanced with `Never` paused"),
        }
    }
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;
impl Observer for Silent {}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Agent(#[from] AgentError),
    #[error(transparent)]
    Eval(#[from] EvalError),
}

/// Why a complete run cannot be continued to a larger budget and be exactly the longer run
/// (the cell's extension): something in its schedule depends on the budget besides where it
/// stops.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExtendError {
    #[error("the EA's last episode ends at its budget")]
    EaLastEpisode,
    /// CERL or C2HRL finishes its unit (generation, iteration) past the budget unless the
    /// key `unless` says otherwise.
    #[error("{method} finishes its {unit} past the budget unless {unless}")]
    FinishesItsUnit { method: &'static str, unit: &'static str, unless: &'static str },
    #[error("a run measuring itself (eval.budget = finish_unit) ends at its own budget")]
    MeasuresItself,
    #[error("C2HRL's growth (Eq. 8) divides by the budget unless c2hrl.growth_horizon_steps is set")]
    GrowthDividesByBudget,
    #[error("a run at step {taken} cannot stop at {budget}: budgets only grow")]
    Shrinks { taken: usize, budget: usize },
}

/// The methods, by the names experiment files and the CLI use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodName {
    Td3,
    Sac,
    Ea,
    Cerl,
    C2hrl,
    #[serde(rename = "c2hrl-hm")]
    C2hrlHm,
    #[serde(rename = "c2hrl-gc")]
    C2hrlGc,
}

impl Named for MethodName {
    const ALL: &'static [Self] =
        &[Self::Td3, Self::Sac, Self::Ea, Self::Cerl, Self::C2hrl, Self::C2hrlHm, Self::C2hrlGc];
    const KIND: &'static str = "method";
    const FIRST_IS_DEFAULT: bool = false;
    fn name(self) -> &'static str {
        match self {
            Self::Td3 => "td3",
            Self::Sac => "sac",
            Self::Ea => "ea",
            Self::Cerl => "cerl",
            Self::C2hrl => "c2hrl",
            Self::C2hrlHm => "c2hrl-hm",
            Self::C2hrlGc => "c2hrl-gc",
        }
    }
}

impl MethodName {
    /// The C2HRL variant this name stands for, if it is one.
    #[must_use]
    pub fn c2hrl_variant(self) -> Option<c2hrl::Variant> {
        match self {
            Self::C2hrl => Some(c2hrl::Variant::Full),
            Self::C2hrlHm => Some(c2hrl::Variant::NoHighValueMemory),
            Self::C2hrlGc => Some(c2hrl::Variant::ClassicUcb),
            Self::Td3 | Self::Sac | Self::Ea | Self::Cerl => None,
        }
    }
}

impl std::fmt::Display for MethodName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for MethodName {
    type Err = crate::named::UnknownName;
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        parse_named(name)
    }
}
