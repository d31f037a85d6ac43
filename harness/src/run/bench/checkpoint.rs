//! What a checkpoint costs at paper scale: the checkpoint of a TD3 cell at the end of a 1M-step
//! run (its replay memory full), written and read on this machine, against the time the
//! training loop takes for the steps between two checkpoints, measured in the same run.
//!
//! TD3 is the conservative case: its replay memory is the bulk of every method's checkpoint
//! (C2HRL's shared memory is the same size, plus a 20k-transition HM; CERL's buffer too), and
//! it does the least computation per step (CERL trains four learners per frame). The memory is
//! filled with synthetic episodes of 1,000 steps (random observations, so frames are stored
//! once per step as in a real run); the size does not depend on the values.

use std::path::Path;
use std::time::Instant;

use algorithms::agents::{AgentStreams, Td3, Td3Config, Td3Preset};
use algorithms::env::Env;
use algorithms::methods::{Measured, Standalone};
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;
use rand::Rng;

use super::{BenchError, median};
use crate::run::checkpoint::{Checkpoint, file};
use crate::run::session::{EnvState, History, MethodState};
use crate::world::tasks::{self, TaskId, TaskOptions};

/// What one checkpoint benchmark measured.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointBenchResult {
    pub task: TaskId,
    pub transitions: usize,
    pub bytes: u64,
    pub write_seconds: f64,
    pub read_seconds: f64,
    /// Training-loop environment steps per second (TD3 paper2018, one iteration per step).
    pub train_steps_per_sec: f64,
}

impl CheckpointBenchResult {
    /// Stored bytes per transition (agents included, spread over the memory).
    #[must_use]
    pub fn bytes_per_transition(&self) -> f64 {
        self.bytes as f64 / self.transitions as f64
    }

    /// Writing this checkpoint every `every` steps, as a fraction of those steps' run time:
    /// the cost at the end of a run. Checkpoints grow linearly with the memory, so over a whole
    /// run from empty the cost is about half of this.
    #[must_use]
    pub fn cost_at_full_memory(&self, every: usize) -> f64 {
        self.write_seconds / (every as f64 / self.train_steps_per_sec)
    }
}

/// Measures `task`'s TD3 checkpoint with `transitions` in memory: `trials` writes and reads
/// in a temporary folder inside `dir` (removed after), and the training loop's rate from the learner benchmark.
pub fn bench_checkpoint(
    task: TaskId,
    transitions: usize,
    trials: usize,
    dir: &Path,
) -> Result<CheckpointBenchResult, BenchError> {
    let td3 = crate::experiment::Experiment::resolve_one(
        &crate::experiment::command_line::OneCell::with_defaults(task.name(), "td3", Some("paper2018")),
    )?;
    let train_steps_per_sec = super::learner::bench_learner(&td3, 500, 3)?.env_steps_per_sec;
    let mut env = tasks::make(task, TaskOptions::default())?;
    env.reset(&mut stream(0, "bench/reset")).map_err(tasks::TaskError::from)?;
    let (obs_dim, action_dim) = (env.observation_dim(), env.action_dim());
    let config = Td3Config::preset(Td3Preset::Paper2018, task.name());
    let agent = Td3::new(config, obs_dim, env.action_bounds().clone(), AgentStreams::new(0, "td3"));
    let memory = synthetic_memory(obs_dim, action_dim, transitions);
    let run = Standalone::new(agent, memory, stream(0, "env/reset"));
    let state = MethodState::Td3(Box::new(Measured::new(run, 1_000_000, 10_000)));
    let checkpoint = Checkpoint {
        config_hash: "bench".into(),
        env_steps: transitions,
        history: History::default(),
        env: EnvState { train: env.snapshot(), eval_stream: stream(100, "eval/reset") },
        state: &state,
    };
    let scratch =
        tempfile::tempdir_in(dir).map_err(|source| BenchError::Scratch { dir: dir.to_owned(), source })?;
    let path = scratch.path().join("bench.ckpt");
    let (mut writes, mut reads, mut bytes) = (Vec::new(), Vec::new(), 0);
    for _ in 0..trials {
        let start = Instant::now();
        bytes = file::write(&path, &checkpoint)?;
        writes.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        let back: Checkpoint<MethodState> = file::read(&path)?;
        reads.push(start.elapsed().as_secs_f64());
        std::hint::black_box(back);
    }
    Ok(CheckpointBenchResult {
        task,
        transitions,
        bytes,
        write_seconds: median(&writes),
        read_seconds: median(&reads),
        train_steps_per_sec,
    })
}

/// `transitions` steps of 1,000-step episodes with random observations and actions.
fn synthetic_memory(obs_dim: usize, action_dim: usize, transitions: usize) -> ReplayMemory {
    let mut rng = stream(0, "bench/synthetic");
    let mut random = |values: &mut [f64]| {
        for v in values {
            *v = rng.random_range(-1.0..1.0);
        }
    };
    let mut memory = ReplayMemory::new(obs_dim, action_dim, transitions.max(1));
    let (mut obs, mut next, mut action) = (vec![0.0; obs_dim], vec![0.0; obs_dim], vec![0.0; action_dim + 1]);
    random(&mut obs);
    for step in 0..transitions {
        random(&mut next);
        random(&mut action);
        memory.push(&obs, &action[..action_dim], action[action_dim], &next, false);
        // A new episode starts from a fresh observation, not from the last one's end.
        std::mem::swap(&mut obs, &mut next);
        if step % 1_000 == 999 {
            random(&mut obs);
        }
    }
    memory
}
