//! A training run in progress and its state: what `c2hrl train` and a grid cell advance, and
//! what a checkpoint saves and restores (issue #8). The method's state ([`MethodState`]) plus
//! the training environment's MuJoCo state and the evaluator's stream ([`EnvState`]) are
//! everything a run's future depends on.

use std::time::Instant;

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Sac, Td3};
use algorithms::env::Env;
use algorithms::evaluation::{EvalPoint, Evaluator};
use algorithms::methods::c2hrl::{C2hrl, C2hrlResult};
use algorithms::methods::cerl::{Cerl, CerlResult};
use algorithms::methods::{
    Advance, Evolution, MethodError, MethodName, Observer, Pause, Resumable, Standalone,
};
use algorithms::named::Named as _;
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;
use rand_chacha::ChaCha8Rng;

use crate::tasks::{self, TaskOptions, TaskSnapshot};
use crate::train::{
    TrainError, TrainResult, TrainSpec, build_cerl_portfolio, build_ea, build_pool, c2hrl_config,
    cerl_config, ea_config, sac_config, td3_config,
};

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
        Ok(Self::assemble(spec, env, evaluator, state))
    }

    /// The run of `spec` continued from a saved state.
    pub fn restore(spec: &TrainSpec, state: MethodState, env_state: &EnvState) -> Result<Self, TrainError> {
        let (mut env, mut evaluator) = Self::environments(spec)?;
        env.restore(&env_state.train).map_err(|e| TrainError::BadSpec(e.to_string()))?;
        evaluator.set_stream(env_state.eval_stream.clone());
        Ok(Self::assemble(spec, env, evaluator, state))
    }

    /// A session taken over by this process now (its history is set by whoever resumes it).
    fn assemble(
        spec: &TrainSpec,
        env: tasks::LocomotionEnv,
        evaluator: Evaluator,
        state: MethodState,
    ) -> Self {
        Self {
            spec: spec.clone(),
            env,
            evaluator,
            state,
            history: History::default(),
            started: Instant::now(),
        }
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
