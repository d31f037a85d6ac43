//! Timing on this machine what one unit of a cell's work costs: an environment step with a
//! part's deterministic policy acting, and one gradient iteration of a learner, per task.
//! Each (task, part) is measured once, however many cells share it, on a replay memory of
//! random-policy transitions of the task itself.

use std::collections::BTreeMap;
use std::time::Instant;

use algorithms::agents::{AgentError, Learner};
use algorithms::env::Env;
use algorithms::policy::{DeterministicPolicy, NonFiniteAction, PolicyScratch};
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

use super::work::Part;
use crate::experiment::EnvOptions;
use crate::run::bench::learner::fill_randomly;
use crate::run::method_state::{Dims, ea, sac, td3};
use crate::world::tasks::{self, LocomotionEnv, TaskError, TaskId};

/// Steps timed with each policy acting.
const ACT_STEPS: usize = 300;
/// Random transitions the learners sample from.
const FILL_STEPS: usize = 1_000;
/// Gradient iterations run untimed first (buffers allocated, caches warm), then timed.
const WARM_UPDATES: usize = 10;
const TIMED_UPDATES: usize = 100;

/// Which task a unit runs on: its id and options.
pub type TaskKey = (TaskId, EnvOptions);

/// Seconds per unit of work, by (task, part key).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Calibration {
    /// An environment step with the part's policy acting (forward pass, step, reset when due).
    pub act_seconds: BTreeMap<(TaskKey, String), f64>,
    /// One gradient iteration of the part (TD3 or SAC).
    pub update_seconds: BTreeMap<(TaskKey, String), f64>,
    /// Wall time the calibration itself took.
    pub took_seconds: f64,
}

impl Calibration {
    /// Measures every (task, part) of `needed` not measured yet.
    pub fn measure(&mut self, needed: &[(TaskKey, Part)]) -> Result<(), CalibrationError> {
        let start = Instant::now();
        let mut tasks: Vec<TaskKey> = needed.iter().map(|(t, _)| *t).collect();
        tasks.sort();
        tasks.dedup();
        for task in tasks {
            let mut env = tasks::make(task.0, task.1.task_options())?;
            let dims = Dims::of(&env);
            let parts: Vec<&Part> = needed.iter().filter(|(t, _)| *t == task).map(|(_, p)| p).collect();
            // One memory per task, filled only where a learner will sample it.
            let mut memory = ReplayMemory::new(env.observation_dim(), env.action_dim(), FILL_STEPS);
            if parts.iter().any(|p| !matches!(p, Part::Ea(_))) {
                fill_randomly(&mut env, &mut memory, FILL_STEPS)?;
            }
            for part in parts {
                let key = (task, part.key());
                if self.act_seconds.contains_key(&key) {
                    continue;
                }
                let (policy, learner) = build(part, &dims);
                self.act_seconds.insert(key.clone(), time_acting(&policy, &mut env)?);
                if let Some(mut learner) = learner {
                    self.update_seconds.insert(key, time_updates(learner.as_mut(), &memory)?);
                }
            }
        }
        self.took_seconds += start.elapsed().as_secs_f64();
        Ok(())
    }
}

/// The part's deterministic policy, and its learner if it has one.
fn build(part: &Part, dims: &Dims) -> (DeterministicPolicy, Option<Box<dyn Learner>>) {
    match part {
        Part::Td3(config) => {
            let learner = td3(config, dims, 0, "estimate/td3");
            (learner.deterministic_policy(), Some(Box::new(learner)))
        }
        Part::Sac(config) => {
            let learner = sac(config, dims, 0, "estimate/sac");
            (learner.deterministic_policy(), Some(Box::new(learner)))
        }
        Part::Ea(config) => (ea(config, dims, 0, "estimate/ea").deterministic_policy(), None),
    }
}

/// Seconds per environment step with `policy` acting.
fn time_acting(policy: &DeterministicPolicy, env: &mut LocomotionEnv) -> Result<f64, CalibrationError> {
    let mut rng = stream(0, "estimate/act");
    let mut scratch = PolicyScratch::default();
    let mut obs = vec![0.0; env.observation_dim()];
    let mut action = vec![0.0; env.action_dim()];
    env.reset(&mut rng).map_err(TaskError::from)?;
    let start = Instant::now();
    for _ in 0..ACT_STEPS {
        obs.copy_from_slice(env.observation());
        policy.act(&obs, &mut action, &mut scratch)?;
        if env.step(&action).map_err(TaskError::from)?.done() {
            env.reset(&mut rng).map_err(TaskError::from)?;
        }
    }
    Ok(start.elapsed().as_secs_f64() / ACT_STEPS as f64)
}

/// Seconds per gradient iteration of `learner` on `memory`.
fn time_updates(learner: &mut dyn Learner, memory: &ReplayMemory) -> Result<f64, AgentError> {
    learner.train(WARM_UPDATES, &mut &*memory)?;
    let start = Instant::now();
    learner.train(TIMED_UPDATES, &mut &*memory)?;
    Ok(start.elapsed().as_secs_f64() / TIMED_UPDATES as f64)
}

/// Why a calibration could not time a unit.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("cannot time this machine's cost per step: {0}")]
    Task(#[from] TaskError),
    #[error("cannot time this machine's cost per step: {0}")]
    Agent(#[from] AgentError),
    #[error("cannot time this machine's cost per step: {0}")]
    Policy(#[from] NonFiniteAction),
}
