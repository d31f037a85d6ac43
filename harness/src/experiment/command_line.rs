//! An experiment of one cell from command-line flags (`c2hrl train`), built as the experiment
//! file those flags describe and parsed like any other, so the flags get the same checks,
//! the same resolution and the same errors as a file's keys.

use std::path::Path;

use toml::{Table, Value};

use super::{ConfigError, Experiment, Invalid, PAPER_PROFILE, ResolvedCell};

/// What `c2hrl train` was asked to run.
#[derive(Debug, Clone, PartialEq)]
pub struct OneCell<'a> {
    pub task: &'a str,
    pub method: &'a str,
    /// `td3.preset` or `sac.preset`; refused for any other method.
    pub preset: Option<&'a str>,
    pub seed: u64,
    pub total_steps: usize,
    /// `eval.episodes` and `eval.freq_steps` (the start states are reseeded at every
    /// evaluation, the default).
    pub eval_episodes: usize,
    pub eval_freq_steps: usize,
    /// C2HRL's T (`c2hrl.iteration_steps`); `None` = its default.
    pub iteration_steps: Option<usize>,
}

impl<'a> OneCell<'a> {
    /// `method` on `task` with `c2hrl train`'s defaults: seed 0, the paper's 1M-step budget,
    /// evaluations of 5 episodes every 10,000 steps (spec §8), C2HRL's default T.
    #[must_use]
    pub fn with_defaults(task: &'a str, method: &'a str, preset: Option<&'a str>) -> Self {
        Self {
            task,
            method,
            preset,
            seed: 0,
            total_steps: 1_000_000,
            eval_episodes: 5,
            eval_freq_steps: 10_000,
            iteration_steps: None,
        }
    }
}

/// Where errors say the experiment came from.
const ORIGIN: &str = "<command line>";

impl Experiment {
    /// The experiment of one cell that `one` describes.
    pub fn one_cell(one: &OneCell<'_>) -> Result<Self, ConfigError> {
        let invalid = Invalid { path: Path::new(ORIGIN) };
        let int = |n: usize, key: &str| {
            i64::try_from(n).map(Value::Integer).map_err(|_| invalid.at(key, format!("{n} is too large")))
        };
        let mut file = Table::new();
        file.insert("name".into(), Value::String("train".into()));
        file.insert("tasks".into(), Value::Array(vec![Value::String(one.task.into())]));
        file.insert("methods".into(), Value::Array(vec![Value::String(one.method.into())]));
        let seed = i64::try_from(one.seed)
            .map_err(|_| invalid.at("--seed", format!("{} is too large", one.seed)))?;
        file.insert("seeds".into(), Value::Array(vec![Value::Integer(seed)]));
        file.insert("total_steps".into(), int(one.total_steps, "--total-steps")?);
        let mut eval = Table::new();
        eval.insert("episodes".into(), int(one.eval_episodes, "--eval-episodes")?);
        eval.insert("freq_steps".into(), int(one.eval_freq_steps, "--eval-freq-steps")?);
        file.insert("eval".into(), Value::Table(eval));
        if let Some(t) = one.iteration_steps {
            let c2hrl = Table::from_iter([("iteration_steps".to_owned(), int(t, "--iteration-steps")?)]);
            file.insert("c2hrl".into(), Value::Table(c2hrl));
        }
        if let Some(preset) = one.preset {
            let section = one.method.trim().to_ascii_lowercase();
            if section != "td3" && section != "sac" {
                return Err(invalid.at(
                    "--preset",
                    format!("{:?} has no presets; only td3 and sac do (got {preset:?})", one.method),
                ));
            }
            let table = Table::from_iter([("preset".to_owned(), Value::String(preset.into()))]);
            file.insert(section, Value::Table(table));
        }
        let text = toml::to_string(&file).map_err(|source| ConfigError::CommandLine { source })?;
        Self::parse(&text, Path::new(ORIGIN), PAPER_PROFILE)
    }

    /// The one resolved cell that `one` describes.
    pub fn resolve_one(one: &OneCell<'_>) -> Result<ResolvedCell, ConfigError> {
        let experiment = Self::one_cell(one)?;
        Ok(experiment.resolved(&experiment.cells[0]).clone())
    }
}

#[cfg(test)]
mod tests {
    use algorithms::methods::MethodName;
    use algorithms::named::Named as _;

    use super::*;
    use crate::experiment::MethodConfig;
    use crate::world::tasks::TaskId;

    fn one(method: &str, preset: Option<&'static str>) -> OneCell<'static> {
        OneCell {
            task: "Hopper-v4",
            method: if method == "td3" { "td3" } else { "c2hrl" },
            preset,
            seed: 3,
            total_steps: 2_000,
            eval_episodes: 2,
            eval_freq_steps: 500,
            iteration_steps: Some(400),
        }
    }

    #[test]
    fn flags_become_one_resolved_cell() {
        let e = Experiment::one_cell(&one("td3", Some("repo2019"))).unwrap();
        assert_eq!(e.cells.len(), 1);
        let cell = e.resolved(&e.cells[0]).clone();
        assert_eq!(
            (cell.task, cell.method, cell.seed, cell.total_steps),
            (TaskId::Hopper, MethodName::Td3, 3, 2_000)
        );
        assert_eq!((cell.eval.episodes, cell.eval.freq_steps), (2, 500));
        let MethodConfig::Td3(td3) = cell.config else { panic!("not td3: {:?}", cell.config) };
        assert_eq!(td3.preset.name(), "repo2019");
    }

    #[test]
    fn t_reaches_c2hrl_and_a_preset_elsewhere_is_refused() {
        let e = Experiment::one_cell(&one("c2hrl", None)).unwrap();
        let MethodConfig::C2hrl { c2hrl, .. } = e.resolved(&e.cells[0]).config.clone() else { panic!() };
        assert_eq!(c2hrl.iteration_steps, 400);
        let error = Experiment::one_cell(&one("c2hrl", Some("repo2019"))).unwrap_err().to_string();
        assert!(error.contains("--preset") && error.contains("only td3 and sac"), "{error}");
        let zero =
            Experiment::one_cell(&OneCell { total_steps: 0, ..one("td3", None) }).unwrap_err().to_string();
        assert!(zero.contains("<command line>") && zero.contains("total_steps"), "{zero}");
    }
}
