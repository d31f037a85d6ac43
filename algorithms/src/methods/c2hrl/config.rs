//! C2HRL's configuration (`c2hrl.*` keys, ALGORITHM.md §7.2 and §12) and its two
//! ablations as switches on it (§7.12).

use serde::{Deserialize, Serialize};

use super::ucb::{SelectionParams, UcbValue};

/// Which fitness θ an episode must reach to enter HM (`c2hrl.hm.threshold`, D-16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HmThreshold {
    /// The lowest current fitness F_i of the pool (the storing agent's included).
    MinFitness,
    /// The highest.
    MaxFitness,
    /// None: every episode is admitted (the EA's margin rule still applies).
    None,
}

/// Which transitions leave a full HM (`c2hrl.hm.eviction`, D-18).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HmEviction {
    /// The oldest transitions (a FIFO ring of transitions, like M).
    Fifo,
    /// Whole episodes, the lowest return first (the oldest among equals), until the
    /// admitted episode fits.
    LowestReturn,
}

/// How a minibatch uses HM (`c2hrl.hm.mix`, D-19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HmMix {
    /// The whole minibatch from HM with probability q, else from M: one coin per batch.
    WholeBatch,
    /// round(q·B) samples from HM and the rest from M, in every batch.
    Fraction,
}

/// F_i before an agent's first iteration (`c2hrl.init_fitness`, D-6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitFitness {
    /// The untrained agent's evaluation at step 0.
    EvalUntrained,
    /// 0.
    Zero,
    /// Undefined: the first growth of every agent is 0.
    Undefined,
}

/// When the running RL agent learns (`c2hrl.learn_schedule`, D-4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LearnSchedule {
    /// On its own standalone schedule (TD3 paper2018 and SAC spinup2018: after each episode,
    /// one update per step of it).
    Native,
    /// Alg. 1 literally: explore the whole iteration, then learn; the same number of updates
    /// as the native schedule would have made, all at the iteration's end.
    EndOfIteration,
}

/// Where an iteration ends (`c2hrl.iteration_boundary`, D-3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IterationBoundary {
    /// After the episode running at the budget (an iteration may overshoot by < 1,000 steps).
    CompleteEpisodes,
    /// At exactly the budget: an RL agent's running episode is cut there (its transitions
    /// stay in M; a cut episode is not offered to HM, has no return, and the agent's next
    /// iteration starts a new one). The EA's fitness episodes still run to their end: a cut
    /// one would have no fitness.
    Truncate,
}

/// A member of C2HRL's pool (`c2hrl.agents`, D-35).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoolMember {
    Td3,
    Sac,
    Ea,
}

impl PoolMember {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Td3 => "td3",
            Self::Sac => "sac",
            Self::Ea => "ea",
        }
    }
}

/// What the fitness f of an iteration is (`c2hrl.fitness_source`, D-5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitnessSource {
    /// The mean return of the FITNESS evaluation after the iteration (deterministic episodes).
    Eval,
    /// The mean return of the iteration's own (exploring) episodes.
    TrainMean,
    /// Their best.
    TrainMax,
}

/// Whose score a point of C2HRL's learning curve is (`c2hrl.eval_policy`, D-24).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReportedPolicy {
    /// The best of the agents' latest evaluations: a pool returns its best member.
    BestAgent,
    /// The latest evaluation of the agent that ran the latest iteration (the chosen one after
    /// the forced phase); the best untrained agent at step 0.
    ChosenAgent,
    /// The one measurement rule (needs `eval.budget = hard`): the agent the pool would deploy,
    /// the one with the best latest FITNESS, as it was when that FITNESS was measured, is
    /// evaluated afresh with `eval.episodes` episodes at step 0, every `eval.freq_steps` and at
    /// the budget; FITNESS runs on start states of its own, so that choosing the agent and
    /// reporting its score share no noise. The paper's reading stays in the iteration log.
    Deployed,
}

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
    /// θ, the fitness an episode must reach (D-16).
    pub threshold: HmThreshold,
    /// How minibatches use HM (D-19).
    pub mix: HmMix,
    /// What leaves a full HM (D-18).
    pub eviction: HmEviction,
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
            threshold: HmThreshold::MinFitness,
            mix: HmMix::WholeBatch,
            eviction: HmEviction::Fifo,
        }
    }
}

/// C2HRL's hyper-parameters (`c2hrl.*`, `ucb.*`, `hm.*`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct C2hrlConfig {
    /// The pool, in order (D-35: TD3, SAC, EA); each agent at most once. The order decides
    /// the forced generation's order and ties.
    pub agents: Vec<PoolMember>,
    /// Iteration length T in environment steps. 10,000.
    pub iteration_steps: usize,
    /// Total budget T_m (also the t_i/T_m denominator, D-9, unless `growth_horizon_steps`
    /// is set). 1,000,000.
    pub total_steps: usize,
    /// The T_m of Eq. 8's t_i/T_m when it is not the run's budget: the paper's 1M for a run
    /// stopped earlier, so that it is the first steps of the paper's run and extends to it.
    /// 0 (the default): `total_steps`, and the run's selection depends on its budget. (A
    /// cell's configuration omits it when 0: `ResolvedCell::to_json`.)
    #[serde(default)]
    pub growth_horizon_steps: usize,
    /// G: generations while g < G are forced. 2.
    pub fair_generations: usize,
    /// Where g starts (D-14: 1, so G = 2 means one forced generation).
    pub generation_counter_start: usize,
    /// Capacity of the shared memory M. 1e6.
    pub shared_capacity: usize,
    /// Episodes of each FITNESS evaluation (D-5). 5.
    pub fitness_eval_episodes: usize,
    /// What an iteration's fitness f is (D-5); the learning curve is always the evaluation.
    pub fitness_source: FitnessSource,
    /// F_i before the first iteration (D-6).
    pub init_fitness: InitFitness,
    /// When the running RL agent learns (D-4).
    pub learn_schedule: LearnSchedule,
    /// Whether the RL agents that did not run an iteration learn too, from M and HM, as many
    /// updates as the running agent collected steps (D-1's alternative).
    pub learn_non_chosen: bool,
    /// Where an iteration ends (D-3).
    pub iteration_boundary: IterationBoundary,
    /// Whose score the curve reports (`c2hrl.eval_policy`, D-24; ALGORITHM.md §12 gives the
    /// spec's older spelling). It lives here because only C2HRL's cells have it.
    pub eval_policy: ReportedPolicy,
    pub selection: SelectionParams,
    pub hm: HmConfig,
}

impl Default for C2hrlConfig {
    fn default() -> Self {
        Self {
            agents: vec![PoolMember::Td3, PoolMember::Sac, PoolMember::Ea],
            iteration_steps: 10_000,
            total_steps: 1_000_000,
            growth_horizon_steps: 0,
            fair_generations: 2,
            generation_counter_start: 1,
            shared_capacity: 1_000_000,
            fitness_eval_episodes: 5,
            fitness_source: FitnessSource::Eval,
            learn_schedule: LearnSchedule::Native,
            learn_non_chosen: false,
            iteration_boundary: IterationBoundary::CompleteEpisodes,
            init_fitness: InitFitness::EvalUntrained,
            eval_policy: ReportedPolicy::BestAgent,
            selection: SelectionParams::default(),
            hm: HmConfig::default(),
        }
    }
}

impl C2hrlConfig {
    /// T_m of Eq. 8 (D-9): `growth_horizon_steps`, or the budget where that is 0.
    #[must_use]
    pub fn growth_horizon(&self) -> usize {
        if self.growth_horizon_steps == 0 { self.total_steps } else { self.growth_horizon_steps }
    }

    /// Whether the run is measured and stopped by the one rule (`eval_policy = deployed`,
    /// with `eval.budget = hard`) rather than reporting its FITNESS as its curve.
    #[must_use]
    pub fn measured(&self) -> bool {
        self.eval_policy == ReportedPolicy::Deployed
    }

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

impl HmConfig {
    /// Every number in its range (keys relative to `c2hrl.hm`).
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{MAX_MEMORY, MAX_STEPS, count, finite, unit};
        count("capacity", self.capacity, 1, MAX_MEMORY)?;
        count("min_size", self.min_size, 0, MAX_STEPS)?;
        unit("sample_prob_td3", self.sample_prob_td3)?;
        unit("sample_prob_sac", self.sample_prob_sac)?;
        finite("ea_margin", self.ea_margin)
    }
}

impl C2hrlConfig {
    /// Every number in its range, its memories and selection included (keys relative to
    /// `c2hrl`); the pool's agents check themselves.
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{MAX_COUNT, MAX_MEMORY, MAX_STEPS, count};
        count("iteration_steps", self.iteration_steps, 1, MAX_STEPS)?;
        count("total_steps", self.total_steps, 1, MAX_STEPS)?;
        count("growth_horizon_steps", self.growth_horizon_steps, 0, MAX_STEPS)?;
        count("fair_generations", self.fair_generations, 1, MAX_COUNT)?;
        count("generation_counter_start", self.generation_counter_start, 0, MAX_STEPS)?;
        count("shared_capacity", self.shared_capacity, 1, MAX_MEMORY)?;
        count("fitness_eval_episodes", self.fitness_eval_episodes, 1, MAX_COUNT)?;
        self.selection.check().map_err(|e| e.within("selection"))?;
        self.hm.check().map_err(|e| e.within("hm"))
    }
}
