//! Environment throughput: our task layer against a bare `mj_step × frame_skip` loop on
//! the same model, interleaved trial by trial so that both see the same machine load.
//!
//! Both loops take their actions from the same pre-drawn table, so random-number
//! generation is in neither figure. The task loop pays for what a task really costs:
//! reading positions, rewards, health, the observation, `mj_rnePostConstraint` where the
//! task needs it, and a reset (`mj_resetData` + noise + `mj_forward`) whenever an episode
//! ends. The bare loop resets every 1000 steps.

use std::time::Instant;

use algorithms::env::Env;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::median;
use crate::mujoco::Data;
use crate::tasks::{LocomotionEnv, MAX_EPISODE_STEPS, TaskError};

/// Pre-drawn actions per benchmark (cycled through).
const ACTION_TABLE_LEN: usize = 4096;

/// Medians over the trials of one task.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvBenchResult {
    pub task: &'static str,
    pub steps_per_trial: usize,
    pub trials: usize,
    /// Environment steps per second through [`LocomotionEnv`].
    pub task_steps_per_sec: f64,
    /// Environment steps (`frame_skip` × `mj_step` each) per second, bare.
    pub bare_steps_per_sec: f64,
    /// Episodes the task loop started per trial (resets on termination or time limit).
    pub episodes_per_trial: usize,
}

impl EnvBenchResult {
    /// Task-layer throughput as a fraction of the bare loop (goal ≥ 0.9).
    #[must_use]
    pub fn ratio(&self) -> f64 {
        self.task_steps_per_sec / self.bare_steps_per_sec
    }
}

/// Runs `trials` interleaved pairs of `steps` random-action steps.
pub fn bench_env(
    env: &mut LocomotionEnv,
    steps: usize,
    trials: usize,
    seed: u64,
) -> Result<EnvBenchResult, TaskError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bounds = env.action_bounds().clone();
    let nu = env.action_dim();
    let actions: Vec<f64> = (0..ACTION_TABLE_LEN * nu)
        .map(|i| rng.random_range(bounds.low[i % nu]..bounds.high[i % nu]))
        .collect();
    let mut data = Data::new(env.model().clone())?;
    let frame_skip = env.spec().frame_skip;

    let (mut task_rates, mut bare_rates) = (Vec::new(), Vec::new());
    let mut episodes_per_trial = 0;
    for _ in 0..trials {
        let (rate, episodes) = time_task_loop(env, &actions, steps, &mut rng)?;
        task_rates.push(rate);
        episodes_per_trial = episodes;
        bare_rates.push(time_bare_loop(&mut data, &actions, nu, frame_skip, steps)?);
    }
    Ok(EnvBenchResult {
        task: env.spec().name,
        steps_per_trial: steps,
        trials,
        task_steps_per_sec: median(&task_rates),
        bare_steps_per_sec: median(&bare_rates),
        episodes_per_trial,
    })
}

fn time_task_loop(
    env: &mut LocomotionEnv,
    actions: &[f64],
    steps: usize,
    rng: &mut ChaCha8Rng,
) -> Result<(f64, usize), TaskError> {
    let nu = env.action_dim();
    let start = Instant::now();
    env.reset(rng)?;
    let mut episodes = 1;
    for (_, action) in (0..steps).zip(actions.chunks_exact(nu).cycle()) {
        if env.step(action)?.done() {
            env.reset(rng)?;
            episodes += 1;
        }
    }
    Ok((steps as f64 / start.elapsed().as_secs_f64(), episodes))
}

fn time_bare_loop(
    data: &mut Data,
    actions: &[f64],
    nu: usize,
    frame_skip: usize,
    steps: usize,
) -> Result<f64, TaskError> {
    let start = Instant::now();
    data.reset()?;
    data.forward()?;
    for (i, action) in (0..steps).zip(actions.chunks_exact(nu).cycle()) {
        if i > 0 && i % MAX_EPISODE_STEPS == 0 {
            data.reset()?;
            data.forward()?;
        }
        data.ctrl_mut().copy_from_slice(action);
        data.step_n(frame_skip)?;
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}
