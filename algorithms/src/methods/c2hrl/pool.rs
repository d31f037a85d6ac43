//! C2HRL's pool (§7.3, §7.11): the agents, the shared memory M and the high-value memory HM,
//! and one iteration of one agent: its episodes, what they store, its training on minibatches
//! drawn from HM or M, and its FITNESS evaluation.

use rand::{Rng, RngCore};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::C2hrlConfig;
use super::config::{HmEviction, HmMix, HmThreshold, IterationBoundary, LearnSchedule};
use super::selection::{Competitors, IterationOutcome};
use crate::agents::ea::Ea;
use crate::agents::ea::IterationMode;
use crate::agents::{BatchSource, Learner, Sac, Td3};
use crate::env::Env;
use crate::evaluation::Evaluator;
use crate::methods::diagnostics::Diagnostics;
use crate::methods::{MethodError, Pause, Trajectory};
use crate::replay::{Batch, ReplayMemory};
use crate::select::AgentStatus;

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

/// Minibatches for one RL agent while HM holds more than h_t transitions: the whole batch
/// from HM with probability q, else from M (D-19), or round(q·B) samples from HM and the
/// rest from M (`hm.mix = fraction`). Counted in samples, so the logged fraction is the share
/// of samples from HM under either rule.
struct PoolBatches<'a> {
    shared: &'a ReplayMemory,
    high_value: Option<&'a ReplayMemory>,
    min_size: usize,
    prob: f64,
    mix: HmMix,
    coins: &'a mut ChaCha8Rng,
    from_high_value: usize,
    drawn: usize,
    indices: Vec<usize>,
}

impl BatchSource for PoolBatches<'_> {
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch) {
        let size = batch.size();
        self.drawn += size;
        let hm = self.high_value.filter(|hm| hm.len() > self.min_size);
        match (self.mix, hm) {
            (HmMix::WholeBatch, hm) => {
                let u: f64 = self.coins.random();
                match hm {
                    Some(hm) if u < self.prob => {
                        self.from_high_value += size;
                        hm.sample(rng, true, batch);
                    }
                    _ => self.shared.sample(rng, true, batch),
                }
            }
            (HmMix::Fraction, None) => self.shared.sample(rng, true, batch),
            (HmMix::Fraction, Some(hm)) => {
                let from_hm = ((self.prob * size as f64).round() as usize).min(size);
                self.from_high_value += from_hm;
                self.indices.clear();
                self.indices.extend((0..from_hm).map(|_| rng.random_range(0..hm.len())));
                hm.gather_at(&self.indices, batch, 0);
                self.indices.clear();
                self.indices.extend((from_hm..size).map(|_| rng.random_range(0..self.shared.len())));
                self.shared.gather_at(&self.indices, batch, from_hm);
            }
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
/// and episode in progress.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct PoolState {
    pub(super) agents: Vec<PoolAgent>,
    /// θ (by default min_j F_j) as of the current iteration's start (D-16).
    hm_threshold: f64,
    shared: ReplayMemory,
    high_value: Option<ReplayMemory>,
    /// HM's episodes with their returns, in admission order (`hm.eviction = lowest_return`
    /// only: HM is rebuilt from them after each admission).
    #[serde(default)]
    high_value_episodes: Vec<(f64, Trajectory)>,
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
    #[serde(default)]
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
            hm_threshold: f64::NEG_INFINITY,
            shared: ReplayMemory::new(obs_dim, action_dim, shared_capacity),
            high_value: config
                .hm
                .enabled
                .then(|| ReplayMemory::new(obs_dim, action_dim, config.hm.capacity.max(1))),
            high_value_episodes: Vec::new(),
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
        let state = &mut *self.state;
        let Some(hm) = state.high_value.as_mut() else { return 0 };
        if !admits(episode.total, state.hm_threshold, ea_previous_max, self.config.hm.ea_margin) {
            return 0;
        }
        match self.config.hm.eviction {
            HmEviction::Fifo => episode.transitions.push_into(hm),
            HmEviction::LowestReturn => {
                let kept = &mut state.high_value_episodes;
                kept.push((episode.total, episode.transitions.clone()));
                keep_highest_returns(kept, hm.capacity());
                *hm = ReplayMemory::new(hm.obs_dim(), hm.action_dim(), hm.capacity());
                for (_, transitions) in kept.iter() {
                    transitions.push_into(hm);
                }
            }
        }
        episode.transitions.len()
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
            // D-3's `truncate`: the episode ends here for the agent (its episode-end learning
            // included), though not for the task.
            let cut = truncate && !outcome.done() && counters.steps >= budget;
            let due = match &self.state.agents[index] {
                PoolAgent::Learner { learner, .. } => {
                    let learner = learner.learner();
                    learner.schedule().iterations_due(
                        learner.env_steps() - 1,
                        outcome.done() || cut,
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
                let (total, name) = (self.state.total, self.state.agents[index].name());
                self.state.diagnostics.episode(total, name, episode.total, episode.transitions.len());
                if let PoolAgent::Ea(ea) = &mut self.state.agents[index]
                    && let Some(summary) = ea.finish_episode(episode.total)
                {
                    self.state.diagnostics.generation(total, name, &summary);
                }
                counters.episodes += 1;
                counters.return_sum += episode.total;
                counters.return_max =
                    Some(counters.return_max.map_or(episode.total, |m| m.max(episode.total)));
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

/// θ of D-16 from the pool's fitness before the iteration: its minimum (an undefined F_i,
/// D-6, counts for nothing), its maximum, or −∞ for none.
#[must_use]
pub fn hm_threshold(status: &[AgentStatus], rule: HmThreshold) -> f64 {
    let defined = status.iter().map(|s| s.fitness).filter(|f| !f.is_nan());
    match rule {
        HmThreshold::MinFitness => defined.fold(f64::INFINITY, f64::min),
        HmThreshold::MaxFitness => defined.fold(f64::NEG_INFINITY, f64::max),
        HmThreshold::None => f64::NEG_INFINITY,
    }
}

impl Pool<'_> {
    /// Whether agent `index` is the EA in the middle of a generation it must finish before
    /// its iteration ends (`ea.iteration_mode = whole_generations`, D-2).
    fn ea_finishes_generation(&self, index: usize) -> bool {
        matches!(&self.state.agents[index], PoolAgent::Ea(ea)
            if ea.config().iteration_mode == IterationMode::WholeGenerations && ea.mid_generation())
    }
}

/// D-18's `lowest_return`: drops whole episodes, the lowest return first (the oldest among
/// equals), while they hold more than `capacity` transitions; the last episode always stays
/// (a ring of `capacity` then keeps its end).
fn keep_highest_returns(kept: &mut Vec<(f64, Trajectory)>, capacity: usize) {
    let mut held: usize = kept.iter().map(|(_, t)| t.len()).sum();
    while held > capacity && kept.len() > 1 {
        let lowest = kept.iter().enumerate().min_by(|a, b| a.1.0.total_cmp(&b.1.0)).map_or(0, |(i, _)| i);
        held -= kept.remove(lowest).1.len();
    }
}

/// The HM admission rule (§7.11, D-16, D-17): an episode of return R enters HM if
/// R ≥ θ (by default min_j F_j); an EA episode must also beat the EA's previous generation's best f′
/// by more than the margin F_t (always true while f′ = −∞).
#[must_use]
pub fn admits(episode_return: f64, threshold: f64, ea_previous_max: Option<f64>, ea_margin: f64) -> bool {
    episode_return >= threshold && ea_previous_max.is_none_or(|f_prev| episode_return - f_prev > ea_margin)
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
            self.state.hm_threshold = hm_threshold(status, self.config.hm.threshold);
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
            high_value_len: self.state.high_value.as_ref().map_or(0, ReplayMemory::len),
            admitted_to_high_value: counters.admitted,
            high_value_batch_fraction: if counters.samples == 0 {
                0.0
            } else {
                counters.samples_from_high_value as f64 / counters.samples as f64
            },
        }))
    }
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

    /// D-16's alternatives: θ is the pool's highest fitness, or nothing; an undefined
    /// fitness (D-6) counts for neither end.
    #[test]
    fn the_hm_threshold_follows_its_rule() {
        let status = [-50.0, 300.0, f64::NAN].map(AgentStatus::new);
        assert_eq!(hm_threshold(&status, HmThreshold::MinFitness), -50.0);
        assert_eq!(hm_threshold(&status, HmThreshold::MaxFitness), 300.0);
        assert_eq!(hm_threshold(&status, HmThreshold::None), f64::NEG_INFINITY);
        assert!(admits(-1e9, hm_threshold(&status, HmThreshold::None), None, 10.0));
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
                mix: HmMix::WholeBatch,
                coins,
                from_high_value: 0,
                drawn: 0,
                indices: Vec::new(),
            };
            for _ in 0..200 {
                source.fill(rng, &mut batch);
            }
            source.from_high_value / 4
        };
        assert_eq!(draw(10, 1.0, &mut rng, &mut coins), 0, "|HM| = h_t: never sampled");
        let from_hm = draw(9, 0.4, &mut rng, &mut coins);
        assert!((50..110).contains(&from_hm), "about 40% of 200 batches, got {from_hm}");
    }

    /// D-18's alternative: a full HM loses its lowest-return episodes, not its oldest
    /// transitions. Episodes of 4 transitions, capacity 10: returns 5, 1, 9 hold 12, so the
    /// return-1 episode goes; then an 8 makes 12 again and the 5 goes.
    #[test]
    fn lowest_return_eviction_drops_whole_episodes_lowest_first() {
        let episode = || {
            let mut t = Trajectory::new(1, 1);
            for _ in 0..4 {
                t.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            }
            t
        };
        let mut kept = Vec::new();
        for r in [5.0, 1.0, 9.0] {
            kept.push((r, episode()));
            keep_highest_returns(&mut kept, 10);
        }
        assert_eq!(kept.iter().map(|e| e.0).collect::<Vec<_>>(), [5.0, 9.0]);
        kept.push((8.0, episode()));
        keep_highest_returns(&mut kept, 10);
        assert_eq!(kept.iter().map(|e| e.0).collect::<Vec<_>>(), [9.0, 8.0], "admission order kept");
        let mut tie = vec![(3.0, episode()), (3.0, episode()), (3.0, episode())];
        keep_highest_returns(&mut tie, 10);
        assert_eq!(tie.len(), 2, "the oldest of equals goes first");
    }

    /// D-19's alternative: every batch holds round(q·B) HM samples, first, and M fills the rest;
    /// while HM is too small it is all M. (HM's rewards are 1, M's 0.)
    #[test]
    fn a_fraction_mix_puts_q_b_hm_samples_in_every_batch() {
        let (mut shared, mut hm) = (ReplayMemory::new(1, 1, 100), ReplayMemory::new(1, 1, 100));
        for _ in 0..10 {
            shared.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            hm.push(&[1.0], &[0.0], 1.0, &[0.0], false);
        }
        let (mut coins, mut rng) = (stream(0, "coins"), stream(0, "sample"));
        let mut batch = Batch::new(1, 1, 10);
        let mut source = PoolBatches {
            shared: &shared,
            high_value: Some(&hm),
            min_size: 5,
            prob: 0.3,
            mix: HmMix::Fraction,
            coins: &mut coins,
            from_high_value: 0,
            drawn: 0,
            indices: Vec::new(),
        };
        for _ in 0..5 {
            source.fill(&mut rng, &mut batch);
            assert_eq!(batch.rewards, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
        assert_eq!((source.from_high_value, source.drawn), (15, 50));
        source.min_size = 10;
        source.fill(&mut rng, &mut batch);
        assert!(batch.rewards.iter().all(|&r| r == 0.0), "|HM| = h_t: all from M");
    }
}
