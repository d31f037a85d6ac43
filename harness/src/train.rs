//! One learner on one task: what `c2hrl train` runs, and what a grid cell will call.
//!
//! Seeding (spec/ALGORITHMS.md §1.7): the training env's start states come from stream
//! `env/reset` of the run seed, the agent's streams from `<method>/…`, the evaluation env's
//! from `eval/reset` of seed + 100. So the same seed gives every method the same training
//! start states, and evaluations never share a start state with training.

use std::str::FromStr;
use std::time::Instant;

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Learner, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::Env;
use algorithms::evaluation::{EvalConfig, EvalPoint, Evaluator};
use algorithms::methods::c2hrl::{C2hrl, C2hrlConfig, C2hrlResult, IterationRecord, PoolAgent};
use algorithms::methods::cerl::{Cerl, CerlConfig, CerlResult};
use algorithms::methods::{
    Advance, Evolution, MethodError, MethodName, Never, Observer, Pause, Resumable, Standalone,
};
use algorithms::named::Named as _;
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

use crate::overrides::{MethodOverrides, overlay};
use crate::tasks::{self, TaskError, TaskId, TaskOptions, TaskSnapshot};
use rand_chacha::ChaCha8Rng;

/// What to train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSpec {
    pub task: TaskId,
    pub method: MethodName,
    /// A preset name of the method (`td3.preset`, `sac.preset`); `None` = the default.
    pub preset: Option<String>,
    pub seed: u64,
    pub total_steps: usize,
    pub eval: EvalConfig,
    /// C2HRL's iteration length T (default 10,000).
    pub iteration_steps: Option<usize>,
    /// A profile's factor on the other step-based hyper-parameters (1 = as published).
    pub step_scale: StepScale,
    /// An experiment file's per-method hyper-parameters.
    pub overrides: MethodOverrides,
}

/// A profile's factor on step-based hyper-parameters that live inside the methods'
/// configurations: TD3's and SAC's warm-ups (and SAC's first update), C2HRL's HM capacity and
/// threshold, CERL's burn-in. (The budget, the evaluation frequency and T are scaled by the
/// experiment itself.) So a reduced run keeps the published proportions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepScale(pub f64);

impl StepScale {
    /// As published.
    pub const FULL: Self = Self(1.0);

    fn steps(self, n: usize) -> usize {
        (n as f64 * self.0).round() as usize
    }

    #[must_use]
    pub fn td3(self, config: Td3Config) -> Td3Config {
        Td3Config { start_steps: self.steps(config.start_steps), ..config }
    }

    #[must_use]
    pub fn sac(self, config: SacConfig) -> SacConfig {
        SacConfig {
            start_steps: self.steps(config.start_steps),
            update_after: self.steps(config.update_after),
            ..config
        }
    }

    #[must_use]
    pub fn c2hrl(self, mut config: C2hrlConfig) -> C2hrlConfig {
        config.hm.capacity = self.steps(config.hm.capacity).max(1);
        config.hm.min_size = self.steps(config.hm.min_size);
        config
    }

    /// CERL's burn-in, never below one batch (its minibatches are drawn without replacement).
    #[must_use]
    pub fn cerl(self, config: CerlConfig, batch: usize) -> CerlConfig {
        CerlConfig { burn_in: self.steps(config.burn_in).max(batch), ..config }
    }
}

/// What a training run produced: the learning curve, and for C2HRL its iteration log.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainResult {
    pub curve: Vec<EvalPoint>,
    pub iterations: Vec<IterationRecord>,
}

/// Why training could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{0}")]
    BadSpec(String),
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error("{task} / {method} / seed {seed}: {source}")]
    Run { task: TaskId, method: MethodName, seed: u64, source: MethodError },
}

/// `table` without its `preset` key (the preset chooses the base the other keys override).
fn without_preset(table: &toml::Table) -> toml::Table {
    table.iter().filter(|(k, _)| *k != "preset").map(|(k, v)| (k.clone(), v.clone())).collect()
}

/// TD3's configuration: the preset (`preset`, else `td3.preset`, else paper2018), the
/// experiment's `td3.*` overrides, then the profile's scale.
pub fn td3_config(
    preset: Option<&str>,
    task: TaskId,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<Td3Config, TrainError> {
    let preset = preset
        .or_else(|| MethodOverrides::preset(&overrides.td3))
        .map_or(Ok(Td3Preset::Paper2018), Td3Preset::from_str)
        .map_err(TrainError::BadSpec)?;
    let base = Td3Config::preset(preset, task.name());
    Ok(scale.td3(overlay(&base, &without_preset(&overrides.td3), "td3").map_err(TrainError::BadSpec)?))
}

/// SAC's configuration, as [`td3_config`] (default preset spinup2018).
pub fn sac_config(
    preset: Option<&str>,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<SacConfig, TrainError> {
    let preset = preset
        .or_else(|| MethodOverrides::preset(&overrides.sac))
        .map_or(Ok(SacPreset::Spinup2018), SacPreset::from_str)
        .map_err(TrainError::BadSpec)?;
    let base = SacConfig::preset(preset);
    Ok(scale.sac(overlay(&base, &without_preset(&overrides.sac), "sac").map_err(TrainError::BadSpec)?))
}

/// The EA's configuration for `task` with the `ea.*` overrides.
pub fn ea_config(task: TaskId, overrides: &MethodOverrides) -> Result<EaConfig, TrainError> {
    overlay(&EaConfig::for_task(task.name()), &overrides.ea, "ea").map_err(TrainError::BadSpec)
}

/// CERL's configuration with the `cerl.*` overrides, then the profile's scale.
pub fn cerl_config(
    total_steps: usize,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<CerlConfig, TrainError> {
    let base = CerlConfig { total_steps, ..CerlConfig::default() };
    let config = overlay(&base, &overrides.cerl, "cerl").map_err(TrainError::BadSpec)?;
    Ok(scale.cerl(config, Td3Config::cerl(0.99).batch_size))
}

/// C2HRL's (or an ablation's) configuration with the `c2hrl.*` overrides, then the profile's
/// scale; the budget and T are the experiment's.
pub fn c2hrl_config(
    variant: algorithms::methods::c2hrl::Variant,
    total_steps: usize,
    iteration_steps: Option<usize>,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<C2hrlConfig, TrainError> {
    let base = C2hrlConfig::for_variant(variant);
    let mut config = scale.c2hrl(overlay(&base, &overrides.c2hrl, "c2hrl").map_err(TrainError::BadSpec)?);
    config.total_steps = total_steps;
    config.iteration_steps = iteration_steps.unwrap_or(config.iteration_steps);
    if config.iteration_steps == 0 {
        return Err(TrainError::BadSpec("the C2HRL iteration length must be positive".into()));
    }
    Ok(config)
}

/// A configured learner and the replay capacity its standalone method uses.
#[derive(Debug)]
pub struct BuiltLearner {
    pub learner: Box<dyn Learner + Send>,
    pub buffer: usize,
    /// The preset actually used, by name.
    pub preset: &'static str,
}

/// Builds `method` with `preset` (or its default) and `overrides` for `task`'s dimensions.
#[allow(clippy::too_many_arguments)] // one per independent input of a learner
pub fn build_learner(
    method: MethodName,
    preset: Option<&str>,
    task: TaskId,
    obs_dim: usize,
    bounds: algorithms::env::ActionBounds,
    seed: u64,
    scale: StepScale,
    overrides: &MethodOverrides,
) -> Result<BuiltLearner, TrainError> {
    let streams = AgentStreams::new(seed, method.name());
    Ok(match method {
        MethodName::Td3 => {
            let config = td3_config(preset, task, overrides, scale)?;
            BuiltLearner {
                buffer: config.buffer,
                preset: config.preset.name(),
                learner: Box::new(Td3::new(config, obs_dim, bounds, streams)),
            }
        }
        MethodName::Sac => {
            let config = sac_config(preset, overrides, scale)?;
            BuiltLearner {
                buffer: config.buffer,
                preset: config.preset.name(),
                learner: Box::new(Sac::new(config, obs_dim, bounds, streams)),
            }
        }
        // One learner of CERL's portfolio (for benchmarks: CERL runs four of these).
        MethodName::Cerl => {
            let config = Td3Config::cerl(0.99);
            BuiltLearner {
                buffer: config.buffer,
                preset: "cerl learner (γ 0.99)",
                learner: Box::new(Td3::new(config, obs_dim, bounds, streams)),
            }
        }
        MethodName::Ea | MethodName::C2hrl | MethodName::C2hrlHm | MethodName::C2hrlGc => {
            return Err(TrainError::BadSpec(format!("{method} is not a single gradient learner")));
        }
    })
}

/// The EA agent with `config`, with its `ea/init` and `ea/operators` streams.
#[must_use]
pub fn build_ea(config: EaConfig, obs_dim: usize, bounds: algorithms::env::ActionBounds, seed: u64) -> Ea {
    Ea::new(config, obs_dim, bounds, &mut stream(seed, "ea/init"), stream(seed, "ea/operators"))
}

/// CERL's portfolio: one TD3 learner of CERL's style per discount, streams `cerl/learner<k>`.
#[must_use]
pub fn build_cerl_portfolio(
    config: &CerlConfig,
    obs_dim: usize,
    bounds: &algorithms::env::ActionBounds,
    seed: u64,
) -> Vec<Td3> {
    config
        .gammas
        .iter()
        .enumerate()
        .map(|(k, &gamma)| {
            Td3::new(
                Td3Config::cerl(gamma),
                obs_dim,
                bounds.clone(),
                AgentStreams::new(seed, &format!("cerl/learner{k}")),
            )
        })
        .collect()
}

/// C2HRL's pool (D-35): TD3 (paper2018), SAC (spinup2018) and the EA, with the experiment's
/// `td3.*`, `sac.*` and `ea.*` overrides, each with streams named after its pool position.
pub fn build_pool(
    spec: &TrainSpec,
    obs_dim: usize,
    bounds: &algorithms::env::ActionBounds,
    config: &C2hrlConfig,
) -> Result<Vec<PoolAgent>, TrainError> {
    let (scale, seed) = (spec.step_scale, spec.seed);
    let td3 = Td3::new(
        td3_config(None, spec.task, &spec.overrides, scale)?,
        obs_dim,
        bounds.clone(),
        AgentStreams::new(seed, "c2hrl/0/td3"),
    );
    let sac = Sac::new(
        sac_config(None, &spec.overrides, scale)?,
        obs_dim,
        bounds.clone(),
        AgentStreams::new(seed, "c2hrl/1/sac"),
    );
    let ea = Ea::new(
        ea_config(spec.task, &spec.overrides)?,
        obs_dim,
        bounds.clone(),
        &mut stream(seed, "c2hrl/2/ea/init"),
        stream(seed, "c2hrl/2/ea/operators"),
    );
    Ok(vec![
        PoolAgent::Learner { learner: td3.into(), hm_prob: config.hm.sample_prob_td3 },
        PoolAgent::Learner { learner: sac.into(), hm_prob: config.hm.sample_prob_sac },
        PoolAgent::Ea(Box::new(ea)),
    ])
}

/// A method's whole run state, by method: what a checkpoint holds besides the environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum MethodState {
    Td3(Box<Standalone<Td3>>),
    Sac(Box<Standalone<Sac>>),
    Ea(Box<Evolution>),
    Cerl(Box<Cerl>),
    C2hrl(Box<C2hrl>),
}

impl MethodState {
    /// Environment steps taken.
    #[must_use]
    pub fn env_steps(&self) -> usize {
        match self {
            Self::Td3(run) => run.env_steps(),
            Self::Sac(run) => run.env_steps(),
            Self::Ea(run) => run.env_steps(),
            Self::Cerl(run) => run.env_steps(),
            Self::C2hrl(run) => run.env_steps(),
        }
    }

    /// sha256 of the agents' state: every network, target, optimiser moment and stream
    /// position (not the memories nor the logs).
    #[must_use]
    pub fn agents_sha256(&self) -> String {
        let bytes = match self {
            Self::Td3(run) => encode(&run.learner),
            Self::Sac(run) => encode(&run.learner),
            Self::Ea(run) => encode(&run.ea),
            Self::Cerl(run) => encode(&(&run.learners, &run.population)),
            Self::C2hrl(run) => encode(&run.agents()),
        };
        crate::assets::sha256_hex(&bytes)
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<TrainResult>, MethodError> {
        match self {
            Self::Td3(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Sac(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Ea(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Cerl(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::C2hrl(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
        }
    }
}

/// Advances `run`, its result as a [`TrainResult`].
fn advance_into<R: Resumable>(
    run: &mut R,
    env: &mut dyn Env,
    evaluator: &mut Evaluator,
    observer: &mut dyn Observer,
    pause: &mut dyn Pause,
) -> Result<Advance<TrainResult>, MethodError>
where
    R::Output: Into<TrainResult>,
{
    Ok(match run.advance(env, evaluator, observer, pause)? {
        Advance::Done(output) => Advance::Done(output.into()),
        Advance::Paused => Advance::Paused,
    })
}

impl From<Vec<EvalPoint>> for TrainResult {
    fn from(curve: Vec<EvalPoint>) -> Self {
        Self { curve, iterations: Vec::new() }
    }
}

impl From<CerlResult> for TrainResult {
    fn from(result: CerlResult) -> Self {
        result.curve.into()
    }
}

impl From<C2hrlResult> for TrainResult {
    fn from(result: C2hrlResult) -> Self {
        Self { curve: result.curve, iterations: result.iterations }
    }
}

/// bincode of a value whose types are plain data (agents, states).
fn encode<T: serde::Serialize + ?Sized>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, bincode::config::standard()).expect("plain data always encodes")
}

/// Everything of a run that is not its method's state: where to resume besides it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvState {
    pub train: TaskSnapshot,
    /// The evaluator's start-state stream.
    pub eval_stream: ChaCha8Rng,
}

/// A training run in progress: the method's state, the training environment and the
/// evaluator. [`Session::advance`] runs it; between two calls it can be saved and restored.
#[derive(Debug)]
pub struct Session {
    spec: TrainSpec,
    env: tasks::LocomotionEnv,
    evaluator: Evaluator,
    state: MethodState,
    /// What came before this process took the run over.
    pub history: History,
    /// When this process took it over.
    started: std::time::Instant,
}

/// A run's past across processes: where it resumed, and the time its result already embodies.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// The checkpoint steps it resumed from, in order.
    pub resumed_from: Vec<usize>,
    /// Seconds spent up to the checkpoint it resumed from (work after that checkpoint was
    /// lost with the process, and is not counted).
    pub prior_seconds: f64,
}

impl Session {
    /// A fresh run of `spec`.
    pub fn new(spec: &TrainSpec) -> Result<Self, TrainError> {
        if spec.eval.episodes == 0 || spec.eval.freq_steps == 0 {
            return Err(TrainError::BadSpec(
                "evaluation needs at least 1 episode and a positive frequency".into(),
            ));
        }
        let (env, evaluator) = Self::environments(spec)?;
        let state = initial_state(spec, &env)?;
        Ok(Self {
            spec: spec.clone(),
            env,
            evaluator,
            state,
            history: History::default(),
            started: Instant::now(),
        })
    }

    /// The run of `spec` continued from a saved state.
    pub fn restore(spec: &TrainSpec, state: MethodState, env_state: &EnvState) -> Result<Self, TrainError> {
        let (mut env, mut evaluator) = Self::environments(spec)?;
        env.restore(&env_state.train).map_err(|e| TrainError::BadSpec(e.to_string()))?;
        evaluator.set_stream(env_state.eval_stream.clone());
        Ok(Self {
            spec: spec.clone(),
            env,
            evaluator,
            state,
            history: History::default(),
            started: Instant::now(),
        })
    }

    /// The training environment, and the evaluator on its own instance (C2HRL's with its
    /// FITNESS episode count).
    fn environments(spec: &TrainSpec) -> Result<(tasks::LocomotionEnv, Evaluator), TrainError> {
        let model = tasks::load_model(spec.task, &crate::assets::assets_dir())?;
        let env = tasks::LocomotionEnv::new(spec.task, TaskOptions::default(), model.clone())?;
        let eval_env = tasks::LocomotionEnv::new(spec.task, TaskOptions::default(), model)?;
        let mut eval = spec.eval.clone();
        if let Some(variant) = spec.method.c2hrl_variant() {
            let config = c2hrl_config(
                variant,
                spec.total_steps,
                spec.iteration_steps,
                &spec.overrides,
                spec.step_scale,
            )?;
            eval.episodes = config.fitness_eval_episodes;
        }
        Ok((env, Evaluator::new(Box::new(eval_env), eval, spec.seed)))
    }

    /// The method's state.
    #[must_use]
    pub fn state(&self) -> &MethodState {
        &self.state
    }

    /// The environments' state.
    #[must_use]
    pub fn env_state(&self) -> EnvState {
        EnvState { train: self.env.snapshot(), eval_stream: self.evaluator.stream().clone() }
    }

    /// Environment steps taken.
    #[must_use]
    pub fn env_steps(&self) -> usize {
        self.state.env_steps()
    }

    /// Seconds the run has taken so far, across processes ([`History::prior_seconds`]).
    #[must_use]
    pub fn seconds(&self) -> f64 {
        self.history.prior_seconds + self.started.elapsed().as_secs_f64()
    }

    /// Runs until the budget is spent or `pause` says stop.
    pub fn advance(
        &mut self,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<TrainResult>, TrainError> {
        let spec = &self.spec;
        self.state.advance(&mut self.env, &mut self.evaluator, observer, pause).map_err(|source| {
            TrainError::Run { task: spec.task, method: spec.method, seed: spec.seed, source }
        })
    }
}

/// The state of a fresh run of `spec` on `env`.
fn initial_state(spec: &TrainSpec, env: &tasks::LocomotionEnv) -> Result<MethodState, TrainError> {
    let reset_rng = stream(spec.seed, "env/reset");
    let (obs_dim, bounds) = (env.observation_dim(), env.action_bounds().clone());
    let no_presets = |what: &str| match &spec.preset {
        Some(preset) => Err(TrainError::BadSpec(format!("{what} has no presets (got {preset:?})"))),
        None => Ok(()),
    };
    if let Some(variant) = spec.method.c2hrl_variant() {
        no_presets(spec.method.name())?;
        let config =
            c2hrl_config(variant, spec.total_steps, spec.iteration_steps, &spec.overrides, spec.step_scale)?;
        let agents = build_pool(spec, obs_dim, &bounds, &config)?;
        let dims = (obs_dim, env.action_dim());
        let run = C2hrl::new(&config, agents, dims, reset_rng, stream(spec.seed, "c2hrl/hm-coins"));
        return Ok(MethodState::C2hrl(Box::new(run)));
    }
    let memory =
        |buffer: usize| ReplayMemory::new(obs_dim, env.action_dim(), buffer.min(spec.total_steps.max(1)));
    Ok(match spec.method {
        MethodName::Cerl => {
            no_presets("cerl")?;
            let config = cerl_config(spec.total_steps, &spec.overrides, spec.step_scale)?;
            let learners = build_cerl_portfolio(&config, obs_dim, &bounds, spec.seed);
            let population = Ea::new(
                EaConfig::cerl(),
                obs_dim,
                bounds,
                &mut stream(spec.seed, "cerl/population/init"),
                stream(spec.seed, "cerl/population/operators"),
            );
            let (noise, allocation) = (stream(spec.seed, "cerl/noise"), stream(spec.seed, "cerl/allocation"));
            let dims = (obs_dim, env.action_dim());
            let run = Cerl::new(&config, learners, population, dims, reset_rng, noise, allocation);
            MethodState::Cerl(Box::new(run))
        }
        MethodName::Ea => {
            no_presets("the ea method")?;
            let ea = build_ea(ea_config(spec.task, &spec.overrides)?, obs_dim, bounds, spec.seed);
            MethodState::Ea(Box::new(Evolution::new(ea, reset_rng, spec.total_steps)))
        }
        MethodName::Td3 => {
            let config = td3_config(spec.preset.as_deref(), spec.task, &spec.overrides, spec.step_scale)?;
            let buffer = config.buffer;
            let agent = Td3::new(config, obs_dim, bounds, AgentStreams::new(spec.seed, "td3"));
            MethodState::Td3(Box::new(Standalone::new(agent, memory(buffer), reset_rng, spec.total_steps)))
        }
        MethodName::Sac => {
            let config = sac_config(spec.preset.as_deref(), &spec.overrides, spec.step_scale)?;
            let buffer = config.buffer;
            let agent = Sac::new(config, obs_dim, bounds, AgentStreams::new(spec.seed, "sac"));
            MethodState::Sac(Box::new(Standalone::new(agent, memory(buffer), reset_rng, spec.total_steps)))
        }
        MethodName::C2hrl | MethodName::C2hrlHm | MethodName::C2hrlGc => unreachable!("handled above"),
    })
}

/// Trains one method on one task, uninterrupted, and returns its learning curve (and
/// C2HRL's iteration log).
pub fn train(spec: &TrainSpec, observer: &mut dyn Observer) -> Result<TrainResult, TrainError> {
    Ok(Session::new(spec)?.advance(observer, &mut Never)?.done())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quick profile (× 0.05) keeps the published proportions inside the methods too.
    #[test]
    fn a_step_scale_shrinks_warm_ups_memories_and_burn_in_together() {
        let scale = StepScale(0.05);
        assert_eq!(scale.td3(Td3Config::preset(Td3Preset::Paper2018, "hopper")).start_steps, 50);
        let sac = scale.sac(SacConfig::preset(SacPreset::Spinup2020));
        assert_eq!((sac.start_steps, sac.update_after), (500, 50));
        let c2hrl = scale.c2hrl(C2hrlConfig::default());
        assert_eq!((c2hrl.hm.capacity, c2hrl.hm.min_size), (1_000, 500));
        assert_eq!(scale.cerl(CerlConfig::default(), 256).burn_in, 256, "never below one batch");
        assert_eq!(StepScale::FULL.td3(Td3Config::preset(Td3Preset::Repo2023, "ant")).start_steps, 25_000);
    }
}
