//! `c2hrl eval`: a saved policy (`policy*.safetensors`) reloaded and evaluated by the
//! protocol of spec §8 (deterministic episodes on an evaluation environment whose start
//! states come from seed + 100). At the cell's own settings it reproduces the evaluation the
//! cell recorded, to the bit.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use algorithms::env::Env;
use algorithms::evaluation::{EvalError, EvalPoint, Evaluator, StartStates};
use algorithms::policy::DeterministicPolicy;

use crate::run::results::policy_file::{self, PolicyFileError, PolicyHeader};
use crate::world::tasks::{self, LocomotionEnv, TaskError, TaskId, TaskOptions};

/// What to evaluate; `None` keeps the policy's own (its task, the cell's episodes and seed).
#[derive(Debug, Clone, Default)]
pub struct EvalRequest {
    pub task: Option<String>,
    pub episodes: Option<usize>,
    pub seed: Option<u64>,
}

/// A saved policy's evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyEvaluation {
    pub header: PolicyHeader,
    pub task: TaskId,
    pub episodes: usize,
    pub seed: u64,
    pub point: EvalPoint,
    /// Whether the returns equal the cell's recorded evaluation bit for bit, when the policy
    /// has one and was evaluated at its settings (`None` otherwise).
    pub matches_recorded: Option<bool>,
}

/// A saved policy with the task it is to act in.
#[derive(Debug)]
pub struct Loaded {
    pub policy: DeterministicPolicy,
    pub header: PolicyHeader,
    pub task: TaskId,
    pub env: LocomotionEnv,
}

/// Why a saved policy cannot be loaded into a task, or evaluated there.
#[derive(Debug, thiserror::Error)]
pub enum SavedPolicyError {
    #[error(transparent)]
    File(#[from] PolicyFileError),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error(
        "{}: a policy for {trained_on} ({} observations, {} actions) cannot act in {task} ({} observations, {} actions)",
        path.display(), policy.0, policy.1, task_sizes.0, task_sizes.1
    )]
    OtherSizes {
        path: PathBuf,
        trained_on: String,
        policy: (usize, usize),
        task: TaskId,
        task_sizes: (usize, usize),
    },
    #[error("--episodes must be at least 1")]
    NoEpisodes,
    #[error(transparent)]
    Evaluation(#[from] EvalError),
}

/// Loads the policy at `path` and makes the task it acts in: `task` if given, else its own,
/// with the task options it was trained with (another task gets Gymnasium v4's defaults); a
/// task of other observation or action sizes is an error naming both.
pub fn load(path: &Path, task: Option<&str>) -> Result<Loaded, SavedPolicyError> {
    let (policy, header) = policy_file::load(path)?;
    let task = TaskId::from_str(task.unwrap_or(&header.task))?;
    let options = if task.name() == header.task { header.env.task_options() } else { TaskOptions::default() };
    let env = tasks::make(task, options)?;
    let dims = (env.observation_dim(), env.action_dim());
    if dims != (header.observation_dim, header.action_dim) {
        return Err(SavedPolicyError::OtherSizes {
            path: path.to_owned(),
            trained_on: header.task,
            policy: (header.observation_dim, header.action_dim),
            task,
            task_sizes: dims,
        });
    }
    Ok(Loaded { policy, header, task, env })
}

/// Loads the policy at `path` and evaluates it.
pub fn evaluate(path: &Path, request: &EvalRequest) -> Result<PolicyEvaluation, SavedPolicyError> {
    let Loaded { policy, header, task, env } = load(path, request.task.as_deref())?;
    let episodes = request.episodes.unwrap_or(header.eval_episodes);
    if episodes == 0 {
        return Err(SavedPolicyError::NoEpisodes);
    }
    let seed = request.seed.unwrap_or(header.seed);
    let mut evaluator = Evaluator::new(Box::new(env), episodes, StartStates::SameEachEvaluation, seed);
    let point = evaluator.evaluate(header.env_steps, &policy)?;
    let same_settings = task.name() == header.task
        && episodes == header.eval_episodes
        && seed == header.seed
        && header.reseed_each_eval;
    let matches_recorded = header.recorded.as_ref().filter(|_| same_settings).map(|recorded| {
        let bits = |p: &EvalPoint| p.episode_returns.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
        bits(recorded) == bits(&point)
    });
    Ok(PolicyEvaluation { header, task, episodes, seed, point, matches_recorded })
}
