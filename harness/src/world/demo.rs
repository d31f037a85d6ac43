//! A first look at the tasks on this machine: random-policy episodes on each (`c2hrl demo`),
//! with their length, return and any MuJoCo warning, and the facts that define each task
//! (`c2hrl env list`).

use algorithms::env::Env;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::tasks::{self, TaskError, TaskId, TaskOptions};

/// One random-policy episode.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoEpisode {
    pub task: TaskId,
    pub obs_dim: usize,
    pub action_dim: usize,
    pub episode: usize,
    pub steps: usize,
    pub total_return: f64,
    /// MuJoCo's warnings so far on this task's instance.
    pub warnings: Vec<String>,
}

/// One episode of uniform random actions on `env` from `rng`: its length and return.
pub fn random_episode(
    env: &mut tasks::LocomotionEnv,
    rng: &mut ChaCha8Rng,
) -> Result<(usize, f64), TaskError> {
    let bounds = env.action_bounds().clone();
    let mut action = vec![0.0; env.action_dim()];
    env.reset(rng)?;
    let (mut steps, mut total_return) = (0, 0.0);
    loop {
        for (a, (lo, hi)) in action.iter_mut().zip(bounds.low.iter().zip(&bounds.high)) {
            *a = rng.random_range(*lo..*hi);
        }
        let outcome = env.step(&action)?;
        steps += 1;
        total_return += outcome.reward;
        if outcome.done() {
            return Ok((steps, total_return));
        }
    }
}

/// `episodes` episodes of uniform random actions on every task, start states and actions
/// from one ChaCha stream seeded with `seed`.
pub fn random_episodes(episodes: usize, seed: u64) -> Result<Vec<DemoEpisode>, TaskError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut all = Vec::with_capacity(episodes * TaskId::ALL.len());
    for task in TaskId::ALL {
        let mut env = tasks::make(task, TaskOptions::default())?;
        for episode in 0..episodes {
            let (steps, total_return) = random_episode(&mut env, &mut rng)?;
            all.push(DemoEpisode {
                task,
                obs_dim: env.observation_dim(),
                action_dim: env.action_dim(),
                episode,
                steps,
                total_return,
                warnings: env.warnings(),
            });
        }
    }
    Ok(all)
}

/// What `c2hrl env list` shows of a task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskFacts {
    pub name: &'static str,
    pub gym_id: &'static str,
    pub obs_dim: usize,
    pub action_dim: usize,
    pub nq: usize,
    pub nv: usize,
    pub frame_skip: usize,
    pub dt: f64,
    /// `[-1, 1]^3` when every dimension has the same symmetric bounds (printed as float32,
    /// as Gymnasium's Box holds them), else both vectors.
    pub action_bounds: String,
}

/// The facts of every task, in table order.
pub fn task_facts() -> Result<Vec<TaskFacts>, TaskError> {
    TaskId::ALL
        .into_iter()
        .map(|task| {
            let env = tasks::make(task, TaskOptions::default())?;
            let spec = env.spec();
            let bounds = env.action_bounds();
            let symmetric = bounds
                .low
                .iter()
                .zip(&bounds.high)
                .all(|(l, h)| (l + h).abs() < f64::EPSILON && (h - bounds.high[0]).abs() < f64::EPSILON);
            let action_bounds = if symmetric {
                format!("[{}, {}]^{}", bounds.low[0] as f32, bounds.high[0] as f32, env.action_dim())
            } else {
                format!("low {:?} high {:?}", bounds.low, bounds.high)
            };
            Ok(TaskFacts {
                name: spec.name,
                gym_id: spec.gym_id,
                obs_dim: env.observation_dim(),
                action_dim: env.action_dim(),
                nq: env.qpos().len(),
                nv: env.qvel().len(),
                frame_skip: spec.frame_skip,
                dt: env.dt(),
                action_bounds,
            })
        })
        .collect()
}

/// Ant's observation size with `use_contact_forces` (the v4 option that appends the 84
/// clipped contact forces).
pub fn ant_contact_obs_dim() -> Result<usize, TaskError> {
    Ok(tasks::make(TaskId::Ant, TaskOptions { use_contact_forces: true, ..TaskOptions::default() })?
        .observation_dim())
}
