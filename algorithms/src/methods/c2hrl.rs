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

use super::{MethodError, Observer, Transition};
use crate::agents::ea::Ea;
use crate::agents::{BatchSource, Learner};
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

/// A pool member.
#[derive(Debug)]
pub enum PoolAgent {
    /// TD3 or SAC, with its HM sampling probability.
    Learner {
        learner: Box<dyn Learner + Send>,
        hm_prob: f64,
    },
    Ea(Box<Ea>),
}

impl PoolAgent {
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Learner { learner, .. } => learner.name(),
            Self::Ea(_) => "ea",
        }
    }

    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), crate::agents::AgentError> {
        match self {
            Self::Learner { learner, .. } => learner.policy_action(obs, action),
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
    /// Wall-clock seconds (informational: the only field that differs between reruns).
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

/// A finished episode, kept until the HM decision (§7.11).
#[derive(Default)]
struct Episode {
    transitions: Vec<Transition>,
    total: f64,
}

/// The pool's state between iterations.
struct Pool<'a> {
    config: &'a C2hrlConfig,
    agents: Vec<PoolAgent>,
    /// θ = min_j F_j as of the current iteration's start (D-16).
    hm_threshold: f64,
    shared: ReplayMemory,
    high_value: Option<ReplayMemory>,
    total: usize,
    env: &'a mut dyn Env,
    reset_rng: &'a mut ChaCha8Rng,
    evaluator: &'a mut Evaluator,
    coins: ChaCha8Rng,
}

impl Pool<'_> {
    /// STORE_EPISODE (§7.11): every transition is already in M; maybe copy the episode to HM.
    fn store(&mut self, episode: &Episode, ea_previous_max: Option<f64>) -> usize {
        let Some(hm) = self.high_value.as_mut() else { return 0 };
        if !admits(episode.total, self.hm_threshold, ea_previous_max, self.config.hm.ea_margin) {
            return 0;
        }
        for t in &episode.transitions {
            t.push_into(hm);
        }
        episode.transitions.len()
    }

    /// Runs one episode of agent `index`; every step goes to M, and (for RL agents) training
    /// happens on the agent's native schedule, minibatches routed by [`PoolBatches`].
    fn run_episode(&mut self, index: usize, counters: &mut IterationCounters) -> Result<(), MethodError> {
        self.env.reset(self.reset_rng)?;
        let mut episode = Episode::default();
        let mut action = vec![0.0; self.env.action_dim()];
        let mut obs = self.env.observation().to_vec();
        loop {
            match &mut self.agents[index] {
                PoolAgent::Learner { learner, .. } => learner.behaviour_action(&obs, &mut action)?,
                PoolAgent::Ea(ea) => ea.act(&obs, &mut action)?,
            }
            let outcome = self.env.step(&action)?;
            let next = self.env.observation().to_vec();
            self.shared.push(&obs, &action, outcome.reward, &next, outcome.terminated);
            episode.total += outcome.reward;
            episode.transitions.push(Transition {
                obs,
                action: action.clone(),
                reward: outcome.reward,
                next_obs: next.clone(),
                terminal: outcome.terminated,
            });
            obs = next;
            self.total += 1;
            counters.steps += 1;
            let due = match &self.agents[index] {
                PoolAgent::Learner { learner, .. } => learner.schedule().iterations_due(
                    learner.env_steps() - 1,
                    outcome.done(),
                    episode.transitions.len(),
                ),
                PoolAgent::Ea(_) => 0,
            };
            if outcome.done() {
                // The HM decision comes first, then the episode-end learning (§7.6).
                let previous_max = match &self.agents[index] {
                    PoolAgent::Ea(ea) => Some(ea.previous_max()),
                    PoolAgent::Learner { .. } => None,
                };
                counters.admitted += self.store(&episode, previous_max);
                if let PoolAgent::Ea(ea) = &mut self.agents[index] {
                    ea.finish_episode(episode.total);
                }
                counters.episodes += 1;
            }
            if due > 0 {
                self.learn(index, due, counters)?;
            }
            if outcome.done() {
                return Ok(());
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
        let PoolAgent::Learner { learner, hm_prob } = &mut self.agents[index] else { return Ok(()) };
        let mut source = PoolBatches {
            shared: &self.shared,
            high_value: self.high_value.as_ref(),
            min_size: self.config.hm.min_size,
            prob: *hm_prob,
            coins: &mut self.coins,
            from_high_value: 0,
            drawn: 0,
        };
        learner.train(iterations, &mut source)?;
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

#[derive(Default)]
struct IterationCounters {
    steps: usize,
    episodes: usize,
    admitted: usize,
    batches: usize,
    batches_from_high_value: usize,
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
    /// Runs one iteration of agent `index` (complete episodes until `budget` steps, D-3) and
    /// evaluates it; `status` is the pool's state before the iteration (HM threshold, D-16).
    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        status: &[AgentStatus],
    ) -> Result<IterationOutcome, MethodError>;
}

impl Competitors for Pool<'_> {
    fn agents(&self) -> usize {
        self.agents.len()
    }

    fn name(&self, index: usize) -> &str {
        self.agents[index].name()
    }

    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        status: &[AgentStatus],
    ) -> Result<IterationOutcome, MethodError> {
        self.hm_threshold = status.iter().map(|s| s.fitness).fold(f64::INFINITY, f64::min);
        let mut counters = IterationCounters::default();
        while counters.steps < budget {
            self.run_episode(index, &mut counters)?;
        }
        let steps = self.total;
        let agent = &mut self.agents[index];
        let fitness = self.evaluator.evaluate(steps, &mut |obs, action| agent.policy_action(obs, action))?;
        Ok(IterationOutcome {
            steps: counters.steps,
            episodes: counters.episodes,
            fitness,
            shared_len: self.shared.len(),
            high_value_len: self.high_value.as_ref().map_or(0, ReplayMemory::len),
            admitted_to_high_value: counters.admitted,
            high_value_batch_fraction: if counters.batches == 0 {
                0.0
            } else {
                counters.batches_from_high_value as f64 / counters.batches as f64
            },
        })
    }
}

/// Runs C2HRL (§7.4–7.5) with `config` over the agents of `run`; reports the curve (max over
/// the agents' latest fitness, D-24) and one record per iteration to `observer`.
pub fn run_c2hrl(
    config: &C2hrlConfig,
    run: C2hrlRun<'_>,
    observer: &mut dyn Observer,
) -> Result<C2hrlResult, MethodError> {
    let C2hrlRun { mut agents, env, reset_rng, evaluator, hm_coins } = run;
    let (obs_dim, action_dim) = (env.observation_dim(), env.action_dim());
    // §7.4: every agent's untrained representative is evaluated once (D-6); not counted.
    let mut initial = Vec::new();
    for agent in &mut agents {
        initial.push(evaluator.evaluate(0, &mut |obs, action| agent.policy_action(obs, action))?);
    }
    let mut pool = Pool {
        config,
        hm_threshold: f64::NEG_INFINITY,
        agents,
        shared: ReplayMemory::new(
            obs_dim,
            action_dim,
            config.shared_capacity.min(config.total_steps + 1_000).max(1),
        ),
        high_value: config
            .hm
            .enabled
            .then(|| ReplayMemory::new(obs_dim, action_dim, config.hm.capacity.max(1))),
        total: 0,
        env,
        reset_rng,
        evaluator,
        coins: hm_coins,
    };
    compete(config, &mut pool, initial, observer)
}

/// The main loop of §7.5: a forced generation, then one iteration per generation of the
/// agent SELECT chose, until T_m steps are spent.
pub fn compete(
    config: &C2hrlConfig,
    competitors: &mut dyn Competitors,
    initial: Vec<EvalPoint>,
    observer: &mut dyn Observer,
) -> Result<C2hrlResult, MethodError> {
    let mut status: Vec<AgentStatus> = initial.iter().map(|p| AgentStatus::new(p.mean_return)).collect();
    let mut latest = initial;
    let mut curve = vec![best_point(&latest, 0)];
    observer.evaluation(&curve[0]);
    let mut records: Vec<IterationRecord> = Vec::new();
    let mut total = 0;
    let mut generation = config.generation_counter_start;
    let mut chosen: Option<usize> = None;
    while total < config.total_steps {
        let first_record = records.len();
        for index in 0..competitors.agents() {
            let forced = generation < config.fair_generations;
            if total >= config.total_steps || (!forced && chosen != Some(index)) {
                continue;
            }
            let started = Instant::now();
            let budget = config.iteration_steps.min(config.total_steps - total);
            let outcome = competitors.iteration(index, budget, &status)?;
            total += outcome.steps;
            status[index].env_steps += outcome.steps;
            status[index].visits += outcome.episodes;
            let terms = update_status(
                &mut status[index],
                outcome.fitness.mean_return,
                config.total_steps,
                &config.selection,
            );
            let s = status[index];
            records.push(IterationRecord {
                generation,
                agent: index,
                agent_name: competitors.name(index).to_owned(),
                forced,
                steps: outcome.steps,
                episodes: outcome.episodes,
                total_steps: total,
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
            });
            latest[index] = outcome.fitness;
            let point = best_point(&latest, total);
            observer.evaluation(&point);
            curve.push(point);
        }
        // SELECT after every generation (§7.10); its scores go into the generation's records.
        let (scores, next) = select(&status, &config.selection);
        for record in &mut records[first_record..] {
            record.scores.clone_from(&scores);
            record.chosen = next;
            observer.iteration(record);
        }
        chosen = Some(next);
        generation += 1;
    }
    Ok(C2hrlResult { curve, iterations: records })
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
