//! The options that change a task's definition (TASKS.md §5: Gym v2 under
//! mujoco-py ≥ 2.0, Humanoid-v3's impact cost) have no recorded reference of their own: each
//! is the v4 reference transformed as TASKS.md §5 says. This replays a v4 variant's episodes with the
//! option on and compares our observations and rewards with the v4 vectors transformed.

use std::path::Path;

use algorithms::env::Env;

use super::ConformanceError;
use super::files::{Manifest, Table};
use super::replay::{InitColumns, StepColumns, relative_error};
use crate::world::tasks::{LocomotionEnv, TaskId, TaskOptions, load_model};

/// What an option does to a v4 reference: the options to make the task with, the expected
/// observation from the v4 one, and the expected reward from the v4 reward and observation.
#[derive(Debug, Clone, Copy)]
pub struct Transform {
    pub options: TaskOptions,
    pub observation: fn(&[f64]) -> Vec<f64>,
    pub reward: fn(f64, &[f64]) -> f64,
}

/// The worst relative errors over every reset and step of the replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransformReport {
    pub steps: usize,
    pub worst_observation: f64,
    pub worst_reward: f64,
}

/// Replays the v4 variant `name` of the conformance folder `dir` with `transform.options`.
pub fn check_transformed(
    dir: &Path,
    assets_dir: &Path,
    name: &str,
    transform: &Transform,
) -> Result<TransformReport, ConformanceError> {
    let manifest = Manifest::read(dir)?;
    let fail = |message: String| ConformanceError::Variant { variant: name.to_owned(), message };
    let variant = manifest
        .variants
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| fail("is not a variant of the folder's manifest".into()))?;
    let task: TaskId =
        variant.env_id.parse().map_err(|source| ConformanceError::Task { variant: name.into(), source })?;
    let options = TaskOptions { max_episode_steps: variant.max_episode_steps, ..transform.options };
    let model = load_model(task, assets_dir)
        .map_err(|source| ConformanceError::Task { variant: name.into(), source })?;
    let mut env = LocomotionEnv::new(task, options, model)
        .map_err(|source| ConformanceError::Task { variant: name.into(), source })?;
    let init = Table::read(dir.join(format!("{name}.init.csv")))?;
    let steps = Table::read(dir.join(format!("{name}.steps.csv")))?;
    let (init_cols, step_cols) = (InitColumns::find(&init, variant)?, StepColumns::find(&steps, variant)?);
    let mut report = TransformReport { steps: 0, worst_observation: 0.0, worst_reward: 0.0 };
    let observation =
        |ours: &[f64], v4: Vec<f64>, report: &mut TransformReport| -> Result<(), ConformanceError> {
            let expected = (transform.observation)(&v4);
            if ours.len() != expected.len() {
                return Err(fail(format!(
                    "observation has {} values, the transformed reference {}",
                    ours.len(),
                    expected.len()
                )));
            }
            for (o, e) in ours.iter().zip(&expected) {
                report.worst_observation = report.worst_observation.max(relative_error(*o, *e));
            }
            Ok(())
        };
    let mut rows = steps.rows.iter().peekable();
    for init_row in &init.rows {
        let episode = init_row[init_cols.episode] as usize;
        let qpos: Vec<f64> = init_cols.qpos.iter().map(|&c| init_row[c]).collect();
        let qvel: Vec<f64> = init_cols.qvel.iter().map(|&c| init_row[c]).collect();
        env.reset_to(&qpos, &qvel).map_err(|e| fail(e.to_string()))?;
        observation(env.observation(), init_cols.obs.iter().map(|&c| init_row[c]).collect(), &mut report)?;
        while let Some(row) = rows.next_if(|row| row[step_cols.episode] as usize == episode) {
            let action: Vec<f64> = step_cols.action.iter().map(|&c| row[c]).collect();
            let outcome = env.step(&action).map_err(|e| fail(format!("episode {episode}: {e}")))?;
            let v4: Vec<f64> = step_cols.obs.iter().map(|&c| row[c]).collect();
            let expected_reward = (transform.reward)(row[step_cols.reward], &v4);
            report.worst_reward = report.worst_reward.max(relative_error(outcome.reward, expected_reward));
            observation(env.observation(), v4, &mut report)?;
            report.steps += 1;
        }
    }
    Ok(report)
}
