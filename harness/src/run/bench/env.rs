//! Environment throughput: our task layer against a bare `mj_step × frame_skip` loop on
//! the same model, interleaved trial by trial so that both see the same machine load.
//!
//! Both loops simulate the *same trajectories*: an untimed pass first records a schedule
//! of episodes (start state, length) from random actions through the task; then the task
//! loop replays it through [`LocomotionEnv`] and the bare loop replays it with nothing but
//! `mj_resetData`, writing the start state, `mj_forward`, and `frame_skip × mj_step` per
//! step. Physics is deterministic, so the states visited (and their contact counts, which
//! dominate the cost) are identical, and the ratio measures the task layer alone: the
//! "before"/"after" positions, reward terms, health test, observation, and
//! `mj_rnePostConstraint` where the task needs it (Humanoid, Ant with contact forces).
//! Actions come from one pre-drawn table, so random-number generation is in neither figure.

use std::time::Instant;

use algorithms::env::Env;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::median;
use crate::world::mujoco::Data;
use crate::world::tasks::{LocomotionEnv, TaskError};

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
    /// Episodes in the schedule (random actions end most episodes early).
    pub episodes: usize,
}

impl EnvBenchResult {
    /// Task-layer throughput as a fraction of the bare loop (goal ≥ 0.9).
    #[must_use]
    pub fn ratio(&self) -> f64 {
        self.task_steps_per_sec / self.bare_steps_per_sec
    }
}

/// One episode of the schedule both loops replay.
struct Episode {
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    steps: usize,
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
    let schedule = record_schedule(env, &actions, steps, &mut rng)?;
    let mut data = Data::new(env.model().clone())?;
    let frame_skip = env.spec().frame_skip;

    let (mut task_rates, mut bare_rates) = (Vec::new(), Vec::new());
    for _ in 0..trials {
        task_rates.push(time_task_loop(env, &schedule, &actions, steps)?);
        bare_rates.push(time_bare_loop(&mut data, &schedule, &actions, nu, frame_skip, steps)?);
    }
    Ok(EnvBenchResult {
        task: env.spec().name,
        steps_per_trial: steps,
        trials,
        task_steps_per_sec: median(&task_rates),
        bare_steps_per_sec: median(&bare_rates),
        episodes: schedule.len(),
    })
}

/// Random-action episodes through the task until `steps` steps are taken (untimed).
fn record_schedule(
    env: &mut LocomotionEnv,
    actions: &[f64],
    steps: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Episode>, TaskError> {
    let mut schedule = Vec::new();
    let mut actions = actions.chunks_exact(env.action_dim()).cycle();
    let mut taken = 0;
    while taken < steps {
        env.reset(rng)?;
        let (qpos, qvel) = env.start_state();
        let mut episode = Episode { qpos: qpos.to_vec(), qvel: qvel.to_vec(), steps: 0 };
        while taken < steps {
            let outcome = env.step(actions.next().expect("the action table cycles"))?;
            episode.steps += 1;
            taken += 1;
            if outcome.done() {
                break;
            }
        }
        schedule.push(episode);
    }
    Ok(schedule)
}

fn time_task_loop(
    env: &mut LocomotionEnv,
    schedule: &[Episode],
    actions: &[f64],
    steps: usize,
) -> Result<f64, TaskError> {
    let mut actions = actions.chunks_exact(env.action_dim()).cycle();
    let start = Instant::now();
    for episode in schedule {
        env.reset_to(&episode.qpos, &episode.qvel)?;
        for _ in 0..episode.steps {
            env.step(actions.next().expect("the action table cycles"))?;
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

fn time_bare_loop(
    data: &mut Data,
    schedule: &[Episode],
    actions: &[f64],
    nu: usize,
    frame_skip: usize,
    steps: usize,
) -> Result<f64, TaskError> {
    let mut actions = actions.chunks_exact(nu).cycle();
    let start = Instant::now();
    for episode in schedule {
        data.reset()?;
        data.qpos_mut().copy_from_slice(&episode.qpos);
        data.qvel_mut().copy_from_slice(&episode.qvel);
        data.forward()?;
        for _ in 0..episode.steps {
            data.ctrl_mut().copy_from_slice(actions.next().expect("the action table cycles"));
            data.step_n(frame_skip)?;
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tasks::{self, TaskId, TaskOptions};

    /// The premise of the comparison: replaying the schedule through the bare loop visits
    /// exactly the states the task loop visits.
    #[test]
    fn both_loops_simulate_the_same_trajectories() {
        let mut env = tasks::make(TaskId::Hopper, TaskOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let actions: Vec<f64> = (0..ACTION_TABLE_LEN * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let schedule = record_schedule(&mut env, &actions, 300, &mut rng).unwrap();
        assert!(schedule.len() > 1, "random actions end Hopper episodes early");
        assert_eq!(schedule.iter().map(|e| e.steps).sum::<usize>(), 300);
        time_task_loop(&mut env, &schedule, &actions, 300).unwrap();
        let mut data = Data::new(env.model().clone()).unwrap();
        time_bare_loop(&mut data, &schedule, &actions, 3, 4, 300).unwrap();
        assert_eq!(data.qpos(), env.qpos());
        assert_eq!(data.qvel(), env.qvel());
    }
}
