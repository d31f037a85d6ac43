//! The platform probe behind `just check-portability`: a few gradient updates of each kind of
//! learner and a hundred MuJoCo steps of every task, each hashed, so that two machines (or
//! one machine and an emulated CPU) can be compared in seconds instead of a regression run.
//! Equal hashes on two platform classes say the bits are the same there; a different hash
//! names the part that differs (a learner's products and `exp`, or the physics).

use algorithms::agents::ea::EaConfig;
use algorithms::agents::{AgentError, Learner, SacConfig, SacPreset, Td3Config, Td3Preset};
use algorithms::env::Env;
use algorithms::named::Named;
use algorithms::policy::PolicyScratch;
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

use crate::experiment::EnvOptions;
use crate::run::bench::learner::fill_randomly;
use crate::run::method_state::{Dims, ea, sac, td3};
use crate::world::tasks::{self, TaskError, TaskId};

/// Random transitions the learners sample from (the largest preset batch is 256).
const MEMORY: usize = 256;
/// Gradient iterations per learner: every layer, optimiser moment and target moves (TD3's
/// actor at the second), few enough for an emulated CPU, which runs vector code hundreds of
/// times slower than the real one.
const UPDATES: usize = 3;
/// Environment steps per task, with an untrained EA policy acting.
const STEPS: usize = 100;

/// One probed part and the sha256 of what it computed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProbeLine {
    pub part: String,
    pub sha256: String,
}

/// Why the probe could not run.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    #[error("the probe's task failed: {0}")]
    Task(#[from] TaskError),
    #[error("the probe's learner failed: {0}")]
    Agent(#[from] AgentError),
}

/// Runs every part of the probe, in a fixed order.
///
/// # Errors
/// If a task cannot be made or stepped (a missing model or library), or a learner fails.
pub fn run() -> Result<Vec<ProbeLine>, ProbeError> {
    let mut lines = learners()?;
    for task in TaskId::ALL {
        lines.push(ProbeLine { part: format!("physics/{}", task.name()), sha256: physics(task)? });
    }
    Ok(lines)
}

/// TD3 of each preset, CERL's layer-normed TD3 learner and SAC of each version, each after
/// [`UPDATES`] gradient iterations on the same random Hopper transitions.
fn learners() -> Result<Vec<ProbeLine>, ProbeError> {
    let mut env = tasks::make(TaskId::Hopper, EnvOptions::default().task_options())?;
    let dims = Dims::of(&env);
    let mut memory = ReplayMemory::new(env.observation_dim(), env.action_dim(), MEMORY);
    fill_randomly(&mut env, &mut memory, MEMORY)?;
    let mut lines = Vec::new();
    for preset in [Td3Preset::Paper2018, Td3Preset::Repo2019, Td3Preset::Repo2023] {
        let config = Td3Config::preset(preset, TaskId::Hopper.name());
        let sha256 = trained(td3(&config, &dims, 0, "probe/td3"), &memory)?;
        lines.push(ProbeLine { part: format!("td3/{}", preset.name()), sha256 });
    }
    let sha256 = trained(td3(&Td3Config::cerl(0.99), &dims, 0, "probe/cerl"), &memory)?;
    lines.push(ProbeLine { part: "cerl/td3-layer-norm".into(), sha256 });
    for preset in [SacPreset::Spinup2018, SacPreset::Spinup2020] {
        let sha256 = trained(sac(&SacConfig::preset(preset), &dims, 0, "probe/sac"), &memory)?;
        lines.push(ProbeLine { part: format!("sac/{}", preset.name()), sha256 });
    }
    Ok(lines)
}

/// The sha256 of `learner`'s whole state (networks, targets, optimiser moments, streams)
/// after [`UPDATES`] gradient iterations on `memory`.
fn trained<L: Learner + serde::Serialize>(
    mut learner: L,
    memory: &ReplayMemory,
) -> Result<String, AgentError> {
    learner.train(UPDATES, &mut &*memory)?;
    let bytes = bincode::serde::encode_to_vec(&learner, bincode::config::standard())
        .expect("a learner's state is plain data");
    Ok(crate::files::sha256_hex(&bytes))
}

/// [`STEPS`] steps of `task` with an untrained EA policy acting: every observation, reward and
/// end, hashed.
fn physics(task: TaskId) -> Result<String, ProbeError> {
    let mut env = tasks::make(task, EnvOptions::default().task_options())?;
    let dims = Dims::of(&env);
    let policy = ea(&EaConfig::for_task(task.name()), &dims, 0, "probe/ea").deterministic_policy();
    let mut rng = stream(0, "probe/reset");
    let mut scratch = PolicyScratch::default();
    let mut action = vec![0.0; env.action_dim()];
    let mut trace = Vec::new();
    env.reset(&mut rng).map_err(TaskError::from)?;
    for _ in 0..STEPS {
        let obs = env.observation().to_vec();
        // An untrained policy's action is finite; were it not, the physics would refuse it.
        policy.write_action(&obs, &mut action, &mut scratch);
        let outcome = env.step(&action).map_err(TaskError::from)?;
        trace.extend(env.observation().iter().chain([&outcome.reward]).flat_map(|x| x.to_le_bytes()));
        if outcome.done() {
            trace.push(1);
            env.reset(&mut rng).map_err(TaskError::from)?;
        }
    }
    Ok(crate::files::sha256_hex(&trace))
}
