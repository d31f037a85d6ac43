//! Choosing some cells of an experiment: `--only task=hopper,method=td3` and `--seeds 0,1`.

use std::str::FromStr;

use algorithms::methods::MethodName;
use algorithms::named::Named as _;

use super::{ConfigError, Experiment, Invalid};
use crate::world::tasks::TaskId;

impl Experiment {
    /// Keeps only the cells matching `only` (`task=hopper,method=td3`: comma-separated
    /// `key=value` pairs, keys `task`, `method` (a method, all its variants, or one variant by
    /// name), `seed`; several values of one key are
    /// alternatives) and, if given, the seeds listed in `seeds` (`0,1`).
    pub fn select(&mut self, only: Option<&str>, seeds: Option<&str>) -> Result<(), ConfigError> {
        let invalid = Invalid { path: &self.path };
        let mut tasks = Vec::new();
        let mut methods = Vec::new();
        let mut seed_list = Vec::new();
        for pair in only.into_iter().flat_map(|o| o.split(',')).filter(|p| !p.trim().is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| invalid.at("--only", format!("{pair:?} is not key=value")))?;
            match key.trim() {
                "task" => tasks.push(TaskId::from_str(value).map_err(|e| invalid.at("--only", e))?),
                "method" | "variant" => {
                    let value = value.trim();
                    let known = self.variants.iter().any(|v| v.name.as_str() == value)
                        || MethodName::from_str(value)
                            .is_ok_and(|m| self.variants.iter().any(|v| v.method == m));
                    if !known {
                        let names: Vec<&str> = self.variants.iter().map(|v| v.name.as_str()).collect();
                        return Err(invalid.at(
                            "--only",
                            format!(
                                "{value:?} is neither a method nor a variant of this experiment; known: {}",
                                names.join(", ")
                            ),
                        ));
                    }
                    methods.push(value.to_owned());
                }
                "seed" => seed_list.push(
                    value
                        .trim()
                        .parse::<u64>()
                        .map_err(|e| invalid.at("--only", format!("seed {value:?}: {e}")))?,
                ),
                other => {
                    return Err(invalid.at(
                        "--only",
                        format!("unknown key {other:?}; known: task, method (or variant), seed"),
                    ));
                }
            }
        }
        for seed in seeds.into_iter().flat_map(|s| s.split(',')).filter(|s| !s.trim().is_empty()) {
            seed_list.push(
                seed.trim().parse::<u64>().map_err(|e| invalid.at("--seeds", format!("{seed:?}: {e}")))?,
            );
        }
        self.cells.retain(|c| {
            (tasks.is_empty() || tasks.contains(&c.task))
                && (methods.is_empty()
                    || methods.iter().any(|m| *m == c.variant.as_str() || *m == c.method.name()))
                && (seed_list.is_empty() || seed_list.contains(&c.seed))
        });
        if self.cells.is_empty() {
            return Err(invalid.at("--only/--seeds", "selects no cell of this experiment"));
        }
        Ok(())
    }
}
