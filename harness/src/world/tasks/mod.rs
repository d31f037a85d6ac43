//! The six Gymnasium v4 locomotion tasks on MuJoCo 2.2.2 (spec/ENVIRONMENTS.md).
//!
//! One implementation, [`LocomotionEnv`], driven by the task table in [`spec`].

mod locomotion;
mod numpy_sum;
pub mod spec;

use std::path::Path;
use std::sync::Arc;

pub use locomotion::{LocomotionEnv, TaskSnapshot};
pub use numpy_sum::{numpy_sum, numpy_sum_of_squares};
pub use spec::{MAX_EPISODE_STEPS, TaskId, TaskSpec};

use crate::world::assets::{self, AssetError};
use crate::world::mujoco::{Model, MujocoError};

/// Why a task could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("unknown task {name:?}; known tasks: {known}")]
    UnknownTask { name: String, known: String },
    #[error("task {task} has no option {option} (only ant has use_contact_forces)")]
    UnsupportedOption { task: &'static str, option: &'static str },
    #[error(transparent)]
    Asset(#[from] AssetError),
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    #[error(transparent)]
    Env(#[from] algorithms::env::EnvError),
}

/// The Gymnasium v4 constructor options a task honours (`gym.make(id, **kwargs)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskOptions {
    /// End the episode when the health test fails (Gymnasium default `True`). With `false`
    /// the healthy bonus is paid only while healthy and only the time limit ends episodes.
    pub terminate_when_unhealthy: bool,
    /// Ant only: append the 84 clipped contact forces to the observation and pay the
    /// contact cost (the v4 kwarg; also the MuJoCo-1.50 flavour of Ant-v2).
    pub use_contact_forces: bool,
    /// Leave the leading root positions out of the observation (Gymnasium default `True`).
    pub exclude_current_positions: bool,
    /// Gymnasium's TimeLimit (1000 for all six tasks).
    pub max_episode_steps: usize,
}

impl Default for TaskOptions {
    fn default() -> Self {
        Self {
            terminate_when_unhealthy: true,
            use_contact_forces: false,
            exclude_current_positions: true,
            max_episode_steps: MAX_EPISODE_STEPS,
        }
    }
}

/// Loads a task's model from `assets_dir`, after verifying the file's sha256. Share the
/// result between environments of the same task (training and evaluation envs).
pub fn load_model(task: TaskId, assets_dir: &Path) -> Result<Arc<Model>, TaskError> {
    let spec = task.spec();
    let path = assets::verified_file(assets_dir, spec.xml, spec.xml_sha256)?;
    Ok(Arc::new(Model::load(&path)?))
}

/// Makes a task with the default assets folder ([`assets::assets_dir`]).
pub fn make(task: TaskId, options: TaskOptions) -> Result<LocomotionEnv, TaskError> {
    LocomotionEnv::new(task, options, load_model(task, &assets::assets_dir())?)
}
