//! One learner on one task: what `c2hrl train` runs, and what a grid cell will call.
//!
//! Seeding (spec/ALGORITHMS.md §1.7): the training env's start states come from stream
//! `env/reset` of the run seed, the agent's streams from `<method>/…`, the evaluation env's
//! from `eval/reset` of seed + 100. So the same seed gives every method the same training
//! start states, and evaluations never share a start state with training.

use std::str::FromStr;

use algorithms::agents::{AgentStreams, Learner, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::Env;
use algorithms::evaluation::{EvalConfig, EvalPoint, Evaluator};
use algorithms::methods::{MethodError, MethodName, Observer, StandaloneRun, run_standalone};
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

use crate::tasks::{self, TaskError, TaskId, TaskOptions};

/// What to train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSpec {
    pub task: TaskId,
    pub method: MethodName,
    /// A preset name of the method (`td3.preset`, `sac.preset`); `None` = the default.
    pub preset: Option<String>,
    pub seed: u64,
    pub total_steps: usize,
    pub eval: EvalConfig,
}

/// Why training could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{0}")]
    BadSpec(String),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error("{task} / {method} / seed {seed}: {source}")]
    Run { task: TaskId, method: MethodName, seed: u64, source: MethodError },
}

/// A configured learner and the replay capacity its standalone method uses.
#[derive(Debug)]
pub struct BuiltLearner {
    pub learner: Box<dyn Learner + Send>,
    pub buffer: usize,
    /// The preset actually used, by name.
    pub preset: &'static str,
}

/// Builds `method` with `preset` (or its default) for `task`'s dimensions.
pub fn build_learner(
    method: MethodName,
    preset: Option<&str>,
    task: TaskId,
    obs_dim: usize,
    bounds: algorithms::env::ActionBounds,
    seed: u64,
) -> Result<BuiltLearner, TrainError> {
    let streams = AgentStreams::new(seed, method.name());
    Ok(match method {
        MethodName::Td3 => {
            let preset =
                preset.map_or(Ok(Td3Preset::Paper2018), Td3Preset::from_str).map_err(TrainError::BadSpec)?;
            let config = Td3Config::preset(preset, task.name());
            BuiltLearner {
                buffer: config.buffer,
                preset: preset.name(),
                learner: Box::new(Td3::new(config, obs_dim, bounds, streams)),
            }
        }
        MethodName::Sac => {
            let preset =
                preset.map_or(Ok(SacPreset::Spinup2018), SacPreset::from_str).map_err(TrainError::BadSpec)?;
            let config = SacConfig::preset(preset);
            BuiltLearner {
                buffer: config.buffer,
                preset: preset.name(),
                learner: Box::new(Sac::new(config, obs_dim, bounds, streams)),
            }
        }
    })
}

/// Trains one learner on one task and returns its learning curve.
pub fn train(spec: &TrainSpec, observer: &mut dyn Observer) -> Result<Vec<EvalPoint>, TrainError> {
    if spec.eval.episodes == 0 || spec.eval.freq_steps == 0 {
        return Err(TrainError::BadSpec(
            "evaluation needs at least 1 episode and a positive frequency".into(),
        ));
    }
    let model = tasks::load_model(spec.task, &crate::assets::assets_dir())?;
    let mut env = tasks::LocomotionEnv::new(spec.task, TaskOptions::default(), model.clone())?;
    let eval_env = tasks::LocomotionEnv::new(spec.task, TaskOptions::default(), model)?;
    let BuiltLearner { mut learner, buffer, .. } = build_learner(
        spec.method,
        spec.preset.as_deref(),
        spec.task,
        env.observation_dim(),
        env.action_bounds().clone(),
        spec.seed,
    )?;
    let mut memory =
        ReplayMemory::new(env.observation_dim(), env.action_dim(), buffer.min(spec.total_steps.max(1)));
    let mut evaluator = Evaluator::new(Box::new(eval_env), spec.eval.clone(), spec.seed);
    let mut reset_rng = stream(spec.seed, "env/reset");
    let run = StandaloneRun {
        env: &mut env,
        reset_rng: &mut reset_rng,
        memory: &mut memory,
        evaluator: &mut evaluator,
        total_steps: spec.total_steps,
    };
    run_standalone(learner.as_mut(), run, observer).map_err(|source| TrainError::Run {
        task: spec.task,
        method: spec.method,
        seed: spec.seed,
        source,
    })
}
