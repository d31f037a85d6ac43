//! C2HRL (Zheng et al., AAMAS 2020), ALGORITHM.md §7, and its ablations.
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

mod config;
mod high_value_memory;
mod pool;
mod selection;
pub mod ucb;

pub use config::{
    C2hrlConfig, FitnessSource, HmConfig, HmEviction, HmMix, HmThreshold, InitFitness, IterationBoundary,
    LearnSchedule, PoolMember, ReportedPolicy, Variant,
};
pub use high_value_memory::{admits, hm_threshold};
pub use pool::{PoolAgent, RlAgent};
pub use selection::{Competitors, IterationOutcome, IterationRecord, Selection};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::methods::diagnostics::Diagnostics;
use crate::methods::{Advance, Deployable, MethodError, Observer, Pause, Resumable};
use crate::policy::DeterministicPolicy;
use pool::{Pool, PoolState};

/// What a C2HRL run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct C2hrlResult {
    pub curve: Vec<EvalPoint>,
    pub iterations: Vec<IterationRecord>,
}

/// A C2HRL run's whole state between two environment steps (what a checkpoint holds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct C2hrl {
    config: C2hrlConfig,
    pool: PoolState,
    /// `None` until the untrained agents are evaluated (§7.4).
    selection: Option<Selection>,
}

/// The stream FITNESS draws its start states from when the run is measured
/// (`eval_policy = deployed`): under the evaluation seed, apart from the curve's.
const FITNESS_STARTS: &str = "c2hrl/fitness-reset";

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
        let pool = PoolState::new(config, agents, dims, reset_rng, hm_coins);
        Self { config: config.clone(), pool, selection: None }
    }

    /// The pool's agents.
    #[must_use]
    pub fn agents(&self) -> &[PoolAgent] {
        &self.pool.agents
    }

    /// The same run, closing a window of its learners' update diagnostics every
    /// `every_steps` steps.
    #[must_use]
    pub fn with_diagnostics(mut self, every_steps: usize) -> Self {
        self.pool.diagnostics = Diagnostics::every(every_steps);
        self
    }

    /// The run's diagnostics so far.
    #[must_use]
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.pool.diagnostics
    }

    /// The pool index of the agent whose policy the latest point of the curve reports
    /// (`eval.c2hrl_policy = best_agent`, D-24); `None` before the first evaluation.
    #[must_use]
    pub fn reported_agent(&self) -> Option<usize> {
        self.selection.as_ref().map(Selection::reported_agent)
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
            for i in 0..self.pool.agents.len() {
                initial.push(pool::fitness(&self.config, &mut self.pool, evaluator, i, 0)?);
            }
            let tie_break = crate::seeding::sibling(&self.pool.coins, "c2hrl/tie-break");
            self.selection.insert(Selection::new(&self.config, initial, tie_break, observer))
        };
        let mut pool = Pool { config: &self.config, state: &mut self.pool, env, evaluator };
        let advanced = selection.advance(&self.config, &mut pool, observer, pause)?;
        if matches!(advanced, Advance::Done(_)) {
            self.pool.close_update_windows();
        }
        Ok(advanced)
    }
}

/// Measured (`eval_policy = deployed`): the agent with the best latest FITNESS, as it was
/// when measured, and the generations completed before the budget.
impl Deployable for C2hrl {
    fn deployed_policy(&self) -> DeterministicPolicy {
        let best = self.reported_agent().unwrap_or(0);
        let mut policy = self.pool.agents[best].deterministic_policy();
        if let Some(networks) = self.pool.snapshots.get(best) {
            policy.networks.clone_from(networks);
        }
        policy
    }

    fn stopped_output(&self, curve: Vec<EvalPoint>) -> C2hrlResult {
        let iterations = self.selection.as_ref().map_or_else(Vec::new, |s| s.complete_records().to_vec());
        C2hrlResult { curve, iterations }
    }

    fn closed_diagnostics(&self) -> Diagnostics {
        self.pool.closed_diagnostics()
    }
}
