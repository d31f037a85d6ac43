//! C2HRL's pool (§7.3, §7.11): the agents, the shared memory M and the high-value memory HM,
//! and one iteration of one agent: its episodes, what they store, its training on minibatches
//! drawn from HM or M, and its FITNESS evaluation.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::C2hrlConfig;
use super::config::{IterationBoundary, LearnSchedule};
use super::high_value_memory::{HighValueMemory, PoolBatches};
use super::selection::{Competitors, IterationOutcome};
use super::ucb::AgentStatus;
use crate::agents::ea::Ea;
use crate::agents::ea::IterationMode;
use crate::agents::{Learner, Sac, Td3};
use crate::env::Env;
use crate::evaluation::Evaluator;
use crate::methods::diagnostics::Diagnostics;
use crate::methods::{MethodError, Pause, Trajectory};
use crate::replay::ReplayMemory;

/// The longest episode of the six tasks (their 1,000-step time limit, TASKS.md §2): how far
/// an iteration that finishes its episode can pass the budget.
const LONGEST_EPISODE: usize = 1_000;

/// A gradient learner of the pool: concrete types, so that the pool serialises (checkpoints).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum RlAgent {
    Td3(Box<Td3>),
    Sac(Box<Sac>),
}

impl From<Td3> for RlAgent {
    fn from(agent: Td3) -> Self {
        Self::Td3(Box::new(agent))
    }
}

impl From<Sac> for RlAgent {
    fn from(agent: Sac) -> Self {
        Self::Sac(Box::new(agent))
    }
}

impl RlAgent {
    fn learner(&self) -> &dyn Learner {
        match self {
            Self::Td3(agent) => agent.as_ref(),
            Self::Sac(agent) => agent.as_ref(),
        }
    }

    fn learner_mut(&mut self) -> &mut dyn Learner {
        match self {
            Self::Td3(agent) => agent.as_mut(),
            Self::Sac(agent) => agent.as_mut(),
        }
    }
}

/// A pool member.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum PoolAgent {
    /// TD3 or SAC, with its HM sampling probability.
    Learner {
        learner: RlAgent,
        hm_prob: f64,
    },
    Ea(Box<Ea>),
}

impl PoolAgent {
    /// Environment steps this agent acted, as it counts them itself (warm-up included).
    #[must_use]
    pub fn env_steps(&self) -> usize {
        match self {
            Self::Learner { learner, .. } => learner.learner().env_steps(),
            Self::Ea(ea) => ea.env_steps(),
        }
    }

    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Learner { learner, .. } => learner.learner().name(),
            Self::Ea(_) => "ea",
        }
    }

    /// Gradient iterations an RL agent has done (`None` for the EA).
    #[cfg(feature = "testing")]
    #[must_use]
    pub fn gradient_iterations(&self) -> Option<u64> {
        match self {
            Self::Learner { learner, .. } => Some(learner.learner().iterations()),
            Self::Ea(_) => None,
        }
    }

    /// Its deterministic policy as a stand-alone value (what it is evaluated with).
    #[must_use]
    pub fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy {
        match self {
            Self::Learner { learner, .. } => learner.learner().deterministic_policy(),
            Self::Ea(ea) => ea.deterministic_policy(),
        }
    }
}

/// The episode in progress, kept until the HM decision (§7.11).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Episode {
    transitions: Trajectory,
    total: f64,
}

/// What the iteration in progress has done so far.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct IterationCounters {
    steps: usize,
    episodes: usize,
    /// Σ and max of the returns of the iteration's complete episodes.
    #[serde(default)]
    return_sum: f64,
    #[serde(default)]
    return_max: Option<f64>,
    admitted: usize,
    /// Minibatch samples drawn, and those from HM.
    #[serde(alias = "batches")]
    samples: usize,
    #[serde(alias = "batches_from_high_value")]
    samples_from_high_value: usize,
    /// Updates the native schedule made due, held for the iteration's end
    /// (`learn_schedule = end_of_iteration`).
    #[serde(default)]
    deferred_updates: usize,
}

/// The pool's state: agents, memories, the training environment's stream, and the iteration
/// and episode in progress. Checkpoints hold it in the layout of the module `wire` below.
#[derive(Debug, Clone)]
pub(super) struct PoolState {
    pub(super) agents: Vec<PoolAgent>,
    shared: ReplayMemory,
    /// HM, with its admission threshold (`None` for C2HRL-HM).
    high_value: Option<HighValueMemory>,
    pub(super) total: usize,
    reset_rng: ChaCha8Rng,
    /// The HM/M coins of every minibatch (D-19); the run's other streams share its key.
    pub(super) coins: ChaCha8Rng,
    iteration: Option<IterationCounters>,
    episode: Option<Episode>,
    pub(super) diagnostics: Diagnostics,
    /// Measured runs only: each agent's policy networks as its latest FITNESS measured them
    /// (what the pool deploys, `eval_policy = deployed`; the networks' action map never
    /// changes, so the live agent supplies it).
    pub(super) snapshots: Vec<Vec<crate::nn::Mlp<f32>>>,
}

impl PoolState {
    /// A fresh pool of `agents` with empty memories, on an environment of `dims`.
    pub(super) fn new(
        config: &C2hrlConfig,
        agents: Vec<PoolAgent>,
        dims: (usize, usize),
        reset_rng: ChaCha8Rng,
        hm_coins: ChaCha8Rng,
    ) -> Self {
        let (obs_dim, action_dim) = dims;
        // An iteration finishing its episode may pass the budget by one episode; a measured
        // run never passes it and may be extended, so its memory is the configured one (it
        // allocates as it fills, and evicts nothing before either is full).
        let shared_capacity = if config.measured() {
            config.shared_capacity
        } else {
            config.shared_capacity.min(config.total_steps + LONGEST_EPISODE)
        };
        let shared_capacity = shared_capacity.max(1);
        Self {
            agents,
            shared: ReplayMemory::new(obs_dim, action_dim, shared_capacity),
            high_value: config
                .hm
                .enabled
                .then(|| HighValueMemory::new(obs_dim, action_dim, config.hm.capacity)),
            total: 0,
            reset_rng,
            coins: hm_coins,
            iteration: None,
            episode: None,
            diagnostics: Diagnostics::default(),
            snapshots: Vec::new(),
        }
    }

    /// The diagnostics with every RL agent's window closed at the current step, the agents'
    /// windows left open.
    pub(super) fn closed_diagnostics(&self) -> Diagnostics {
        let learners = self.agents.iter().filter_map(|agent| match agent {
            PoolAgent::Learner { learner, .. } => {
                Some((learner.learner().name().to_owned(), learner.learner()))
            }
            PoolAgent::Ea(_) => None,
        });
        self.diagnostics.closed_at(self.total, learners)
    }

    /// Closes every RL agent's window of update diagnostics at the current step.
    pub(super) fn close_update_windows(&mut self) {
        for agent in &mut self.agents {
            if let PoolAgent::Learner { learner, .. } = agent {
                let learner = learner.learner_mut();
                let name = learner.name();
                self.diagnostics.take(self.total, name, learner);
            }
        }
    }
}

/// The pool at work: its state with the environment and the FITNESS evaluator.
pub(super) struct Pool<'a> {
    pub(super) config: &'a C2hrlConfig,
    pub(super) state: &'a mut PoolState,
    pub(super) env: &'a mut dyn Env,
    pub(super) evaluator: &'a mut Evaluator,
}

impl Pool<'_> {
    /// STORE_EPISODE (§7.11): every transition is already in M; maybe copy the episode to HM.
    fn store(&mut self, episode: &Episode, ea_previous_max: Option<f64>) -> usize {
        let Some(hm) = self.state.high_value.as_mut() else { return 0 };
        hm.admit(episode.total, &episode.transitions, ea_previous_max, &self.config.hm)
    }

    /// Runs (or continues) one episode of agent `index`; every step goes to M, and (for RL
    /// agents) training happens on the agent's native schedule, minibatches routed by
    /// [`PoolBatches`]. `false` if `pause` stopped it.
    fn run_episode(
        &mut self,
        index: usize,
        budget: usize,
        counters: &mut IterationCounters,
        pause: &mut dyn Pause,
    ) -> Result<bool, MethodError> {
        let truncate = self.config.iteration_boundary == IterationBoundary::Truncate
            && matches!(self.state.agents[index], PoolAgent::Learner { .. });
        let mut episode = self.episode_in_progress()?;
        let mut action = vec![0.0; self.env.action_dim()];
        loop {
            if pause.now(self.state.total) {
                self.state.episode = Some(episode);
                return Ok(false);
            }
            let obs = self.env.observation().to_vec();
            match &mut self.state.agents[index] {
                PoolAgent::Learner { learner, .. } => {
                    learner.learner_mut().behaviour_action(&obs, &mut action)?;
                }
                PoolAgent::Ea(ea) => ea.act(&obs, &mut action)?,
            }
            let outcome = self.env.step(&action)?;
            let next = self.env.observation();
            self.state.shared.push(&obs, &action, outcome.reward, next, outcome.terminated);
            episode.total += outcome.reward;
            episode.transitions.push(&obs, &action, outcome.reward, next, outcome.terminated);
            self.state.total += 1;
            counters.steps += 1;
            // D-3's `truncate`: the episode ends here for the agent (its episode-end learning
            // included), though not for the task.
            let cut = truncate && !outcome.done() && counters.steps >= budget;
            let due = self.updates_due(index, outcome.done() || cut, episode.transitions.len());
            if outcome.done() {
                self.finish_episode(index, &episode, counters);
            }
            match self.config.learn_schedule {
                LearnSchedule::Native if due > 0 => self.learn(index, due, counters)?,
                LearnSchedule::EndOfIteration => counters.deferred_updates += due,
                LearnSchedule::Native => {}
            }
            if self.state.diagnostics.window_ends(self.state.total) {
                self.state.close_update_windows();
            }
            if outcome.done() || cut {
                return Ok(true);
            }
        }
    }

    /// The episode a pause left in progress, or a new one from a reset.
    fn episode_in_progress(&mut self) -> Result<Episode, MethodError> {
        if let Some(episode) = self.state.episode.take() {
            return Ok(episode);
        }
        self.env.reset(&mut self.state.reset_rng)?;
        let (obs_dim, action_dim) = (self.env.observation_dim(), self.env.action_dim());
        Ok(Episode { transitions: Trajectory::new(obs_dim, action_dim), total: 0.0 })
    }

    /// Gradient iterations agent `index`'s native schedule makes due after the step just taken
    /// (none for the EA).
    fn updates_due(&self, index: usize, episode_ended: bool, episode_len: usize) -> usize {
        match &self.state.agents[index] {
            PoolAgent::Learner { learner, .. } => {
                let learner = learner.learner();
                learner.schedule().iterations_due(learner.env_steps() - 1, episode_ended, episode_len)
            }
            PoolAgent::Ea(_) => 0,
        }
    }

    /// A complete episode of agent `index`: the HM decision first, then the episode's records
    /// (and the EA's generation, if this episode ended one); the episode-end learning follows
    /// in the caller (§7.6).
    fn finish_episode(&mut self, index: usize, episode: &Episode, counters: &mut IterationCounters) {
        let previous_max = match &self.state.agents[index] {
            PoolAgent::Ea(ea) => Some(ea.previous_max()),
            PoolAgent::Learner { .. } => None,
        };
        counters.admitted += self.store(episode, previous_max);
        let (total, name) = (self.state.total, self.state.agents[index].name());
        self.state.diagnostics.episode(total, name, episode.total, episode.transitions.len());
        if let PoolAgent::Ea(ea) = &mut self.state.agents[index]
            && let Some(summary) = ea.finish_episode(episode.total)
        {
            self.state.diagnostics.generation(total, name, &summary);
        }
        counters.episodes += 1;
        counters.return_sum += episode.total;
        counters.return_max = Some(counters.return_max.map_or(episode.total, |m| m.max(episode.total)));
    }

    /// `iterations` LEARN_STEPs of RL agent `index` (§7.6).
    fn learn(
        &mut self,
        index: usize,
        iterations: usize,
        counters: &mut IterationCounters,
    ) -> Result<(), MethodError> {
        let state = &mut *self.state;
        let PoolAgent::Learner { learner, hm_prob } = &mut state.agents[index] else { return Ok(()) };
        let mut source = PoolBatches {
            shared: &state.shared,
            high_value: state.high_value.as_ref().map(HighValueMemory::memory),
            min_size: self.config.hm.min_size,
            prob: *hm_prob,
            mix: self.config.hm.mix,
            coins: &mut state.coins,
            from_high_value: 0,
            drawn: 0,
            indices: Vec::new(),
        };
        learner.learner_mut().train(iterations, &mut source)?;
        counters.samples += source.drawn;
        counters.samples_from_high_value += source.from_high_value;
        Ok(())
    }
}

/// FITNESS(i) (§7.8) at `env_steps`: agent `index`'s deterministic policy on the evaluator's
/// start states, or, when the run is measured, `c2hrl.fitness_eval_episodes` episodes from
/// start states of its own (restarted at every FITNESS, as §8 restarts the curve's), the
/// policy kept as the one the pool would deploy.
pub(super) fn fitness(
    config: &C2hrlConfig,
    state: &mut PoolState,
    evaluator: &mut Evaluator,
    index: usize,
    env_steps: usize,
) -> Result<crate::evaluation::EvalPoint, MethodError> {
    let policy = state.agents[index].deterministic_policy();
    if !config.measured() {
        return Ok(evaluator.evaluate(env_steps, &policy)?);
    }
    let mut starts = evaluator.independent_starts(super::FITNESS_STARTS);
    let point = evaluator.evaluate_from(&mut starts, config.fitness_eval_episodes, env_steps, &policy)?;
    // The untrained agents are measured first, in pool order.
    if let Some(kept) = state.snapshots.get_mut(index) {
        *kept = policy.networks;
    } else {
        state.snapshots.push(policy.networks);
    }
    Ok(point)
}

impl Pool<'_> {
    /// Whether agent `index` is the EA in the middle of a generation it must finish before
    /// its iteration ends (`ea.iteration_mode = whole_generations`, D-2).
    fn ea_finishes_generation(&self, index: usize) -> bool {
        matches!(&self.state.agents[index], PoolAgent::Ea(ea)
            if ea.config().iteration_mode == IterationMode::WholeGenerations && ea.mid_generation())
    }
}

impl Competitors for Pool<'_> {
    fn agents(&self) -> usize {
        self.state.agents.len()
    }

    fn name(&self, index: usize) -> &str {
        self.state.agents[index].name()
    }

    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        status: &[AgentStatus],
        pause: &mut dyn Pause,
    ) -> Result<Option<IterationOutcome>, MethodError> {
        let mut counters = if let Some(counters) = self.state.iteration.take() {
            counters
        } else {
            if let Some(hm) = self.state.high_value.as_mut() {
                hm.set_threshold(status, self.config.hm.threshold);
            }
            IterationCounters::default()
        };
        // An episode running at the budget still runs to its end (D-3: complete episodes), unless
        // `iteration_boundary = truncate` cuts an RL agent's there; with `ea.iteration_mode =
        // whole_generations` the EA also finishes its generation (D-2).
        while counters.steps < budget || self.state.episode.is_some() || self.ea_finishes_generation(index) {
            if !self.run_episode(index, budget, &mut counters, pause)? {
                self.state.iteration = Some(counters);
                return Ok(None);
            }
        }
        // D-4's `end_of_iteration`: the updates the native schedule made due, now; D-1's
        // alternative: the idle RL agents learn as many updates as this iteration collected.
        if counters.deferred_updates > 0 {
            let updates = std::mem::take(&mut counters.deferred_updates);
            self.learn(index, updates, &mut counters)?;
        }
        if self.config.learn_non_chosen {
            for other in (0..self.state.agents.len()).filter(|&j| j != index) {
                self.learn(other, counters.steps, &mut IterationCounters::default())?;
            }
        }
        let steps = self.state.total;
        let fitness = fitness(self.config, self.state, self.evaluator, index, steps)?;
        Ok(Some(IterationOutcome {
            steps: counters.steps,
            episodes: counters.episodes,
            fitness,
            train_mean_return: counters.return_sum / counters.episodes.max(1) as f64,
            train_max_return: counters.return_max.unwrap_or(f64::NAN),
            shared_len: self.state.shared.len(),
            high_value_len: self.state.high_value.as_ref().map_or(0, HighValueMemory::len),
            admitted_to_high_value: counters.admitted,
            high_value_batch_fraction: if counters.samples == 0 {
                0.0
            } else {
                counters.samples_from_high_value as f64 / counters.samples as f64
            },
        }))
    }
}

/// [`PoolState`] as checkpoints hold it: its fields in the order they have always been written
/// (HM's threshold, M, HM, HM's episodes, …), so that checkpoints and kept final states written
/// before HM was a type of its own still load. bincode writes fields by position, and a slice,
/// a reference or a `Vec` the same way.
mod wire {
    use rand_chacha::ChaCha8Rng;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::{Episode, HighValueMemory, IterationCounters, PoolAgent, PoolState};
    use crate::methods::Trajectory;
    use crate::methods::diagnostics::Diagnostics;
    use crate::nn::Mlp;
    use crate::replay::ReplayMemory;

    #[derive(Serialize)]
    struct Borrowed<'a> {
        agents: &'a [PoolAgent],
        hm_threshold: f64,
        shared: &'a ReplayMemory,
        high_value: Option<&'a ReplayMemory>,
        high_value_episodes: &'a [(f64, Trajectory)],
        total: usize,
        reset_rng: &'a ChaCha8Rng,
        coins: &'a ChaCha8Rng,
        iteration: &'a Option<IterationCounters>,
        episode: &'a Option<Episode>,
        diagnostics: &'a Diagnostics,
        snapshots: &'a [Vec<Mlp<f32>>],
    }

    #[derive(Deserialize)]
    struct Owned {
        agents: Vec<PoolAgent>,
        hm_threshold: f64,
        shared: ReplayMemory,
        high_value: Option<ReplayMemory>,
        #[serde(default)]
        high_value_episodes: Vec<(f64, Trajectory)>,
        total: usize,
        reset_rng: ChaCha8Rng,
        coins: ChaCha8Rng,
        iteration: Option<IterationCounters>,
        episode: Option<Episode>,
        diagnostics: Diagnostics,
        #[serde(default)]
        snapshots: Vec<Vec<Mlp<f32>>>,
    }

    impl Serialize for PoolState {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let hm = self.high_value.as_ref();
            Borrowed {
                agents: &self.agents,
                // Without HM the threshold is never read; it is written as HM's initial value.
                hm_threshold: hm.map_or(f64::NEG_INFINITY, |hm| hm.threshold),
                shared: &self.shared,
                high_value: hm.map(HighValueMemory::memory),
                high_value_episodes: hm.map_or(&[], |hm| &hm.episodes),
                total: self.total,
                reset_rng: &self.reset_rng,
                coins: &self.coins,
                iteration: &self.iteration,
                episode: &self.episode,
                diagnostics: &self.diagnostics,
                snapshots: &self.snapshots,
            }
            .serialize(serializer)
        }
    }

    impl<'de> Deserialize<'de> for PoolState {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            let o = Owned::deserialize(deserializer)?;
            let high_value = o.high_value.map(|memory| HighValueMemory {
                threshold: o.hm_threshold,
                memory,
                episodes: o.high_value_episodes,
            });
            Ok(PoolState {
                agents: o.agents,
                shared: o.shared,
                high_value,
                total: o.total,
                reset_rng: o.reset_rng,
                coins: o.coins,
                iteration: o.iteration,
                episode: o.episode,
                diagnostics: o.diagnostics,
                snapshots: o.snapshots,
            })
        }
    }
}
