//! C2HRL (Zheng et al., AAMAS 2020), spec/ALGORITHMS.md §7, and its ablations.
//!
//! A pool of heterogeneous agents (default [TD3, SAC, EA]) shares one environment-step
//! budget T_m, cut into iterations of T steps. In the forced generation every agent runs one
//! iteration; afterwards each generation runs one iteration of the agent with the largest UCB
//! score (growth capacity, Eq. 7–9; or the classic value, Eq. 6, for C2HRL-GC). Everything any
//! agent collects goes to the shared memory M; episodes that beat the pool's weakest fitness
//! are also copied into the high-value memory HM, from which the RL agents draw a share of their
//! minibatches (none at all for C2HRL-HM).
//!
//! The ablations are this code with a switch: `c2hrl-hm` sets `hm.enabled = false`, `c2hrl-gc`
//! sets `selection.value = classic`.

use std::time::Instant;

use rand::{Rng, RngCore};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Advance, MethodError, Never, Observer, Pause, Resumable, Trajectory};
use crate::agents::ea::Ea;
use crate::agents::{BatchSource, Learner, Sac, Td3};
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::replay::{Batch, ReplayMemory};
use crate::select::{AgentStatus, SelectionParams, UcbValue, select, update_status};

/// The high-value memory's parameters (`hm.*`, §7.2, D-16 – D-19).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HmConfig {
    /// false = C2HRL-HM: no HM at all.
    pub enabled: bool,
    /// Capacity in transitions (FIFO). 20,000.
    pub capacity: usize,
    /// HM is sampled only while it holds more than this many transitions (h_t). 10,000.
    pub min_size: usize,
    /// Probability that a TD3 / SAC minibatch comes from HM. 0.4 / 0.3.
    pub sample_prob_td3: f64,
    pub sample_prob_sac: f64,
    /// An EA episode enters HM only if it also beats f′ by more than this (F_t). 10.
    pub ea_margin: f64,
}

impl Default for HmConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            capacity: 20_000,
            min_size: 10_000,
            sample_prob_td3: 0.4,
            sample_prob_sac: 0.3,
            ea_margin: 10.0,
        }
    }
}

/// C2HRL's hyper-parameters (`c2hrl.*`, `ucb.*`, `hm.*`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct C2hrlConfig {
    /// Iteration length T in environment steps. 10,000.
    pub iteration_steps: usize,
    /// Total budget T_m (also the t_i/T_m denominator, D-9). 1,000,000.
    pub total_steps: usize,
    /// G: generations while g < G are forced. 2.
    pub fair_generations: usize,
    /// Where g starts (D-14: 1, so G = 2 means one forced generation).
    pub generation_counter_start: usize,
    /// Capacity of the shared memory M. 1e6.
    pub shared_capacity: usize,
    /// Episodes of each FITNESS evaluation (D-5). 5.
    pub fitness_eval_episodes: usize,
    pub selection: SelectionParams,
    pub hm: HmConfig,
}

impl Default for C2hrlConfig {
    fn default() -> Self {
        Self {
            iteration_steps: 10_000,
            total_steps: 1_000_000,
            fair_generations: 2,
            generation_counter_start: 1,
            shared_capacity: 1_000_000,
            fitness_eval_episodes: 5,
            selection: SelectionParams::default(),
            hm: HmConfig::default(),
        }
    }
}

impl C2hrlConfig {
    /// The configuration a method name stands for: `c2hrl`, `c2hrl-hm` or `c2hrl-gc`.
    #[must_use]
    pub fn for_variant(variant: Variant) -> Self {
        let mut config = Self::default();
        match variant {
            Variant::Full => {}
            Variant::NoHighValueMemory => config.hm.enabled = false,
            Variant::ClassicUcb => config.selection.value = UcbValue::Classic,
        }
        config
    }
}

/// C2HRL and its two ablations (§7.12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Full,
    /// C2HRL-HM.
    NoHighValueMemory,
    /// C2HRL-GC.
    ClassicUcb,
}

/// A gradient learner of the pool: concrete types, so that the pool serialises (issue #8).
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
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Learner { learner, .. } => learner.learner().name(),
            Self::Ea(_) => "ea",
        }
    }

    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), crate::agents::AgentError> {
        match self {
            Self::Learner { learner, .. } => learner.learner_mut().policy_action(obs, action),
            Self::Ea(ea) => ea.policy_action(obs, action),
        }
    }
}

/// One iteration of one agent (§7.13): the record Table 3 is computed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub generation: usize,
    pub agent: usize,
    pub agent_name: String,
    pub forced: bool,
    pub steps: usize,
    pub episodes: usize,
    /// T_total after the iteration.
    pub total_steps: usize,
    /// t_i and y_i after the iteration.
    pub agent_steps: usize,
    pub agent_visits: usize,
    /// f, ĝ_i, p_i and v_i after the iteration.
    pub fitness: f64,
    pub scaled_growth: f64,
    pub growth: f64,
    pub classic: f64,
    /// U_j of every agent and the choice, from the SELECT after this iteration's generation.
    pub scores: Vec<f64>,
    pub chosen: usize,
    pub shared_len: usize,
    pub high_value_len: usize,
    pub admitted_to_high_value: usize,
    /// Fraction of this iteration's minibatches drawn from HM.
    pub high_value_batch_fraction: f64,
    /// Wall-clock seconds (informational: the only field that differs between reruns; an
    /// iteration resumed from a checkpoint counts its time since the resume).
    pub wall_seconds: f64,
}

/// What a C2HRL run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct C2hrlResult {
    pub curve: Vec<EvalPoint>,
    pub iterations: Vec<IterationRecord>,
}

/// Everything a C2HRL run needs besides its configuration.
#[allow(missing_debug_implementations)] // holds a `dyn Env`
pub struct C2hrlRun<'a> {
    pub agents: Vec<PoolAgent>,
    pub env: &'a mut dyn Env,
    pub reset_rng: &'a mut ChaCha8Rng,
    /// FITNESS evaluations (§7.8): `fitness_eval_episodes` each, fresh start states each time.
    pub evaluator: &'a mut Evaluator,
    /// Coins deciding HM vs M per minibatch, and minibatch indices.
    pub hm_coins: ChaCha8Rng,
}

/// Minibatches for one RL agent: from HM with probability q while HM holds more than h_t
/// transitions, otherwise from M; the whole batch from one memory (D-19).
struct PoolBatches<'a> {
    shared: &'a ReplayMemory,
    high_value: Option<&'a ReplayMemory>,
    min_size: usize,
    prob: f64,
    coins: &'a mut ChaCha8Rng,
    from_high_value: usize,
    drawn: usize,
}

impl BatchSource for PoolBatches<'_> {
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch) {
        let u: f64 = self.coins.random();
        self.drawn += 1;
        match self.high_value {
            Some(hm) if hm.len() > self.min_size && u < self.prob => {
                self.from_high_value += 1;
                hm.sample(rng, true, batch);
            }
            _ => self.shared.sample(rng, true, batch),
        }
    }

    fn len(&self) -> usize {
        self.shared.len()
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
    admitted: usize,
    batches: usize,
    batches_from_high_value: usize,
}

/// The pool's state: agents, memories, the training environment's stream, and the iteration
/// and episode in progress.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct PoolState {
    agents: Vec<PoolAgent>,
    /// θ = min_j F_j as of the current iteration's start (D-16).
    hm_threshold: f64,
    shared: ReplayMemory,
    high_value: Option<ReplayMemory>,
    total: usize,
    reset_rng: ChaCha8Rng,
    coins: ChaCha8Rng,
    iteration: Option<IterationCounters>,
    episode: Option<Episode>,
}

/// The pool at work: its state with the environment and the FITNESS evaluator.
struct Pool<'a> {
    config: &'a C2hrlConfig,
    state: &'a mut PoolState,
    env: &'a mut dyn Env,
    evaluator: &'a mut Evaluator,
}

impl Pool<'_> {
    /// STORE_EPISODE (§7.11): every transition is already in M; maybe copy the episode to HM.
    fn store(&mut self, episode: &Episode, ea_previous_max: Option<f64>) -> usize {
        let Some(hm) = self.state.high_value.as_mut() else { return 0 };
        if !admits(episode.total, self.state.hm_threshold, ea_previous_max, self.config.hm.ea_margin) {
            return 0;
        }
        episode.transitions.push_into(hm);
        episode.transitions.len()
    }

    /// Runs (or continues) one episode of agent `index`; every step goes to M, and (for RL
    /// agents) training happens on the agent's native schedule, minibatches routed by
    /// [`PoolBatches`]. `false` if `pause` stopped it.
    fn run_episode(
        &mut self,
        index: usize,
        counters: &mut IterationCounters,
        pause: &mut dyn Pause,
    ) -> Result<bool, MethodError> {
        let mut episode = if let Some(episode) = self.state.episode.take() {
            episode
        } else {
            self.env.reset(&mut self.state.reset_rng)?;
            let (obs_dim, action_dim) = (self.env.observation_dim(), self.env.action_dim());
            Episode { transitions: Trajectory::new(obs_dim, action_dim), total: 0.0 }
        };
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
            let due = match &self.state.agents[index] {
                PoolAgent::Learner { learner, .. } => {
                    let learner = learner.learner();
                    learner.schedule().iterations_due(
                        learner.env_steps() - 1,
                        outcome.done(),
                        episode.transitions.len(),
                    )
                }
                PoolAgent::Ea(_) => 0,
            };
            if outcome.done() {
                // The HM decision comes first, then the episode-end learning (§7.6).
                let previous_max = match &self.state.agents[index] {
                    PoolAgent::Ea(ea) => Some(ea.previous_max()),
                    PoolAgent::Learner { .. } => None,
                };
                counters.admitted += self.store(&episode, previous_max);
                if let PoolAgent::Ea(ea) = &mut self.state.agents[index] {
                    ea.finish_episode(episode.total);
                }
                counters.episodes += 1;
            }
            if due > 0 {
                self.learn(index, due, counters)?;
            }
            if outcome.done() {
                return Ok(true);
            }
        }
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
            high_value: state.high_value.as_ref(),
            min_size: self.config.hm.min_size,
            prob: *hm_prob,
            coins: &mut state.coins,
            from_high_value: 0,
            drawn: 0,
        };
        learner.learner_mut().train(iterations, &mut source)?;
        counters.batches += source.drawn;
        counters.batches_from_high_value += source.from_high_value;
        Ok(())
    }
}

/// The HM admission rule (§7.11, D-16, D-17): an episode of return R enters HM if
/// R ≥ θ = min_j F_j; an EA episode must also beat the EA's previous generation's best f′
/// by more than the margin F_t (always true while f′ = −∞).
#[must_use]
pub fn admits(episode_return: f64, threshold: f64, ea_previous_max: Option<f64>, ea_margin: f64) -> bool {
    episode_return >= threshold && ea_previous_max.is_none_or(|f_prev| episode_return - f_prev > ea_margin)
}

/// What one iteration of one agent produced.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationOutcome {
    pub steps: usize,
    pub episodes: usize,
    /// FITNESS after the iteration (§7.8).
    pub fitness: EvalPoint,
    pub shared_len: usize,
    pub high_value_len: usize,
    pub admitted_to_high_value: usize,
    pub high_value_batch_fraction: f64,
}

/// What the selection loop needs of the pool.
pub trait Competitors {
    /// Pool size.
    fn agents(&self) -> usize;
    /// Agent `index`'s name.
    fn name(&self, index: usize) -> &str;
    /// Runs (or, after a pause, continues) one iteration of agent `index`: complete episodes
    /// until `budget` steps (D-3), then its evaluation. `status` is the pool's state before the
    /// iteration (HM threshold, D-16). `None` if `pause` stopped it.
    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        status: &[AgentStatus],
        pause: &mut dyn Pause,
    ) -> Result<Option<IterationOutcome>, MethodError>;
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
            self.state.hm_threshold = status.iter().map(|s| s.fitness).fold(f64::INFINITY, f64::min);
            IterationCounters::default()
        };
        // An episode paused at the budget still runs to its end (D-3: complete episodes).
        while counters.steps < budget || self.state.episode.is_some() {
            if !self.run_episode(index, &mut counters, pause)? {
                self.state.iteration = Some(counters);
                return Ok(None);
            }
        }
        let steps = self.state.total;
        let agent = &mut self.state.agents[index];
        let fitness = self.evaluator.evaluate(steps, &mut |obs, action| agent.policy_action(obs, action))?;
        Ok(Some(IterationOutcome {
            steps: counters.steps,
            episodes: counters.episodes,
            fitness,
            shared_len: self.state.shared.len(),
            high_value_len: self.state.high_value.as_ref().map_or(0, ReplayMemory::len),
            admitted_to_high_value: counters.admitted,
            high_value_batch_fraction: if counters.batches == 0 {
                0.0
            } else {
                counters.batches_from_high_value as f64 / counters.batches as f64
            },
        }))
    }
}

/// The selection loop's state (§7.5): statuses, the curve and log so far, and where in the
/// current generation it is.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Selection {
    status: Vec<AgentStatus>,
    latest: Vec<EvalPoint>,
    curve: Vec<EvalPoint>,
    records: Vec<IterationRecord>,
    total: usize,
    generation: usize,
    chosen: Option<usize>,
    /// The generation in progress: its first record, and the next agent to consider.
    in_generation: Option<(usize, usize)>,
}

impl Selection {
    /// The loop before its first generation, from the untrained agents' evaluations.
    pub fn new(config: &C2hrlConfig, initial: Vec<EvalPoint>, observer: &mut dyn Observer) -> Self {
        let status = initial.iter().map(|p| AgentStatus::new(p.mean_return)).collect();
        let curve = vec![best_point(&initial, 0)];
        observer.evaluation(&curve[0]);
        Self {
            status,
            latest: initial,
            curve,
            records: Vec::new(),
            total: 0,
            generation: config.generation_counter_start,
            chosen: None,
            in_generation: None,
        }
    }

    /// A forced generation, then one iteration per generation of the agent SELECT chose,
    /// until T_m steps are spent or `pause` says stop.
    pub fn advance(
        &mut self,
        config: &C2hrlConfig,
        competitors: &mut dyn Competitors,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<C2hrlResult>, MethodError> {
        while self.total < config.total_steps || self.in_generation.is_some() {
            let (first_record, mut index) = self.in_generation.unwrap_or((self.records.len(), 0));
            while index < competitors.agents() {
                self.in_generation = Some((first_record, index));
                let forced = self.generation < config.fair_generations;
                if self.total < config.total_steps && (forced || self.chosen == Some(index)) {
                    let started = Instant::now();
                    let budget = config.iteration_steps.min(config.total_steps - self.total);
                    let Some(outcome) = competitors.iteration(index, budget, &self.status, pause)? else {
                        return Ok(Advance::Paused);
                    };
                    let record =
                        self.record(config, index, forced, competitors.name(index), &outcome, started);
                    self.records.push(record);
                    self.latest[index] = outcome.fitness;
                    let point = best_point(&self.latest, self.total);
                    observer.evaluation(&point);
                    self.curve.push(point);
                }
                index += 1;
            }
            // SELECT after every generation (§7.10); its scores go into the generation's records.
            let (scores, next) = select(&self.status, &config.selection);
            for record in &mut self.records[first_record..] {
                record.scores.clone_from(&scores);
                record.chosen = next;
                observer.iteration(record);
            }
            self.chosen = Some(next);
            self.generation += 1;
            self.in_generation = None;
        }
        Ok(Advance::Done(C2hrlResult { curve: self.curve.clone(), iterations: self.records.clone() }))
    }

    /// UPDATE_STATUS after agent `index`'s iteration, and its record (scores come at SELECT).
    fn record(
        &mut self,
        config: &C2hrlConfig,
        index: usize,
        forced: bool,
        name: &str,
        outcome: &IterationOutcome,
        started: Instant,
    ) -> IterationRecord {
        self.total += outcome.steps;
        let status = &mut self.status[index];
        status.env_steps += outcome.steps;
        status.visits += outcome.episodes;
        let terms = update_status(status, outcome.fitness.mean_return, config.total_steps, &config.selection);
        let s = *status;
        IterationRecord {
            generation: self.generation,
            agent: index,
            agent_name: name.to_owned(),
            forced,
            steps: outcome.steps,
            episodes: outcome.episodes,
            total_steps: self.total,
            agent_steps: s.env_steps,
            agent_visits: s.visits,
            fitness: s.fitness,
            scaled_growth: terms.scaled_growth,
            growth: s.growth,
            classic: s.classic.unwrap_or(f64::NAN),
            scores: Vec::new(),
            chosen: index,
            shared_len: outcome.shared_len,
            high_value_len: outcome.high_value_len,
            admitted_to_high_value: outcome.admitted_to_high_value,
            high_value_batch_fraction: outcome.high_value_batch_fraction,
            wall_seconds: started.elapsed().as_secs_f64(),
        }
    }
}

/// A C2HRL run's whole state between two environment steps (issue #8).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct C2hrl {
    config: C2hrlConfig,
    pool: PoolState,
    /// `None` until the untrained agents are evaluated (§7.4).
    selection: Option<Selection>,
}

impl C2hrl {
    /// A run of `agents` with `config` on an environment of these dimensions.
    #[must_use]
    pub fn new(
        config: &C2hrlConfig,
        agents: Vec<PoolAgent>,
        dims: (usize, usize),
        reset_rng: ChaCha8Rng,
        hm_coins: ChaCha8Rng,
    ) -> Self {
        let (obs_dim, action_dim) = dims;
        let shared_capacity = config.shared_capacity.min(config.total_steps + 1_000).max(1);
        let pool = PoolState {
            agents,
            hm_threshold: f64::NEG_INFINITY,
            shared: ReplayMemory::new(obs_dim, action_dim, shared_capacity),
            high_value: config
                .hm
                .enabled
                .then(|| ReplayMemory::new(obs_dim, action_dim, config.hm.capacity.max(1))),
            total: 0,
            reset_rng,
            coins: hm_coins,
            iteration: None,
            episode: None,
        };
        Self { config: config.clone(), pool, selection: None }
    }

    /// The pool's agents.
    #[must_use]
    pub fn agents(&self) -> &[PoolAgent] {
        &self.pool.agents
    }
}

/// C2HRL (§7.4–7.5) until T_m steps are spent: the curve (max over the agents' latest fitness,
/// D-24), and one record per iteration, also reported to the observer.
impl Resumable for C2hrl {
    type Output = C2hrlResult;

    fn env_steps(&self) -> usize {
        self.pool.total
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<C2hrlResult>, MethodError> {
        let selection = if let Some(selection) = &mut self.selection {
            selection
        } else {
            // §7.4: every agent's untrained representative is evaluated once (D-6); not counted.
            let mut initial = Vec::new();
            for agent in &mut self.pool.agents {
                initial.push(evaluator.evaluate(0, &mut |obs, action| agent.policy_action(obs, action))?);
            }
            self.selection.insert(Selection::new(&self.config, initial, observer))
        };
        let mut pool = Pool { config: &self.config, state: &mut self.pool, env, evaluator };
        selection.advance(&self.config, &mut pool, observer, pause)
    }
}

/// Runs C2HRL with `config` over the agents of `run`, uninterrupted.
pub fn run_c2hrl(
    config: &C2hrlConfig,
    run: C2hrlRun<'_>,
    observer: &mut dyn Observer,
) -> Result<C2hrlResult, MethodError> {
    let C2hrlRun { agents, env, reset_rng, evaluator, hm_coins } = run;
    let dims = (env.observation_dim(), env.action_dim());
    let mut state = C2hrl::new(config, agents, dims, reset_rng.clone(), hm_coins);
    Ok(state.advance(env, evaluator, observer, &mut Never)?.done())
}

/// The main loop of §7.5 over any competitors, uninterrupted.
pub fn compete(
    config: &C2hrlConfig,
    competitors: &mut dyn Competitors,
    initial: Vec<EvalPoint>,
    observer: &mut dyn Observer,
) -> Result<C2hrlResult, MethodError> {
    Ok(Selection::new(config, initial, observer).advance(config, competitors, observer, &mut Never)?.done())
}

/// The pool's reported score: the best agent's latest evaluation (D-24).
fn best_point(latest: &[EvalPoint], env_steps: usize) -> EvalPoint {
    let best =
        latest.iter().max_by(|a, b| a.mean_return.total_cmp(&b.mean_return)).expect("the pool is not empty");
    EvalPoint { env_steps, ..best.clone() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding::stream;

    #[test]
    fn rl_episodes_need_only_beat_the_weakest_fitness() {
        assert!(admits(50.0, 50.0, None, 10.0));
        assert!(!admits(49.9, 50.0, None, 10.0));
    }

    /// Appendix A: an EA episode enters HM only when it beats both thresholds.
    #[test]
    fn ea_episodes_must_also_beat_the_previous_generation_by_the_margin() {
        assert!(admits(100.0, 0.0, Some(f64::NEG_INFINITY), 10.0));
        assert!(admits(100.0, 0.0, Some(89.9), 10.0));
        assert!(!admits(100.0, 0.0, Some(90.0), 10.0));
        assert!(!admits(100.0, 150.0, Some(0.0), 10.0));
    }

    /// Appendix A: no minibatch comes from HM while it holds h_t transitions or fewer.
    #[test]
    fn batches_come_from_the_high_value_memory_only_once_it_is_large_enough() {
        let (mut shared, mut hm) = (ReplayMemory::new(1, 1, 100), ReplayMemory::new(1, 1, 100));
        for i in 0..10 {
            shared.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            hm.push(&[f64::from(i) + 1.0], &[0.0], 1.0, &[0.0], false);
        }
        let mut coins = stream(0, "coins");
        let mut rng = stream(0, "sample");
        let mut batch = Batch::new(1, 1, 4);
        let mut draw = |min_size: usize, prob: f64, rng: &mut ChaCha8Rng, coins: &mut ChaCha8Rng| {
            let mut source = PoolBatches {
                shared: &shared,
                high_value: Some(&hm),
                min_size,
                prob,
                coins,
                from_high_value: 0,
                drawn: 0,
            };
            for _ in 0..200 {
                source.fill(rng, &mut batch);
            }
            source.from_high_value
        };
        assert_eq!(draw(10, 1.0, &mut rng, &mut coins), 0, "|HM| = h_t: never sampled");
        let from_hm = draw(9, 0.4, &mut rng, &mut coins);
        assert!((50..110).contains(&from_hm), "about 40% of 200 batches, got {from_hm}");
    }
}
