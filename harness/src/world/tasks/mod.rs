//! The six Gymnasium v4 locomotion tasks on MuJoCo 2.2.2 (docs/TASKS.md).
//!
//! One implementation, [`LocomotionEnv`], driven by the task table in [`spec`].

mod locomotion;
mod numpy_sum;
pub mod spec;

use std::path::Path;
use std::sync::Arc;

pub use locomotion::{LocomotionEnv, TaskSnapshot, check_options};
pub use numpy_sum::{numpy_sum, numpy_sum_of_squares};
pub use spec::{MAX_EPISODE_STEPS, TaskId, TaskSpec};

use crate::world::assets::{self, AssetError};
use crate::world::mujoco::{Model, MujocoError};

/// Why a task could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("unknown task {name:?}; known tasks: {known}")]
    UnknownTask { name: String, known: String },
    #[error("task {task} has no option {option}: {why}")]
    UnsupportedOption { task: &'static str, option: &'static str, why: &'static str },
    #[error(transparent)]
    Asset(#[from] AssetError),
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    #[error(transparent)]
    Env(#[from] algorithms::env::EnvError),
}

/// The Gymnasium v4 constructor options a task honours (`gym.make(id, **kwargs)`).
// Gymnasium's constructor kwargs are booleans; each is one here.
#[allow(clippy::struct_excessive_bools)]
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
    /// Which Gym version's task definition (TASKS.md §5): v4, or v2 as it ran
    /// under mujoco-py ≥ 2.0, whose contact forces were all zeros.
    pub compat: Compat,
    /// Humanoid only: v2/v3's impact cost min(5e-7 · Σ cfrc_ext², 10), with real contact
    /// forces (the MuJoCo-1.50 flavour of Humanoid-v2, and Humanoid-v3).
    pub impact_cost: bool,
}

/// The Gym version a task reproduces (TASKS.md §5).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, serde::Serialize, serde::Deserialize,
)]
pub enum Compat {
    /// Gymnasium v4, as specified (the default).
    #[default]
    #[serde(rename = "v4")]
    V4,
    /// Gym v2 under mujoco-py ≥ 2.0 (common in 2019–2020), whose `cfrc_ext` was all zeros:
    /// Ant observes 84 zeros after v4's 27 values and pays no contact cost; Humanoid's entries
    /// 292–375 are zeros. Rewards equal v4's. Hopper, Walker2d, HalfCheetah and Swimmer are
    /// the same in v2 and v4, so the option is refused there.
    #[serde(rename = "v2-mujoco-py-2.x")]
    V2MujocoPy2,
}

impl Default for TaskOptions {
    fn default() -> Self {
        Self {
            terminate_when_unhealthy: true,
            use_contact_forces: false,
            exclude_current_positions: true,
            max_episode_steps: MAX_EPISODE_STEPS,
            compat: Compat::V4,
            impact_cost: false,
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
