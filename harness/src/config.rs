//! Experiment files (TOML): what to run, validated completely before anything runs.
//!
//! ```toml
//! name = "table2"
//! tasks = ["hopper", "walker2d"]
//! methods = ["c2hrl", "td3"]
//! seeds = [0, 1, 2, 3, 4]
//! total_steps = 1_000_000
//!
//! [eval]                     # spec/ALGORITHMS.md §8 (these are the defaults)
//! episodes = 5
//! freq_steps = 10_000
//!
//! [c2hrl]
//! iteration_steps = 10_000   # T
//!
//! [profiles.quick]           # `--profile quick`: every step-based parameter × scale
//! scale = 0.05
//! seeds = [0, 1]             # optional: fewer seeds
//! eval_episodes = 2          # optional: fewer evaluation episodes
//!
//! [report]
//! tables = ["table2"]        # optional: default, every table whose methods are run
//! ```
//!
//! Results of a profile other than `paper` go to `<out>/<name>-<profile>/`, so a reduced
//! run never mixes with the full one.
//!
//! **Profiles** scale every step-based parameter by one factor, so that a reduced run keeps
//! the paper's proportions (a quick C2HRL run still has T_m/T iterations): here the budget,
//! the evaluation frequency and C2HRL's iteration length T; inside the methods
//! ([`crate::train::StepScale`]) TD3's and SAC's warm-ups, SAC's first update, C2HRL's HM
//! capacity and threshold, and CERL's burn-in. The built-in profile `paper` has scale 1.
//! Scaled values are rounded, and never below 1. T may come out shorter than an episode; an
//! iteration then finishes its one episode (D-3). Unknown keys are errors that name the file,
//! the key and what is allowed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use algorithms::evaluation::EvalConfig;
use algorithms::methods::MethodName;
use algorithms::methods::c2hrl::{C2hrlConfig, Variant};
use serde::Deserialize;

use crate::overrides::MethodOverrides;
use crate::tasks::TaskId;

/// An experiment file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    pub name: String,
    pub tasks: Vec<String>,
    pub methods: Vec<String>,
    pub seeds: Vec<u64>,
    pub total_steps: usize,
    #[serde(default)]
    pub eval: EvalConfig,
    /// Per-method hyper-parameters (crate::overrides): `[td3]`, `[sac]`, `[ea]`, `[cerl]`,
    /// `[c2hrl]` (whose `iteration_steps` is T, scaled by profiles like the budget).
    #[serde(default)]
    pub td3: toml::Table,
    #[serde(default)]
    pub sac: toml::Table,
    #[serde(default)]
    pub ea: toml::Table,
    #[serde(default)]
    pub cerl: toml::Table,
    #[serde(default)]
    pub c2hrl: toml::Table,
    #[serde(default)]
    pub profiles: BTreeMap<String, Profile>,
    #[serde(default)]
    pub report: ReportSection,
    #[serde(default)]
    pub checkpoint: CheckpointSection,
}

/// When cells write checkpoints (`checkpoint.*` keys). Not part of a cell's configuration:
/// checkpoints never change results.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointSection {
    /// Environment steps between checkpoints; 0 = only when stopped by a signal.
    pub every_steps: usize,
}

impl Default for CheckpointSection {
    fn default() -> Self {
        Self { every_steps: crate::checkpoint::DEFAULT_EVERY_STEPS }
    }
}

/// What `c2hrl report` renders (`report.*` keys).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportSection {
    /// The paper's tables to compute (`table1` … `table4`); default: each one whose methods
    /// the experiment runs.
    pub tables: Option<Vec<String>>,
}

/// A table of the paper (spec/ALGORITHMS.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TableId {
    Table1,
    Table2,
    Table3,
    Table4,
}

impl TableId {
    pub const ALL: [Self; 4] = [Self::Table1, Self::Table2, Self::Table3, Self::Table4];

    /// Whether an experiment running `methods` on `tasks` has what this table needs (§9).
    fn applies_to(self, methods: &[MethodName], tasks: &[TaskId]) -> bool {
        use MethodName::{C2hrl, C2hrlGc, C2hrlHm, Cerl, Ea, Sac, Td3};
        use TaskId::{Hopper, Humanoid, Swimmer, Walker2d};
        match self {
            Self::Table1 => {
                methods.contains(&Ea) && tasks.iter().any(|t| [Swimmer, Humanoid, Walker2d].contains(t))
            }
            Self::Table2 => methods.iter().any(|m| [C2hrl, Cerl, Sac, Td3].contains(m)),
            Self::Table3 => methods.contains(&C2hrl),
            Self::Table4 => {
                methods.iter().any(|m| [C2hrlHm, C2hrlGc].contains(m))
                    && tasks.iter().any(|t| [Walker2d, Hopper].contains(t))
            }
        }
    }
}

impl TableId {
    /// "Table 2", as headings say it.
    #[must_use]
    pub fn title(self) -> String {
        format!("Table {}", self as usize + 1)
    }
}

impl std::fmt::Display for TableId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "table{}", *self as usize + 1)
    }
}

impl FromStr for TableId {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|t| t.to_string() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| format!("unknown table {s:?}; known: table1, table2, table3, table4"))
    }
}

/// A named reduction of the experiment.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Factor on every step-based parameter, in (0, 1].
    pub scale: f64,
    /// Seeds to run instead of the experiment's.
    pub seeds: Option<Vec<u64>>,
    /// Evaluation episodes instead of the experiment's (a smoke test's shortcut).
    pub eval_episodes: Option<usize>,
}

/// One run of the grid: a task, a method and a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cell {
    pub task: TaskId,
    pub method: MethodName,
    pub seed: u64,
}

/// An experiment with a profile applied: everything a run needs, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub name: String,
    /// The results folder's name: the experiment's name, with `-<profile>` for a profile
    /// other than `paper`, so that a quick run never mixes with (or blocks) the full one.
    pub results_name: String,
    pub path: PathBuf,
    pub profile: String,
    pub scale: f64,
    /// Task-major, then method, then seed (the order of the file's lists).
    pub cells: Vec<Cell>,
    pub total_steps: usize,
    pub eval: EvalConfig,
    pub iteration_steps: usize,
    /// Per-method hyper-parameters (T excluded: it is `iteration_steps`).
    pub overrides: MethodOverrides,
    /// The tables `report` renders.
    pub tables: Vec<TableId>,
    /// Environment steps between a cell's checkpoints (0 = only on a stop request).
    pub checkpoint_every: usize,
}

/// A file that cannot be run, and why.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read experiment file {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    Syntax { path: PathBuf, message: String },
    #[error("{}: `{key}`: {message}", path.display())]
    Invalid { path: PathBuf, key: String, message: String },
}

/// The built-in full-scale profile.
pub const PAPER_PROFILE: &str = "paper";

impl Experiment {
    /// Reads, parses and validates `path` with profile `profile` (`paper` = as written).
    pub fn load(path: &Path, profile: &str) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.to_owned(), source })?;
        Self::parse(&text, path, profile)
    }

    /// Parses and validates the text of an experiment file (`path` is for messages).
    pub fn parse(text: &str, path: &Path, profile: &str) -> Result<Self, ConfigError> {
        let file: ExperimentFile = toml::from_str(text)
            .map_err(|e| ConfigError::Syntax { path: path.to_owned(), message: e.to_string() })?;
        let invalid = |key: &str, message: String| ConfigError::Invalid {
            path: path.to_owned(),
            key: key.to_owned(),
            message,
        };
        if file.name.trim().is_empty() || file.name.contains(['/', '\\']) {
            return Err(invalid(
                "name",
                "must be a non-empty name without slashes (it names the results folder)".into(),
            ));
        }
        let tasks =
            parse_list(&file.tasks, "tasks", |t| TaskId::from_str(t).map_err(|e| e.to_string()), &invalid)?;
        let methods = parse_list(&file.methods, "methods", MethodName::from_str, &invalid)?;
        if file.total_steps == 0 {
            return Err(invalid("total_steps", "must be a positive number of environment steps".into()));
        }
        if file.eval.episodes == 0 || file.eval.freq_steps == 0 {
            return Err(invalid("eval", "episodes and freq_steps must be positive".into()));
        }
        let (iteration_steps, overrides) = parse_overrides(&file, &invalid)?;
        check_overrides(&overrides, tasks[0], &invalid)?;
        for (name, p) in &file.profiles {
            if name == PAPER_PROFILE {
                return Err(invalid(
                    "profiles.paper",
                    "is built in (the file as written) and cannot be redefined".into(),
                ));
            }
            if !(p.scale > 0.0 && p.scale <= 1.0) {
                return Err(invalid(
                    &format!("profiles.{name}.scale"),
                    format!("is {}; a scale must lie in (0, 1]", p.scale),
                ));
            }
        }
        let (scale, seeds) = if profile == PAPER_PROFILE {
            (1.0, file.seeds.clone())
        } else {
            let p = file.profiles.get(profile).ok_or_else(|| {
                let mut known: Vec<&str> = vec![PAPER_PROFILE];
                known.extend(file.profiles.keys().map(String::as_str));
                invalid("profiles", format!("has no profile {profile:?}; known: {}", known.join(", ")))
            })?;
            (p.scale, p.seeds.clone().unwrap_or_else(|| file.seeds.clone()))
        };
        let eval_episodes =
            file.profiles.get(profile).and_then(|p| p.eval_episodes).unwrap_or(file.eval.episodes);
        if eval_episodes == 0 {
            return Err(invalid(&format!("profiles.{profile}.eval_episodes"), "must be positive".into()));
        }
        let key =
            if profile == PAPER_PROFILE { "seeds".to_owned() } else { format!("profiles.{profile}.seeds") };
        check_unique(&seeds, &key, &invalid)?;
        let scaled = |steps: usize| ((steps as f64 * scale).round() as usize).max(1);
        let mut cells = Vec::with_capacity(tasks.len() * methods.len() * seeds.len());
        for &task in &tasks {
            for &method in &methods {
                cells.extend(seeds.iter().map(|&seed| Cell { task, method, seed }));
            }
        }
        let tables = match &file.report.tables {
            Some(names) => parse_list(names, "report.tables", TableId::from_str, &invalid)?,
            None => TableId::ALL.into_iter().filter(|t| t.applies_to(&methods, &tasks)).collect(),
        };
        Ok(Self {
            results_name: if profile == PAPER_PROFILE {
                file.name.clone()
            } else {
                format!("{}-{profile}", file.name)
            },
            name: file.name,
            path: path.to_owned(),
            profile: profile.to_owned(),
            scale,
            cells,
            total_steps: scaled(file.total_steps),
            eval: EvalConfig {
                freq_steps: scaled(file.eval.freq_steps),
                episodes: eval_episodes,
                ..file.eval
            },
            iteration_steps: scaled(iteration_steps),
            overrides,
            tables,
            checkpoint_every: file.checkpoint.every_steps,
        })
    }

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

    /// The distinct tasks of the cells, in the file's order.
    #[must_use]
    pub fn tasks(&self) -> Vec<TaskId> {
        distinct(self.cells.iter().map(|c| c.task))
    }

    /// The distinct methods of the cells, in the file's order.
    #[must_use]
    pub fn methods(&self) -> Vec<MethodName> {
        distinct(self.cells.iter().map(|c| c.method))
    }

    /// The distinct seeds of the cells, in the file's (or profile's) order.
    #[must_use]
    pub fn seeds(&self) -> Vec<u64> {
        distinct(self.cells.iter().map(|c| c.seed))
    }

    /// The scaling rule as applied, for printing with every run.
    #[must_use]
    pub fn scaling_summary(&self) -> String {
        format!(
            "profile {} (scale {}): {} env steps per cell, evaluation every {} steps ({} episodes), C2HRL iterations of {} steps",
            self.profile,
            self.scale,
            self.total_steps,
            self.eval.freq_steps,
            self.eval.episodes,
            self.iteration_steps
        )
    }
}

/// T (`c2hrl.iteration_steps`, unscaled) and the per-method override tables of `file`.
fn parse_overrides<E: Fn(&str, String) -> ConfigError>(
    file: &ExperimentFile,
    invalid: &E,
) -> Result<(usize, MethodOverrides), ConfigError> {
    let mut c2hrl = file.c2hrl.clone();
    let iteration_steps = match c2hrl.remove("iteration_steps") {
        None => C2hrlConfig::default().iteration_steps,
        Some(toml::Value::Integer(t)) if t > 0 => t as usize,
        Some(other) => {
            return Err(invalid(
                "c2hrl.iteration_steps",
                format!("is {other}; T must be a positive number of steps"),
            ));
        }
    };
    if c2hrl.contains_key("total_steps") {
        return Err(invalid(
            "c2hrl.total_steps",
            "is the experiment's `total_steps`; set that instead".into(),
        ));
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

/// Builds every method's configuration with `overrides`, so that a bad key or value is an
/// error before anything runs (the key is in the message: `td3.hiden`, `c2hrl.hm.capacity`).
fn check_overrides<E: Fn(&str, String) -> ConfigError>(
    overrides: &MethodOverrides,
    task: TaskId,
    invalid: &E,
) -> Result<(), ConfigError> {
    use crate::train::{StepScale, c2hrl_config, cerl_config, ea_config, sac_config, td3_config};
    let scale = StepScale::FULL;
    let message = |e: crate::train::TrainError| e.to_string();
    let checks: [(&str, Result<(), String>); 5] = [
        ("td3", td3_config(None, task, overrides, scale).map(drop).map_err(message)),
        ("sac", sac_config(None, overrides, scale).map(drop).map_err(message)),
        ("ea", ea_config(task, overrides).map(drop).map_err(message)),
        ("cerl", cerl_config(1, overrides, scale).map(drop).map_err(message)),
        ("c2hrl", c2hrl_config(Variant::Full, 1, None, overrides, scale).map(drop).map_err(message)),
    ];
    for (section, check) in checks {
        check.map_err(|m| invalid(section, m))?;
    }
    Ok(())
}

/// Parses every name of a list key, refusing empty lists and duplicates.
fn parse_list<T: PartialEq, E: Fn(&str, String) -> ConfigError>(
    names: &[String],
    key: &str,
    parse: impl Fn(&str) -> Result<T, String>,
    invalid: &E,
) -> Result<Vec<T>, ConfigError> {
    if names.is_empty() {
        return Err(invalid(key, "must list at least one".into()));
    }
    let values =
        names.iter().map(|n| parse(n).map_err(|m| invalid(key, m))).collect::<Result<Vec<T>, _>>()?;
    match first_repeat(&values) {
        Some(i) => Err(invalid(key, format!("lists {:?} twice", names[i]))),
        None => Ok(values),
    }
}

/// The values in their first-seen order, each once.
fn distinct<T: PartialEq>(values: impl Iterator<Item = T>) -> Vec<T> {
    let mut seen = Vec::new();
    for v in values {
        if !seen.contains(&v) {
            seen.push(v);
        }
    }
    seen
}

/// The index of the first value that already appeared earlier in `values`.
fn first_repeat<T: PartialEq>(values: &[T]) -> Option<usize> {
    (0..values.len()).find(|&i| values[..i].contains(&values[i]))
}

fn check_unique<E: Fn(&str, String) -> ConfigError>(
    seeds: &[u64],
    key: &str,
    invalid: &E,
) -> Result<(), ConfigError> {
    if seeds.is_empty() {
        return Err(invalid(key, "must list at least one seed".into()));
    }
    match first_repeat(seeds) {
        Some(i) => Err(invalid(key, format!("lists seed {} twice", seeds[i]))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "demo"
tasks = ["hopper", "Walker2d-v4"]
methods = ["td3", "c2hrl"]
seeds = [0, 1, 2]
total_steps = 1_000_000

[profiles.quick]
scale = 0.05
seeds = [0]
"#;

    fn parse(text: &str, profile: &str) -> Result<Experiment, ConfigError> {
        Experiment::parse(text, Path::new("exp.toml"), profile)
    }

    fn error(text: &str) -> String {
        parse(text, PAPER_PROFILE).unwrap_err().to_string()
    }

    #[test]
    fn a_good_file_expands_into_task_method_seed_cells() {
        let e = parse(GOOD, PAPER_PROFILE).unwrap();
        assert_eq!(e.cells.len(), 2 * 2 * 3);
        assert_eq!(e.cells[0], Cell { task: TaskId::Hopper, method: MethodName::Td3, seed: 0 });
        assert_eq!(e.cells[11], Cell { task: TaskId::Walker2d, method: MethodName::C2hrl, seed: 2 });
        assert_eq!((e.total_steps, e.eval.freq_steps, e.iteration_steps), (1_000_000, 10_000, 10_000));
    }

    #[test]
    fn a_profile_scales_every_step_based_parameter_together() {
        let e = parse(GOOD, "quick").unwrap();
        assert_eq!((e.total_steps, e.eval.freq_steps, e.iteration_steps), (50_000, 500, 500));
        assert_eq!(e.total_steps / e.iteration_steps, 100, "as many C2HRL iterations as at full scale");
        assert_eq!(e.cells.len(), 2 * 2);
        assert!(e.scaling_summary().contains("scale 0.05"));
    }

    #[test]
    fn errors_name_the_file_the_key_and_what_is_allowed() {
        let unknown_task = error(&GOOD.replace("\"hopper\"", "\"hoper\""));
        assert!(
            unknown_task.contains("exp.toml")
                && unknown_task.contains("`tasks`")
                && unknown_task.contains("hopper, walker2d"),
            "{unknown_task}"
        );
        let unknown_method = error(&GOOD.replace("\"td3\"", "\"ddpg\""));
        assert!(
            unknown_method.contains("`methods`") && unknown_method.contains("cerl, c2hrl"),
            "{unknown_method}"
        );
        let unknown_key = error(&format!("budget = 3\n{GOOD}"));
        assert!(
            unknown_key.contains("unknown field `budget`") && unknown_key.contains("`total_steps`"),
            "{unknown_key}"
        );
        let unknown_profile_key = error(&format!("{GOOD}\nbudget = 3\n"));
        assert!(unknown_profile_key.contains("expected one of `scale`, `seeds`"), "{unknown_profile_key}");
        let wrong_type = error(&GOOD.replace("total_steps = 1_000_000", "total_steps = \"lots\""));
        assert!(wrong_type.contains("total_steps") && wrong_type.contains("line"), "{wrong_type}");
        let missing = error(&GOOD.replace("seeds = [0, 1, 2]\n", ""));
        assert!(missing.contains("seeds"), "{missing}");
        assert!(error(&GOOD.replace("1_000_000", "0")).contains("`total_steps`"));
        assert!(error(&GOOD.replace("total_steps = 1_000_000", "total_steps = -5")).contains("total_steps"));
        assert!(error(&GOOD.replace("[0, 1, 2]", "[0, 1, 1]")).contains("seed 1 twice"));
        assert!(error(&GOOD.replace("\"c2hrl\"]", "\"td3\"]")).contains("\"td3\" twice"));
        assert!(error(&GOOD.replace("scale = 0.05", "scale = 2.0")).contains("profiles.quick.scale"));
        let no_profile = parse(GOOD, "huge").unwrap_err().to_string();
        assert!(no_profile.contains("paper, quick"), "{no_profile}");
    }

    #[test]
    fn per_method_overrides_are_checked_before_anything_runs() {
        let e = parse(
            &format!("{GOOD}\n[td3]\npreset = \"repo2019\"\nbatch_size = 64\n[c2hrl.hm]\ncapacity = 500\n"),
            PAPER_PROFILE,
        )
        .unwrap();
        assert_eq!(e.overrides.td3.get("batch_size").and_then(toml::Value::as_integer), Some(64));
        assert!(e.overrides.canonical().contains("batch_size = 64"), "{}", e.overrides.canonical());
        let bad = error(&format!("{GOOD}\n[sac]\nlr = \"fast\"\n"));
        assert!(bad.contains("`sac`") && bad.contains("`sac.lr` must be a number"), "{bad}");
        let unknown = error(&format!("{GOOD}\n[c2hrl.hm]\nsize = 5\n"));
        assert!(unknown.contains("unknown key `c2hrl.hm.size`") && unknown.contains("capacity"), "{unknown}");
        let preset = error(&format!("{GOOD}\n[td3]\npreset = \"paper2030\"\n"));
        assert!(preset.contains("paper2018"), "{preset}");
        assert!(error(&format!("{GOOD}\n[c2hrl]\ntotal_steps = 5\n")).contains("c2hrl.total_steps"));
    }

    #[test]
    fn only_and_seeds_select_a_subset_of_cells() {
        let mut e = parse(GOOD, PAPER_PROFILE).unwrap();
        e.select(Some("task=hopper,method=c2hrl"), Some("0,2")).unwrap();
        let cells: Vec<(TaskId, MethodName, u64)> =
            e.cells.iter().map(|c| (c.task, c.method, c.seed)).collect();
        assert_eq!(
            cells,
            vec![(TaskId::Hopper, MethodName::C2hrl, 0), (TaskId::Hopper, MethodName::C2hrl, 2)]
        );
        let mut e = parse(GOOD, PAPER_PROFILE).unwrap();
        assert!(e.select(Some("task=ant"), None).unwrap_err().to_string().contains("selects no cell"));
        assert!(
            e.select(Some("colour=red"), None).unwrap_err().to_string().contains("known: task, method, seed")
        );
    }

    #[test]
    fn every_shipped_experiment_file_validates_under_every_profile() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                let file: ExperimentFile = toml::from_str(&text).unwrap();
                for profile in std::iter::once(PAPER_PROFILE.to_owned()).chain(file.profiles.keys().cloned())
                {
                    Experiment::parse(&text, &path, &profile).unwrap_or_else(|e| panic!("{e}"));
                    checked += 1;
                }
            }
        }
        assert!(checked >= 6, "only {checked} files × profiles found in {}", dir.display());
    }
}
