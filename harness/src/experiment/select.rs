//! Choosing some cells of an experiment: `--only task=hopper,method=td3` and `--seeds 0,1`.

use std::str::FromStr;

use algorithms::methods::MethodName;

use super::{ConfigError, Experiment};
use crate::world::tasks::TaskId;

impl Experiment {
    /// Keeps only the cells matching `only` (`task=hopper,method=td3`: comma-separated
    /// `key=value` pairs, keys `task`, `method`, `seed`; several values of one key are
    /// alternatives) and, if given, the seeds listed in `seeds` (`0,1`).
    pub fn select(&mut self, only: Option<&str>, seeds: Option<&str>) -> Result<(), ConfigError> {
        let invalid = |key: &str, message: String| ConfigError::Invalid {
            path: self.path.clone(),
            key: key.to_owned(),
            message,
        };
        let mut tasks = Vec::new();
        let mut methods = Vec::new();
        let mut seed_list = Vec::new();
        for pair in only.into_iter().flat_map(|o| o.split(',')).filter(|p| !p.trim().is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| invalid("--only", format!("{pair:?} is not key=value")))?;
            match key.trim() {
                "task" => tasks.push(TaskId::from_str(value).map_err(|e| invalid("--only", e.to_string()))?),
                "method" => methods.push(MethodName::from_str(value).map_err(|e| invalid("--only", e))?),
                "seed" => seed_list.push(
                    value
                        .trim()
                        .parse::<u64>()
                        .map_err(|e| invalid("--only", format!("seed {value:?}: {e}")))?,
                ),
                other => {
                    return Err(invalid(
                        "--only",
                        format!("unknown key {other:?}; known: task, method, seed"),
                    ));
                }
            }
        }
        for seed in seeds.into_iter().flat_map(|s| s.split(',')).filter(|s| !s.trim().is_empty()) {
            seed_list
                .push(seed.trim().parse::<u64>().map_err(|e| invalid("--seeds", format!("{seed:?}: {e}")))?);
        }
        self.cells.retain(|c| {
            (tasks.is_empty() || tasks.contains(&c.task))
                && (methods.is_empty() || methods.contains(&c.method))
                && (seed_list.is_empty() || seed_list.contains(&c.seed))
        });
        if self.cells.is_empty() {
            return Err(invalid("--only/--seeds", "selects no cell of this experiment".into()));
        }
        Ok(())
    }
}
