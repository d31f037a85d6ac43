//! Learner throughput against this CPU's GEMM rate, measured in the same run.
//!
//! Reference: the single-thread f32 product of two 256×256 matrices, 2·256³ FLOPs, on the
//! kernel the networks use (faer's); and on matrixmultiply's (through nalgebra), the kernel
//! and reference of results version 1, so that figures stay comparable across the change.
//! Learner: gradient iterations on a memory filled with real
//! random-policy transitions of the task, FLOPs counted as ALGORITHM.md §10 does; and
//! the training loop's rate, one env step plus one iteration at a time, acting with the
//! policy network. Trials of the two are interleaved; medians are reported. Then the
//! products of one more trial's updates are counted by shape and each timed alone
//! ([`super::products`]).

use std::time::Instant;

use algorithms::agents::Learner;
use algorithms::env::Env;
use algorithms::methods::MethodName;
use algorithms::named::Named as _;
use algorithms::nn::product_census::census;
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;
use nalgebra::DMatrix;
use rand::Rng;

use super::products::ProductBreakdown;
use super::{BenchError, median};
use crate::experiment::ResolvedCell;
use crate::run::method_state::{Dims, benchmark_learner};
use crate::run::session::{Session, TrainError};
use crate::world::tasks::{self, TaskId, TaskOptions};

/// Transitions in the memory the updates sample from.
const FILL_STEPS: usize = 5_000;

/// What one learner benchmark measured.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerBenchResult {
    pub method: MethodName,
    /// The preset timed, by name.
    pub preset: String,
    pub task: TaskId,
    pub updates_per_sec: f64,
    pub gflop_per_update: f64,
    /// The 256³ product on the networks' own kernel (faer).
    pub gemm_gflops: f64,
    /// The 256³ product on matrixmultiply's kernel, the reference before faer.
    pub matrixmultiply_gflops: f64,
    /// Environment steps per second with one gradient iteration per step.
    pub env_steps_per_sec: f64,
    /// The update's matrix products, each timed alone.
    pub products: ProductBreakdown,
}

impl LearnerBenchResult {
    /// GFLOP/s the updates achieve.
    #[must_use]
    pub fn update_gflops(&self) -> f64 {
        self.updates_per_sec * self.gflop_per_update
    }

    /// Achieved update GFLOP/s as a fraction of the GEMM rate of the networks' own kernel.
    #[must_use]
    pub fn ratio(&self) -> f64 {
        self.update_gflops() / self.gemm_gflops
    }

    /// Achieved update GFLOP/s as a fraction of matrixmultiply's GEMM rate.
    #[must_use]
    pub fn ratio_to_matrixmultiply(&self) -> f64 {
        self.update_gflops() / self.matrixmultiply_gflops
    }

    /// The share of an update's time its products would take at their rates alone.
    #[must_use]
    pub fn products_share(&self) -> f64 {
        self.products.seconds_per_update() * self.updates_per_sec
    }

    /// The ratio to GEMM an update would reach if everything but its products took no time:
    /// the bound on what work outside the products can gain.
    #[must_use]
    pub fn ratio_ceiling(&self) -> f64 {
        self.gflop_per_update / self.products.seconds_per_update() / self.gemm_gflops
    }
}

/// Which kernel a GEMM reference times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GemmKernel {
    /// The networks' own product ([`algorithms::nn::product`], faer's kernel).
    Networks,
    /// nalgebra's `gemm`, matrixmultiply's kernel.
    Matrixmultiply,
}

/// GFLOP/s of one 256×256×256 f32 product on `kernel` (median of a few repetitions).
#[must_use]
pub fn gemm_gflops(kernel: GemmKernel) -> f64 {
    const N: usize = 256;
    let a = DMatrix::<f32>::from_fn(N, N, |i, j| ((i * 7 + j * 3) % 17) as f32 * 0.05 - 0.4);
    let b = DMatrix::<f32>::from_fn(N, N, |i, j| ((i * 5 + j * 11) % 13) as f32 * 0.05 - 0.3);
    let mut c = DMatrix::<f32>::zeros(N, N);
    let reps = 40;
    let rates: Vec<f64> = (0..5)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                match kernel {
                    GemmKernel::Networks => algorithms::nn::product(&mut c, &a, &b),
                    GemmKernel::Matrixmultiply => c.gemm(1.0, &a, &b, 0.0),
                }
            }
            2.0 * (N * N * N) as f64 * f64::from(reps) / start.elapsed().as_secs_f64() / 1e9
        })
        .collect();
    std::hint::black_box(&c);
    median(&rates)
}

/// Benchmarks `cell`'s learner (TD3, SAC, or one of CERL's) on its task: `trials`
/// interleaved trials of `updates` gradient iterations and of `updates` training-loop steps.
pub fn bench_learner(
    cell: &ResolvedCell,
    updates: usize,
    trials: usize,
) -> Result<LearnerBenchResult, BenchError> {
    let (method, task) = (cell.method, cell.task);
    let mut env = tasks::make(task, TaskOptions::default())?;
    let (mut learner, preset) =
        benchmark_learner(cell, &Dims::of(&env)).ok_or(BenchError::NotALearner(method))?;
    let mut memory =
        ReplayMemory::new(env.observation_dim(), env.action_dim(), FILL_STEPS + (updates + 1) * trials);
    fill_randomly(&mut env, &mut memory, FILL_STEPS)?;

    let (mut update_rates, mut loop_rates) = (Vec::new(), Vec::new());
    let (mut gemm_rates, mut matrixmultiply_rates) = (Vec::new(), Vec::new());
    for _ in 0..trials {
        gemm_rates.push(gemm_gflops(GemmKernel::Networks));
        matrixmultiply_rates.push(gemm_gflops(GemmKernel::Matrixmultiply));
        let start = Instant::now();
        learner.train(updates, &mut &memory).map_err(|e| run_error(method, task, e.into()))?;
        update_rates.push(updates as f64 / start.elapsed().as_secs_f64());
        loop_rates.push(time_training_loop(learner.as_mut(), &mut env, &mut memory, updates, method, task)?);
    }
    let (trained, counts) = census(|| learner.train(updates, &mut &memory));
    trained.map_err(|e| run_error(method, task, e.into()))?;
    Ok(LearnerBenchResult {
        method,
        preset,
        task,
        updates_per_sec: median(&update_rates),
        gflop_per_update: learner.flops_per_iteration() / 1e9,
        gemm_gflops: median(&gemm_rates),
        matrixmultiply_gflops: median(&matrixmultiply_rates),
        env_steps_per_sec: median(&loop_rates),
        products: ProductBreakdown::measure(&counts, updates),
    })
}

fn run_error(method: MethodName, task: TaskId, source: algorithms::methods::MethodError) -> TrainError {
    TrainError::Run { task, method, seed: 0, source }
}

/// Pushes `steps` random-policy transitions of the task itself into `memory`.
pub(crate) fn fill_randomly(
    env: &mut tasks::LocomotionEnv,
    memory: &mut ReplayMemory,
    steps: usize,
) -> Result<(), tasks::TaskError> {
    let mut rng = stream(0, "bench/fill");
    let bounds = env.action_bounds().clone();
    let mut action = vec![0.0; env.action_dim()];
    env.reset(&mut rng)?;
    for _ in 0..steps {
        let obs = env.observation().to_vec();
        for (a, (lo, hi)) in action.iter_mut().zip(bounds.low.iter().zip(&bounds.high)) {
            *a = rng.random_range(*lo..*hi);
        }
        let outcome = env.step(&action)?;
        memory.push(&obs, &action, outcome.reward, env.observation(), outcome.terminated);
        if outcome.done() {
            env.reset(&mut rng)?;
        }
    }
    Ok(())
}

/// Env steps per second of the steady-state training loop: act with the policy network,
/// step, store, and train on the learner's own schedule (TD3 paper2018 and SAC spinup2018
/// at episode ends, one iteration per step of the episode; the others per step or in blocks).
/// Calling `train(1)` every step instead would make every paper2018 iteration an actor
/// update, since its delay counter restarts with each training call.
fn time_training_loop(
    learner: &mut dyn Learner,
    env: &mut tasks::LocomotionEnv,
    memory: &mut ReplayMemory,
    steps: usize,
    method: MethodName,
    task: TaskId,
) -> Result<f64, TrainError> {
    let mut rng = stream(0, "bench/loop");
    let mut action = vec![0.0; env.action_dim()];
    let mut obs = vec![0.0; env.observation_dim()];
    // Past every warm-up: the schedule below is asked as if this were step 1e6 + i.
    let offset = 1_000_000;
    let mut episode_len = 0;
    let start = Instant::now();
    for i in 0..steps {
        obs.copy_from_slice(env.observation());
        learner.policy_action(&obs, &mut action).map_err(|e| run_error(method, task, e.into()))?;
        let outcome = env.step(&action).map_err(tasks::TaskError::from)?;
        memory.push(&obs, &action, outcome.reward, env.observation(), outcome.terminated);
        episode_len += 1;
        // The last step ends an episode, so end-of-episode learners train for it too.
        let over = outcome.done() || i + 1 == steps;
        let due = learner.schedule().iterations_due(offset + i, over, episode_len);
        if due > 0 {
            learner.train(due, &mut &*memory).map_err(|e| run_error(method, task, e.into()))?;
        }
        if outcome.done() {
            env.reset(&mut rng).map_err(tasks::TaskError::from)?;
            episode_len = 0;
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// C2HRL's bookkeeping cost: environment steps per second of C2HRL whose first iteration
/// spans the whole budget (so its TD3 member does all the work, as in any iteration), against
/// standalone TD3 for the same number of steps. Trials interleaved, medians.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolOverhead {
    pub task: TaskId,
    pub steps: usize,
    pub standalone_steps_per_sec: f64,
    pub pool_steps_per_sec: f64,
}

impl PoolOverhead {
    /// Relative slowdown of the pool (goal < 0.10).
    #[must_use]
    pub fn overhead(&self) -> f64 {
        self.standalone_steps_per_sec / self.pool_steps_per_sec - 1.0
    }
}

/// Measures [`PoolOverhead`] on `task` over `steps` steps per trial.
pub fn bench_pool_overhead(task: TaskId, steps: usize, trials: usize) -> Result<PoolOverhead, BenchError> {
    use algorithms::methods::Silent;

    use crate::experiment::Experiment;
    use crate::experiment::command_line::OneCell;
    let rate = |method: MethodName| -> Result<f64, BenchError> {
        let cell = Experiment::resolve_one(&OneCell {
            task: task.name(),
            method: method.name(),
            preset: None,
            seed: 0,
            total_steps: steps,
            eval_episodes: 1,
            eval_freq_steps: steps,
            iteration_steps: Some(steps),
        })?;
        let start = Instant::now();
        Session::run_to_end(&cell, &mut Silent)?;
        Ok(steps as f64 / start.elapsed().as_secs_f64())
    };
    let (mut standalone, mut pool) = (Vec::new(), Vec::new());
    for _ in 0..trials {
        standalone.push(rate(MethodName::Td3)?);
        pool.push(rate(MethodName::C2hrl)?);
    }
    Ok(PoolOverhead {
        task,
        steps,
        standalone_steps_per_sec: median(&standalone),
        pool_steps_per_sec: median(&pool),
    })
}
