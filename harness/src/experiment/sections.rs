//! The per-method sections of an experiment file or of one of its variants (`[td3]`, `[sac]`,
//! `[ea]`, `[cerl]`, `[c2hrl]`, `[env]`): gathered, turned into overrides, and checked by
//! resolving every method with them before anything runs.

use algorithms::evaluation::EvalConfig;
use algorithms::methods::MethodName;
use algorithms::methods::c2hrl::C2hrlConfig;
use algorithms::named::Named as _;

use super::overrides::MethodOverrides;
use super::{ConfigError, ExperimentFile, Invalid, StepScale, resolve, variants};
use crate::world::tasks::TaskId;

/// The override sections of an experiment file, or of one of its variants (the file's
/// sections with the variant's keys merged over them).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Sections {
    td3: toml::Table,
    sac: toml::Table,
    ea: toml::Table,
    cerl: toml::Table,
    c2hrl: toml::Table,
    pub(super) env: toml::Table,
}

impl Sections {
    pub(super) fn of_file(file: &ExperimentFile) -> Self {
        Self {
            td3: file.td3.clone(),
            sac: file.sac.clone(),
            ea: file.ea.clone(),
            cerl: file.cerl.clone(),
            c2hrl: file.c2hrl.clone(),
            env: file.env.clone(),
        }
    }

    /// These sections with a variant's keys (by section) merged over them.
    pub(super) fn with(self, variant: &toml::Table) -> Self {
        let over = |base: &toml::Table, name: &str| variants::merged(base, variant.get(name));
        Self {
            td3: over(&self.td3, "td3"),
            sac: over(&self.sac, "sac"),
            ea: over(&self.ea, "ea"),
            cerl: over(&self.cerl, "cerl"),
            c2hrl: over(&self.c2hrl, "c2hrl"),
            env: over(&self.env, "env"),
        }
    }
}

/// T (`c2hrl.iteration_steps`, unscaled) and the per-method override tables of `file`.
pub(super) fn parse_overrides(
    file: &Sections,
    invalid: &Invalid<'_>,
) -> Result<(usize, MethodOverrides), ConfigError> {
    let mut c2hrl = file.c2hrl.clone();
    let iteration_steps = match c2hrl.remove("iteration_steps") {
        None => C2hrlConfig::default().iteration_steps,
        Some(toml::Value::Integer(t)) if t > 0 => t as usize,
        Some(other) => {
            return Err(invalid
                .at("c2hrl.iteration_steps", format!("is {other}; T must be a positive number of steps")));
        }
    };
    if c2hrl.contains_key("total_steps") {
        return Err(invalid.at("c2hrl.total_steps", "is the experiment's `total_steps`; set that instead"));
    }
    let overrides = MethodOverrides {
        td3: file.td3.clone(),
        sac: file.sac.clone(),
        ea: file.ea.clone(),
        cerl: file.cerl.clone(),
        c2hrl,
    };
    Ok((iteration_steps, overrides))
}

/// Resolves every method on `task` with `overrides`, so that a bad key or value is an error
/// before anything runs, also for a section whose method this experiment does not run (the
/// key is in the message: a misspelt key of `[td3]`, or `c2hrl.hm.capacity`).
pub(super) fn check_overrides(
    overrides: &MethodOverrides,
    task: TaskId,
    invalid: &Invalid<'_>,
) -> Result<(), ConfigError> {
    let eval = EvalConfig::default();
    let settings = resolve::Settings {
        total_steps: 1,
        eval: &eval,
        iteration_steps: 1,
        diagnostics_every_steps: 0,
        policies_every_evaluation: false,
        policies_final: true,
        scale: StepScale::FULL,
        overrides,
        variant: None,
        env: &toml::Table::new(),
    };
    // In the order td3, sac, ea, cerl, c2hrl: an agent's section is blamed before the pool
    // that contains it.
    for &method in MethodName::ALL.iter().filter(|m| !matches!(m, MethodName::C2hrlHm | MethodName::C2hrlGc))
    {
        let section = if method.c2hrl_variant().is_some() { "c2hrl" } else { method.name() };
        let cell = resolve::resolve(task, method, 0, &settings).map_err(|e| invalid.at(section, e))?;
        cell.check().map_err(|e| invalid.out_of_range(e))?;
    }
    Ok(())
}
