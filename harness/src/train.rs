//! One method on one task: its configuration (preset, an experiment's overrides, a profile's
//! scale) and its agents, built for [`crate::session::Session`], which runs it.
//!
//! Seeding (spec/ALGORITHMS.md §1.7): the training env's start states come from stream
//! `env/reset` of the run seed, the agent's streams from `<method>/…`, the evaluation env's
//! from `eval/reset` of seed + 100. So the same seed gives every method the same training
//! start states, and evaluations never share a start state with training.

use std::str::FromStr;

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Learner, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::evaluation::{EvalConfig, EvalPoint};
use algorithms::methods::c2hrl::{C2hrlConfig, IterationRecord, PoolAgent};
use algorithms::methods::cerl::CerlConfig;
use algorithms::methods::{MethodError, MethodName, Never, Observer};
use algorithms::named::Named as _;
use algorithms::seeding::stream;

use crate::overrides::{MethodOverrides, overlay};
use crate::tasks::{TaskError, TaskId};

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

/// Trains one method on one task, uninterrupted, and returns its learning curve (and
/// C2HRL's iteration log).
pub fn train(spec: &TrainSpec, observer: &mut dyn Observer) -> Result<TrainResult, TrainError> {
    use crate::session::Session;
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
