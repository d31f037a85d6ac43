//! A training run in progress and its state: what `c2hrl train` and a grid cell advance, and
//! what a checkpoint saves and restores. The method's state ([`MethodState`]) plus the
//! training environment's MuJoCo state and the evaluator's stream ([`EnvState`]) are
//! everything a run's future depends on; a session is built from a
//! [`ResolvedCell`] and nothing else.

use std::time::Instant;

use algorithms::evaluation::{Evaluator, StartStates};
use algorithms::methods::{Advance, MethodError, MethodName, Never, Observer, Pause};
use rand_chacha::ChaCha8Rng;

use super::method_state::Dims;
pub use super::method_state::{MethodState, TrainResult};
use crate::experiment::ResolvedCell;
use crate::world::tasks::{self, TaskError, TaskId, TaskSnapshot};

/// Why a run could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error("cannot restore the training environment: {0}")]
    Restore(String),
    #[error("{task} / {method} / seed {seed}: {source}")]
    Run { task: TaskId, method: MethodName, seed: u64, source: MethodError },
}

/// Everything of a run that is not its method's state: where to resume besides it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvState {
    pub train: TaskSnapshot,
    /// The evaluator's start-state stream.
    pub eval_stream: ChaCha8Rng,
}

/// A training run in progress: the method's state, the training environment and the
/// evaluator. [`Session::advance`] runs it; between two calls it can be saved and restored.
#[derive(Debug)]
pub struct Session {
    cell: ResolvedCell,
    env: tasks::LocomotionEnv,
    evaluator: Evaluator,
    state: MethodState,
    /// What came before this process took the run over.
    pub history: History,
    /// When this process took it over.
    started: std::time::Instant,
}

/// A run's past across processes: where it resumed, and the time its result already embodies.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// The checkpoint steps it resumed from, in order.
    pub resumed_from: Vec<usize>,
    /// Seconds spent up to the checkpoint it resumed from (work after that checkpoint was
    /// lost with the process, and is not counted).
    pub prior_seconds: f64,
}

impl Session {
    /// A fresh run of `cell`.
    pub fn new(cell: &ResolvedCell) -> Result<Self, TrainError> {
        let (env, evaluator) = Self::environments(cell)?;
        let state = MethodState::initial(cell, &Dims::of(&env));
        Ok(Self::assemble(cell, env, evaluator, state))
    }

    /// The run of `cell` continued from a saved state.
    pub fn restore(
        cell: &ResolvedCell,
        state: MethodState,
        env_state: &EnvState,
    ) -> Result<Self, TrainError> {
        let (mut env, mut evaluator) = Self::environments(cell)?;
        env.restore(&env_state.train).map_err(|e| TrainError::Restore(e.to_string()))?;
        evaluator.set_stream(env_state.eval_stream.clone());
        Ok(Self::assemble(cell, env, evaluator, state))
    }

    /// Runs `cell` from start to end, uninterrupted: its learning curve (and C2HRL's
    /// iteration log).
    pub fn run_to_end(cell: &ResolvedCell, observer: &mut dyn Observer) -> Result<TrainResult, TrainError> {
        Ok(Self::new(cell)?.advance(observer, &mut Never)?.done())
    }

    /// A session taken over by this process now (its history is set by whoever resumes it).
    fn assemble(
        cell: &ResolvedCell,
        env: tasks::LocomotionEnv,
        evaluator: Evaluator,
        state: MethodState,
    ) -> Self {
        Self {
            cell: cell.clone(),
            env,
            evaluator,
            state,
            history: History::default(),
            started: Instant::now(),
        }
    }

    /// The training environment, and the evaluator on its own instance.
    fn environments(cell: &ResolvedCell) -> Result<(tasks::LocomotionEnv, Evaluator), TrainError> {
        let model = tasks::load_model(cell.task, &crate::world::assets::assets_dir())?;
        let options = cell.env.task_options();
        let env = tasks::LocomotionEnv::new(cell.task, options, model.clone())?;
        let eval_env = tasks::LocomotionEnv::new(cell.task, options, model)?;
        let evaluator = Evaluator::new(
            Box::new(eval_env),
            cell.eval_episodes(),
            StartStates::reseeded(cell.eval.reseed_each_eval),
            cell.seed,
        );
        Ok((env, evaluator))
    }

    /// The resolved cell this session runs.
    #[must_use]
    pub fn cell(&self) -> &ResolvedCell {
        &self.cell
    }

    /// The method's state.
    #[must_use]
    pub fn state(&self) -> &MethodState {
        &self.state
    }

    /// The environments' state.
    #[must_use]
    pub fn env_state(&self) -> EnvState {
        EnvState { train: self.env.snapshot(), eval_stream: self.evaluator.stream().clone() }
    }

    /// Environment steps taken.
    #[must_use]
    pub fn env_steps(&self) -> usize {
        self.state.env_steps()
    }

    /// Seconds the run has taken so far, across processes ([`History::prior_seconds`]).
    #[must_use]
    pub fn seconds(&self) -> f64 {
        self.history.prior_seconds + self.started.elapsed().as_secs_f64()
    }

    /// Raises the budget of a run restored at its old budget (an extension).
    ///
    /// # Errors
    /// If the method cannot be extended.
    pub fn extend_to(&mut self, total_steps: usize) -> Result<(), algorithms::methods::ExtendError> {
        self.state.extend_to(total_steps)
    }

    /// Runs until the budget is spent or `pause` says stop.
    pub fn advance(
        &mut self,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<TrainResult>, TrainError> {
        let cell = &self.cell;
        self.state.advance(&mut self.env, &mut self.evaluator, observer, pause).map_err(|source| {
            TrainError::Run { task: cell.task, method: cell.method, seed: cell.seed, source }
        })
    }
}
