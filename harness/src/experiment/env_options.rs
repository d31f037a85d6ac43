//! `[env.<task>]`: the options of a task (TASKS.md §5), in an experiment or a
//! variant.
//!
//! ```toml
//! [env.ant]
//! compat = "v2-mujoco-py-2.x"    # or "v4" (default); use_contact_forces = true
//! [env.humanoid]
//! impact_cost = true             # v2/v3's impact cost, with real contact forces
//! ```

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::overrides::{OverrideError, overlay};
use crate::world::tasks::{self, Compat, TaskId, TaskOptions};

/// The options of one task as an experiment sets them; the default is Gymnasium v4's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvOptions {
    /// Ant: observe the 84 clipped contact forces and pay their cost (v4's kwarg, also Ant-v2
    /// under MuJoCo 1.50).
    pub use_contact_forces: bool,
    /// `v4`, or `v2-mujoco-py-2.x`: Gym v2 as it ran under mujoco-py ≥ 2.0, whose contact
    /// forces were zeros (Ant: 84 zeros appended; Humanoid: entries 292–375 zeroed).
    pub compat: Compat,
    /// Humanoid: v2/v3's impact cost min(5e-7 · Σ cfrc_ext², 10), on real contact forces.
    pub impact_cost: bool,
}

impl EnvOptions {
    /// Gymnasium v4 as specified: nothing to record in a cell's configuration.
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The task's constructor options.
    #[must_use]
    pub fn task_options(self) -> TaskOptions {
        TaskOptions {
            use_contact_forces: self.use_contact_forces,
            compat: self.compat,
            impact_cost: self.impact_cost,
            ..TaskOptions::default()
        }
    }

    /// The options of `task` in an `env` section (a table of tables by task name), checked:
    /// an unknown task, an unknown key, or an option the task does not have is an error
    /// naming it.
    pub fn for_task(section: &toml::Table, task: TaskId) -> Result<Self, (String, TaskOptionError)> {
        let mut options = Self::default();
        for (name, value) in section {
            let key = format!("env.{name}");
            let named = TaskId::from_str(name).map_err(|e| (key.clone(), e.into()))?;
            let table = value.as_table().ok_or_else(|| (key.clone(), TaskOptionError::NotATable))?;
            let parsed: Self = overlay(&Self::default(), table, &key).map_err(|e| (key.clone(), e.into()))?;
            tasks::check_options(named, parsed.task_options()).map_err(|e| (key.clone(), e.into()))?;
            if named == task {
                options = parsed;
            }
        }
        Ok(options)
    }
}

/// Why a task's options (`env.<task>`) cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TaskOptionError {
    /// No such task, or an option the task does not have.
    #[error(transparent)]
    Task(#[from] tasks::TaskError),
    #[error("must be a table of the task's options")]
    NotATable,
    #[error(transparent)]
    Override(#[from] OverrideError),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn options_reach_their_task_only_and_bad_ones_name_the_key() {
        let env = section("[ant]\ncompat = \"v2-mujoco-py-2.x\"\n[humanoid]\nimpact_cost = true");
        let ant = EnvOptions::for_task(&env, TaskId::Ant).unwrap();
        assert_eq!(ant.compat, Compat::V2MujocoPy2);
        assert!(EnvOptions::for_task(&env, TaskId::Humanoid).unwrap().impact_cost);
        assert!(EnvOptions::for_task(&env, TaskId::Hopper).unwrap().is_default());
        let hopper =
            EnvOptions::for_task(&section("[hopper]\ncompat = \"v2-mujoco-py-2.x\""), TaskId::Hopper)
                .unwrap_err();
        assert!(hopper.0 == "env.hopper" && hopper.1.to_string().contains("same as its v4"), "{hopper:?}");
        let both = section("[ant]\ncompat = \"v2-mujoco-py-2.x\"\nuse_contact_forces = true");
        assert!(
            EnvOptions::for_task(&both, TaskId::Ant).unwrap_err().1.to_string().contains("one or the other")
        );
        let typo = EnvOptions::for_task(&section("[ant]\ncontact = true"), TaskId::Ant).unwrap_err();
        assert!(typo.1.to_string().contains("use_contact_forces"), "{typo:?}");
        let version = EnvOptions::for_task(&section("[ant]\ncompat = \"v3\""), TaskId::Ant).unwrap_err();
        assert!(version.1.to_string().contains("v2-mujoco-py-2.x"), "{version:?}");
        let task = EnvOptions::for_task(&section("[ants]\nimpact_cost = true"), TaskId::Ant).unwrap_err();
        assert!(task.0 == "env.ants", "{task:?}");
    }
}
