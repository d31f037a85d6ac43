//! Resolution: a cell of an experiment becomes a [`ResolvedCell`], every hyper-parameter of
//! every agent it runs after preset → the experiment's overrides → the profile's scale. It is
//! the one value a run is built from, and the one that is stored in `meta.json` and hashed:
//! two cells with equal resolved configurations compute the same numbers.
//!
//! Seeding (ALGORITHM.md §1.7) is not part of it: every stream derives from the seed
//! by name, when the run room builds the agents.

use std::str::FromStr;

use algorithms::agents::ea::EaConfig;
use algorithms::agents::{SacConfig, SacPreset, Td3Config, Td3Preset};
use algorithms::check::{self, ParamError};
use algorithms::evaluation::{BudgetRule, EvalConfig};
use algorithms::methods::c2hrl::{C2hrlConfig, Variant};
use algorithms::methods::cerl::{CerlConfig, EaConstants};
use algorithms::methods::{ExtendError, MethodName};
use algorithms::named::UnknownName;
use serde::{Deserialize, Serialize};

use super::env_options::{EnvOptions, TaskOptionError};
use super::overrides::{MethodOverrides, OverrideError, overlay};
use super::variants::VariantName;
use crate::world::tasks::TaskId;

/// The version of what a configuration computes. Bump it with every change meant to move the
/// numbers (a bug fix, a spec decision, a new default), together with the regression golden
/// file, which records it: the regression check refuses a golden file of another version,
/// and rewriting the golden file with moved numbers under the version it already has is
/// refused, so neither can move without the other. It is part of every cell's configuration
/// (and so of its hash), so results of another version are stale.
///
/// 1: the first release. 2: the networks' matrix products on faer's kernels instead of
/// matrixmultiply's, 1.5× faster learners; the same maths, other roundings (returns moved in
/// their eighth significant digit in the golden file's first steps).
pub const RESULTS_VERSION: u32 = 2;

/// One cell with every hyper-parameter it runs with: what a run is built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolvedCell {
    /// [`RESULTS_VERSION`] when it was resolved.
    pub results_version: u32,
    pub task: TaskId,
    pub method: MethodName,
    /// The variant's name where it is not the method's own (absent for a plain method, so
    /// that its configuration and hash are what they were before variants existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    pub seed: u64,
    /// The task's options where they are not Gymnasium v4's defaults (`env.<task>.*`).
    #[serde(default, skip_serializing_if = "EnvOptions::is_default")]
    pub env: EnvOptions,
    /// Environment-step budget.
    pub total_steps: usize,
    /// The evaluation protocol of the learning curve (spec §8).
    pub eval: EvalConfig,
    /// Environment steps per window of the training diagnostics' update statistics
    /// (`diagnostics.every_steps`, scaled by the profile; 0 = none).
    pub diagnostics_every_steps: usize,
    /// Whether the policy of every evaluation is saved (`policies.every_evaluation`).
    pub policies_every_evaluation: bool,
    /// Whether the final policies are saved (`policies.final`; recorded only when off, so
    /// that the configurations of cells that save them are unchanged).
    #[serde(default = "saves", skip_serializing_if = "is_true")]
    pub policies_final: bool,
    /// The agents' and the method's configurations.
    pub config: MethodConfig,
}

/// Every configuration a method runs with, by method.
// One value per cell, built once and never in a hot loop: boxing the large variants would
// only add noise to every match.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MethodConfig {
    Td3(Td3Config),
    Sac(SacConfig),
    Ea(EaConfig),
    /// CERL (§6): its own configuration, one TD3 learner per discount, and its population.
    Cerl {
        cerl: CerlConfig,
        learners: Vec<Td3Config>,
        population: EaConfig,
    },
    /// C2HRL or an ablation (§7): its own configuration and its pool's three agents (D-35).
    C2hrl {
        c2hrl: C2hrlConfig,
        td3: Td3Config,
        sac: SacConfig,
        ea: EaConfig,
    },
}

impl ResolvedCell {
    /// Every number of the cell in its range, named by the key an experiment file uses:
    /// each configuration checks its own fields (`check()` beside them), here only put under
    /// their sections. CERL's learners are built by the code, not the file, and say so.
    ///
    /// # Errors
    /// The first value out of range, with its key, value and allowed range.
    pub fn check(&self) -> Result<(), ParamError> {
        check::count("total_steps", self.total_steps, 1, check::MAX_STEPS)?;
        self.eval.check().map_err(|e| e.within("eval"))?;
        match &self.config {
            MethodConfig::Td3(td3) => td3.check().map_err(|e| e.within("td3")),
            MethodConfig::Sac(sac) => sac.check().map_err(|e| e.within("sac")),
            MethodConfig::Ea(ea) => ea.check().map_err(|e| e.within("ea")),
            MethodConfig::Cerl { cerl, learners, population } => {
                cerl.check().map_err(|e| e.within("cerl"))?;
                for (k, learner) in learners.iter().enumerate() {
                    learner.check().map_err(|e| ParamError {
                        key: format!("cerl.{} (of CERL's learner {k}, set by the code)", e.key),
                        ..e
                    })?;
                }
                population.check().map_err(|e| e.within("cerl.population"))
            }
            // An agent's section is blamed before the pool that contains it.
            MethodConfig::C2hrl { c2hrl, td3, sac, ea } => {
                td3.check().map_err(|e| e.within("td3"))?;
                sac.check().map_err(|e| e.within("sac"))?;
                ea.check().map_err(|e| e.within("ea"))?;
                c2hrl.check().map_err(|e| e.within("c2hrl"))
            }
        }
    }

    /// The cell this resolves: task, method and seed.
    #[must_use]
    pub fn cell(&self) -> super::Cell {
        let variant = self.variant.as_deref().map_or_else(
            || VariantName::of_method(self.method),
            |name| name.parse().unwrap_or_else(|_| VariantName::of_method(self.method)),
        );
        super::Cell { task: self.task, method: self.method, variant, seed: self.seed }
    }

    /// Episodes per evaluation: the curve's, except that C2HRL's curve is its FITNESS
    /// evaluations (§7.8, D-24), with `c2hrl.fitness_eval_episodes` episodes, unless it is
    /// measured by the one rule (`c2hrl.eval_policy = deployed`).
    #[must_use]
    pub fn eval_episodes(&self) -> usize {
        match &self.config {
            MethodConfig::C2hrl { c2hrl, .. } if !c2hrl.measured() => c2hrl.fitness_eval_episodes,
            _ => self.eval.episodes,
        }
    }

    /// Whether a complete run of this cell can be continued to a larger budget and then be
    /// exactly the longer run: nothing in its schedule depends on `total_steps` except where
    /// it stops. `Err` says why not.
    ///
    /// # Errors
    /// For the EA (its last episode ends at its budget), a CERL or C2HRL run that finishes its
    /// unit past the budget (`eval.budget = finish_unit`), and C2HRL whose Eq. 8 divides by
    /// the budget (`c2hrl.growth_horizon_steps` unset).
    pub fn extends(&self) -> Result<(), ExtendError> {
        match &self.config {
            MethodConfig::Ea(_) => Err(ExtendError::EaLastEpisode),
            MethodConfig::Cerl { .. } if self.eval.budget == BudgetRule::Hard => Ok(()),
            MethodConfig::Cerl { .. } => Err(ExtendError::FinishesItsUnit {
                method: "CERL",
                unit: "generation",
                unless: "eval.budget = hard",
            }),
            MethodConfig::C2hrl { c2hrl, .. } if !c2hrl.measured() => Err(ExtendError::FinishesItsUnit {
                method: "C2HRL",
                unit: "iteration",
                unless: "c2hrl.eval_policy = deployed",
            }),
            MethodConfig::C2hrl { c2hrl, .. } if c2hrl.growth_horizon_steps == 0 => {
                Err(ExtendError::GrowthDividesByBudget)
            }
            MethodConfig::Td3(_) | MethodConfig::Sac(_) | MethodConfig::C2hrl { .. } => Ok(()),
        }
    }
}

/// A configuration that cannot be built, with the key at fault in the message.
#[derive(Debug, thiserror::Error)]
pub enum ResolveError {
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// `td3.preset` or `sac.preset` names no preset.
    #[error(transparent)]
    Preset(#[from] UnknownName),
    /// A task option (`env.<task>.*`) that the task does not have or cannot take.
    #[error("`{key}`: {source}")]
    TaskOption { key: String, source: TaskOptionError },
    #[error(
        "`c2hrl.agents` is {agents:?}; the pool lists each of td3, sac and ea at most once, and at least one"
    )]
    PoolMembers { agents: Vec<&'static str> },
}

fn saves() -> bool {
    true
}

// serde's `skip_serializing_if` passes a reference.
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_true(value: &bool) -> bool {
    *value
}

/// What a cell is resolved from: the experiment's cell-independent settings.
#[derive(Debug, Clone, Copy)]
pub struct Settings<'a> {
    pub total_steps: usize,
    pub eval: &'a EvalConfig,
    /// C2HRL's iteration length T, already scaled.
    pub iteration_steps: usize,
    /// `diagnostics.every_steps`, already scaled.
    pub diagnostics_every_steps: usize,
    pub policies_every_evaluation: bool,
    pub policies_final: bool,
    pub scale: StepScale,
    pub overrides: &'a MethodOverrides,
    /// The variant's name, if it is not the method's own.
    pub variant: Option<&'a VariantName>,
    /// The `env` section: task options by task name.
    pub env: &'a toml::Table,
}

/// Resolves `method` on `task` with `seed` under `settings`.
pub fn resolve(
    task: TaskId,
    method: MethodName,
    seed: u64,
    settings: &Settings<'_>,
) -> Result<ResolvedCell, ResolveError> {
    let Settings {
        total_steps,
        eval,
        iteration_steps,
        diagnostics_every_steps,
        policies_every_evaluation,
        policies_final,
        scale,
        overrides,
        variant,
        env,
    } = *settings;
    let env =
        EnvOptions::for_task(env, task).map_err(|(key, source)| ResolveError::TaskOption { key, source })?;
    let c2hrl = |variant| -> Result<MethodConfig, ResolveError> {
        Ok(MethodConfig::C2hrl {
            c2hrl: c2hrl_config(variant, total_steps, iteration_steps, overrides, scale)?,
            // The pool's agents take the `td3.*`, `sac.*` and `ea.*` keys too (preset
            // included), as they do standalone.
            td3: td3_config(task, overrides, scale)?,
            sac: sac_config(overrides, scale)?,
            ea: ea_config(task, overrides)?,
        })
    };
    let config = match method {
        MethodName::Td3 => MethodConfig::Td3(td3_config(task, overrides, scale)?),
        MethodName::Sac => MethodConfig::Sac(sac_config(overrides, scale)?),
        MethodName::Ea => MethodConfig::Ea(ea_config(task, overrides)?),
        MethodName::Cerl => {
            let cerl = cerl_config(total_steps, overrides, scale)?;
            let learners = cerl.gammas.iter().map(|&gamma| Td3Config::cerl(gamma)).collect();
            let population = match cerl.ea_constants {
                EaConstants::Icml2019 => EaConfig::cerl(),
                EaConstants::Late2019 => EaConfig::cerl_late2019(),
            };
            MethodConfig::Cerl { cerl, learners, population }
        }
        MethodName::C2hrl => c2hrl(Variant::Full)?,
        MethodName::C2hrlHm => c2hrl(Variant::NoHighValueMemory)?,
        MethodName::C2hrlGc => c2hrl(Variant::ClassicUcb)?,
    };
    Ok(ResolvedCell {
        results_version: RESULTS_VERSION,
        task,
        method,
        variant: variant.map(ToString::to_string),
        seed,
        env,
        total_steps,
        eval: eval_of(method, eval),
        diagnostics_every_steps,
        policies_every_evaluation,
        policies_final,
        config,
    })
}

/// The evaluation protocol of a cell of `method`: TD3 and SAC stop at the budget and are
/// measured at exact steps under either `eval.budget`, so the key is not theirs (and their
/// cells' hashes do not depend on it).
fn eval_of(method: MethodName, eval: &EvalConfig) -> EvalConfig {
    match method {
        MethodName::Td3 | MethodName::Sac => EvalConfig { budget: BudgetRule::FinishUnit, ..eval.clone() },
        _ => eval.clone(),
    }
}

/// `Err` if C2HRL's reading and the budget rule do not go together: the one measurement
/// rule (`c2hrl.eval_policy = deployed`) is what stops C2HRL at a hard budget, and it
/// measures at exact steps, which a run finishing its iteration cannot.
///
/// # Errors
/// The key at fault and why.
pub fn check_measurement(cell: &ResolvedCell) -> Result<(), (String, String)> {
    let MethodConfig::C2hrl { c2hrl, .. } = &cell.config else { return Ok(()) };
    match (c2hrl.measured(), cell.eval.budget) {
        (true, BudgetRule::FinishUnit) => Err((
            "c2hrl.eval_policy".into(),
            "is \"deployed\", which measures the pool at exact steps and needs eval.budget = \"hard\"".into(),
        )),
        (false, BudgetRule::Hard) => Err((
            "eval.budget".into(),
            "is \"hard\"; C2HRL stops at a hard budget only when measured by the one rule: set \
             c2hrl.eval_policy = \"deployed\" (the paper's reading stays in the iteration log)"
                .into(),
        )),
        _ => Ok(()),
    }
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
        // Never scaled down to 0; a 0 the file asked for stays 0, for the range check to refuse.
        config.hm.capacity = self.steps(config.hm.capacity).max(config.hm.capacity.min(1));
        config.hm.min_size = self.steps(config.hm.min_size);
        config.growth_horizon_steps =
            self.steps(config.growth_horizon_steps).max(config.growth_horizon_steps.min(1));
        config
    }

    /// CERL's burn-in, never below one batch (its minibatches are drawn without replacement).
    #[must_use]
    pub fn cerl(self, config: CerlConfig, batch: usize) -> CerlConfig {
        CerlConfig { burn_in: self.steps(config.burn_in).max(batch), ..config }
    }
}

/// `table` without its `preset` key (the preset chooses the base the other keys override).
fn without_preset(table: &toml::Table) -> toml::Table {
    table.iter().filter(|(k, _)| *k != "preset").map(|(k, v)| (k.clone(), v.clone())).collect()
}

/// TD3's configuration: the preset (`td3.preset`, else paper2018), the
/// experiment's `td3.*` overrides, then the profile's scale.
fn td3_config(
    task: TaskId,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<Td3Config, ResolveError> {
    let preset =
        MethodOverrides::preset(&overrides.td3).map_or(Ok(Td3Preset::Paper2018), Td3Preset::from_str)?;
    let base = Td3Config::preset(preset, task.name());
    Ok(scale.td3(overlay(&base, &without_preset(&overrides.td3), "td3")?))
}

/// SAC's configuration, as [`td3_config`] (default preset spinup2018).
fn sac_config(overrides: &MethodOverrides, scale: StepScale) -> Result<SacConfig, ResolveError> {
    let preset =
        MethodOverrides::preset(&overrides.sac).map_or(Ok(SacPreset::Spinup2018), SacPreset::from_str)?;
    let base = SacConfig::preset(preset);
    Ok(scale.sac(overlay(&base, &without_preset(&overrides.sac), "sac")?))
}

/// The EA's configuration for `task` with the `ea.*` overrides.
fn ea_config(task: TaskId, overrides: &MethodOverrides) -> Result<EaConfig, ResolveError> {
    Ok(overlay(&EaConfig::for_task(task.name()), &overrides.ea, "ea")?)
}

/// CERL's configuration with the `cerl.*` overrides, then the profile's scale.
fn cerl_config(
    total_steps: usize,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<CerlConfig, ResolveError> {
    let base = CerlConfig { total_steps, ..CerlConfig::default() };
    let config = overlay(&base, &overrides.cerl, "cerl")?;
    Ok(scale.cerl(config, Td3Config::cerl(0.99).batch_size))
}

/// C2HRL's (or an ablation's) configuration with the `c2hrl.*` overrides, then the profile's
/// scale; the budget and T are the experiment's.
fn c2hrl_config(
    variant: Variant,
    total_steps: usize,
    iteration_steps: usize,
    overrides: &MethodOverrides,
    scale: StepScale,
) -> Result<C2hrlConfig, ResolveError> {
    let base = C2hrlConfig::for_variant(variant);
    let mut config = scale.c2hrl(overlay(&base, &overrides.c2hrl, "c2hrl")?);
    config.total_steps = total_steps;
    config.iteration_steps = iteration_steps;
    let members = &config.agents;
    if members.is_empty() || (1..members.len()).any(|i| members[..i].contains(&members[i])) {
        return Err(ResolveError::PoolMembers { agents: members.iter().map(|m| m.name()).collect() });
    }
    Ok(config)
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
