//! A method's whole run state ([`MethodState`]), and the one place where a fresh one is built
//! from a resolved cell: every agent of every method, with its random streams.
//!
//! Seeding (ALGORITHM.md §1.7): the training env's start states come from stream
//! `env/reset` of the run seed and the agents' streams from names under the method's
//! (`td3/…`, `cerl/learner<k>/…`, `c2hrl/<pool position>/…`), so the same seed gives every
//! method the same training start states. The evaluation env's stream is `eval/reset` of
//! seed + 100 ([`algorithms::evaluation::Evaluator`]), never shared with training.

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Learner, Sac, SacConfig, Td3, Td3Config};
use algorithms::env::{ActionBounds, Env};
use algorithms::evaluation::BudgetRule;
use algorithms::evaluation::{EvalPoint, Evaluator};
use algorithms::methods::c2hrl::{C2hrl, C2hrlResult, IterationRecord, PoolAgent, PoolMember};
use algorithms::methods::cerl::{Cerl, CerlResult, CerlStreams, GenerationRecord};
use algorithms::methods::diagnostics::Diagnostics;
use algorithms::methods::{
    Advance, Deployable, Evolution, ExtendError, Measured, MethodError, Observer, Pause, Resumable,
    Standalone,
};
use algorithms::named::Named as _;
use algorithms::policy::DeterministicPolicy;
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

use crate::experiment::{MethodConfig, ResolvedCell};

/// What a training run produced: the learning curve, and the method's own log (C2HRL's
/// iterations, CERL's generations; empty for the others).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainResult {
    pub curve: Vec<EvalPoint>,
    pub iterations: Vec<IterationRecord>,
    pub generations: Vec<GenerationRecord>,
    /// The final policies, as [`MethodState::final_policies`] gives them.
    pub policies: Vec<FinalPolicy>,
    /// The run's training diagnostics.
    pub diagnostics: Diagnostics,
}

impl From<Vec<EvalPoint>> for TrainResult {
    fn from(curve: Vec<EvalPoint>) -> Self {
        Self {
            curve,
            iterations: Vec::new(),
            generations: Vec::new(),
            policies: Vec::new(),
            diagnostics: Diagnostics::default(),
        }
    }
}

impl From<CerlResult> for TrainResult {
    fn from(result: CerlResult) -> Self {
        Self { generations: result.generations, ..result.curve.into() }
    }
}

impl From<C2hrlResult> for TrainResult {
    fn from(result: C2hrlResult) -> Self {
        Self { iterations: result.iterations, ..result.curve.into() }
    }
}

/// A policy a finished cell saves.
#[derive(Debug, Clone, PartialEq)]
pub struct FinalPolicy {
    pub policy: DeterministicPolicy,
    /// Its index in C2HRL's pool (`None` for the other methods).
    pub pool_index: Option<usize>,
    /// Whether it is the policy whose evaluation the curve reports last (spec §8: TD3's
    /// actor, SAC's mean, the EA's or CERL's champion, C2HRL's best pool agent, D-24).
    pub reported: bool,
}

/// A method's whole run state, by method: what a checkpoint holds besides the environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum MethodState {
    Td3(Box<Measured<Standalone<Td3>>>),
    Sac(Box<Measured<Standalone<Sac>>>),
    Ea(Box<Evolution>),
    /// Measured by the one rule under `eval.budget = hard`, by itself otherwise.
    Cerl(Box<Measured<Cerl>>),
    /// Measured by the one rule under `c2hrl.eval_policy = deployed` (which needs
    /// `eval.budget = hard`), by itself otherwise.
    C2hrl(Box<Measured<C2hrl>>),
}

/// The dimensions of a task as agents are built for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Dims {
    pub obs: usize,
    pub bounds: ActionBounds,
}

impl Dims {
    /// `env`'s observation size and action bounds.
    #[must_use]
    pub fn of(env: &dyn Env) -> Self {
        Self { obs: env.observation_dim(), bounds: env.action_bounds().clone() }
    }

    fn act(&self) -> usize {
        self.bounds.low.len()
    }
}

/// TD3 with `config`, its streams named `name/…`.
pub(crate) fn td3(config: &Td3Config, dims: &Dims, seed: u64, name: &str) -> Td3 {
    Td3::new(config.clone(), dims.obs, dims.bounds.clone(), AgentStreams::new(seed, name))
}

/// SAC with `config`, its streams named `name/…`.
pub(crate) fn sac(config: &SacConfig, dims: &Dims, seed: u64, name: &str) -> Sac {
    Sac::new(config.clone(), dims.obs, dims.bounds.clone(), AgentStreams::new(seed, name))
}

/// The EA with `config`, its streams `name/init` and `name/operators`.
pub(crate) fn ea(config: &EaConfig, dims: &Dims, seed: u64, name: &str) -> Ea {
    let mut init = stream(seed, &format!("{name}/init"));
    Ea::new(
        config.clone(),
        dims.obs,
        dims.bounds.clone(),
        &mut init,
        stream(seed, &format!("{name}/operators")),
    )
}

impl MethodState {
    /// The state of a fresh run of `cell` on a task of `dims`.
    #[must_use]
    pub fn initial(cell: &ResolvedCell, dims: &Dims) -> Self {
        let (seed, every) = (cell.seed, cell.diagnostics_every_steps);
        let reset_rng = stream(seed, "env/reset");
        // The configured capacity, whatever the budget, so that a run extends: a memory
        // allocates its observations as it fills, and one that never fills samples the same
        // transitions whatever its capacity.
        let memory = |buffer: usize| ReplayMemory::new(dims.obs, dims.act(), buffer);
        match &cell.config {
            MethodConfig::Td3(config) => {
                let run = Standalone::new(td3(config, dims, seed, "td3"), memory(config.buffer), reset_rng);
                Self::Td3(Box::new(measured_for(cell, run.with_diagnostics(every))))
            }
            MethodConfig::Sac(config) => {
                let run = Standalone::new(sac(config, dims, seed, "sac"), memory(config.buffer), reset_rng);
                Self::Sac(Box::new(measured_for(cell, run.with_diagnostics(every))))
            }
            MethodConfig::Ea(config) => {
                let ea = ea(config, dims, seed, "ea");
                let budget = (cell.total_steps, cell.eval.budget);
                Self::Ea(Box::new(Evolution::new(ea, reset_rng, budget, cell.eval.freq_steps)))
            }
            MethodConfig::Cerl { cerl, learners, population } => {
                let learners = learners
                    .iter()
                    .enumerate()
                    .map(|(k, config)| td3(config, dims, seed, &format!("cerl/learner{k}")))
                    .collect();
                let population = ea(population, dims, seed, "cerl/population");
                let streams = CerlStreams {
                    reset: reset_rng,
                    noise: stream(seed, "cerl/noise"),
                    allocation: stream(seed, "cerl/allocation"),
                };
                let dims = (dims.obs, dims.act());
                let eval = (cell.eval.freq_steps, cell.eval.budget);
                let run = Cerl::new(cerl, learners, population, dims, streams, eval).with_diagnostics(every);
                Self::Cerl(Box::new(match cell.eval.budget {
                    BudgetRule::Hard => measured_for(cell, run),
                    BudgetRule::FinishUnit => Measured::by_itself(run),
                }))
            }
            MethodConfig::C2hrl { c2hrl, td3: td3_config, sac: sac_config, ea: ea_config } => {
                // The pool (D-35), streams named after each agent's position in it.
                let agents = c2hrl
                    .agents
                    .iter()
                    .enumerate()
                    .map(|(i, member)| {
                        let name = format!("c2hrl/{i}/{}", member.name());
                        match member {
                            PoolMember::Td3 => PoolAgent::Learner {
                                learner: td3(td3_config, dims, seed, &name).into(),
                                hm_prob: c2hrl.hm.sample_prob_td3,
                            },
                            PoolMember::Sac => PoolAgent::Learner {
                                learner: sac(sac_config, dims, seed, &name).into(),
                                hm_prob: c2hrl.hm.sample_prob_sac,
                            },
                            PoolMember::Ea => PoolAgent::Ea(Box::new(ea(ea_config, dims, seed, &name))),
                        }
                    })
                    .collect();
                let coins = stream(seed, "c2hrl/hm-coins");
                let run = C2hrl::new(c2hrl, agents, (dims.obs, dims.act()), reset_rng, coins)
                    .with_diagnostics(every);
                Self::C2hrl(Box::new(if c2hrl.measured() {
                    measured_for(cell, run)
                } else {
                    Measured::by_itself(run)
                }))
            }
        }
    }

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
            Self::Td3(run) => encode(&run.run.learner),
            Self::Sac(run) => encode(&run.run.learner),
            Self::Ea(run) => encode(&run.ea),
            Self::Cerl(run) => encode(&(&run.run.learners, &run.run.population)),
            Self::C2hrl(run) => encode(&run.run.agents()),
        };
        crate::files::sha256_hex(&bytes)
    }

    /// Runs on until the budget is spent or `pause` says stop; a finished run's result holds
    /// its final policies.
    pub fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<TrainResult>, MethodError> {
        let advanced = match self {
            Self::Td3(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Sac(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Ea(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::Cerl(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
            Self::C2hrl(run) => advance_into(run.as_mut(), env, evaluator, observer, pause),
        }?;
        Ok(match advanced {
            Advance::Done(result) => Advance::Done(TrainResult {
                policies: self.final_policies(),
                diagnostics: self.closed_diagnostics(),
                ..result
            }),
            Advance::Paused => Advance::Paused,
        })
    }

    /// The diagnostics of a finished run, its learners' last windows closed (on copies: a
    /// run stopped at its budget stays as an extension continues from it).
    fn closed_diagnostics(&self) -> Diagnostics {
        match self {
            Self::Td3(run) => run.run.closed_diagnostics(),
            Self::Sac(run) => run.run.closed_diagnostics(),
            Self::Ea(run) => run.diagnostics.clone(),
            Self::Cerl(run) => run.run.closed_diagnostics(),
            Self::C2hrl(run) => run.run.closed_diagnostics(),
        }
    }

    /// Raises the budget of a run stopped at its budget, so that advancing it goes on to
    /// `total_steps`: the cell's extension (its schedule must not depend on the budget, which
    /// resolution checks: [`crate::experiment::ResolvedCell::extends`]).
    ///
    /// # Errors
    /// If the method cannot be extended (the EA, or a method measuring itself).
    pub fn extend_to(&mut self, total_steps: usize) -> Result<(), ExtendError> {
        match self {
            Self::Td3(run) => run.extend_to(total_steps),
            Self::Sac(run) => run.extend_to(total_steps),
            Self::Ea(_) => Err(ExtendError::EaLastEpisode),
            Self::Cerl(run) => run.extend_to(total_steps),
            Self::C2hrl(run) => run.extend_to(total_steps),
        }
    }

    /// The policies to save: the one evaluated for the curve (spec §8), and for C2HRL every
    /// pool member as well, the reported one (D-24) marked.
    #[must_use]
    pub fn final_policies(&self) -> Vec<FinalPolicy> {
        let one = |policy| vec![FinalPolicy { policy, pool_index: None, reported: true }];
        match self {
            Self::Td3(run) => one(run.run.learner.deterministic_policy()),
            Self::Sac(run) => one(run.run.learner.deterministic_policy()),
            Self::Ea(run) => one(run.ea.deterministic_policy()),
            Self::Cerl(run) => one(run.run.population.deterministic_policy()),
            Self::C2hrl(run) => {
                let reported = run.run.reported_agent();
                let measured = run.budget().is_some();
                run.run
                    .agents()
                    .iter()
                    .enumerate()
                    .map(|(i, agent)| FinalPolicy {
                        // Measured, the reported agent is saved as it was deployed.
                        policy: if measured && reported == Some(i) {
                            run.run.deployed_policy()
                        } else {
                            agent.deterministic_policy()
                        },
                        pool_index: Some(i),
                        reported: reported == Some(i),
                    })
                    .collect()
            }
        }
    }
}

/// The learner a throughput benchmark times for `cell`: TD3 or SAC as configured, CERL's
/// first learner; `None` for the EA and C2HRL, which are not one gradient learner.
#[must_use]
pub fn benchmark_learner(cell: &ResolvedCell, dims: &Dims) -> Option<(Box<dyn Learner + Send>, String)> {
    match &cell.config {
        MethodConfig::Td3(config) => {
            Some((Box::new(td3(config, dims, cell.seed, "td3")), config.preset.name().to_owned()))
        }
        MethodConfig::Sac(config) => {
            Some((Box::new(sac(config, dims, cell.seed, "sac")), config.preset.name().to_owned()))
        }
        MethodConfig::Cerl { learners, .. } => learners.first().map(|config| {
            let learner: Box<dyn Learner + Send> = Box::new(td3(config, dims, cell.seed, "cerl/learner0"));
            (learner, format!("cerl learner (γ {})", config.gamma))
        }),
        MethodConfig::Ea(_) | MethodConfig::C2hrl { .. } => None,
    }
}

/// `run` measured by the one rule for `cell`: every `eval.freq_steps`, stopped at its budget.
fn measured_for<R: Deployable>(cell: &ResolvedCell, run: R) -> Measured<R> {
    Measured::new(run, cell.total_steps, cell.eval.freq_steps)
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

/// bincode of a value whose types are plain data (agents, states).
fn encode<T: serde::Serialize + ?Sized>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, bincode::config::standard()).expect("plain data always encodes")
}
