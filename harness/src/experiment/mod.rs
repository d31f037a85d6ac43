//! Experiment files (TOML): what to run, validated completely before anything runs.
//!
//! ```toml
//! name = "table2"
//! tasks = ["hopper", "walker2d"]
//! methods = ["c2hrl", "td3"]
//! seeds = [0, 1, 2, 3, 4]
//! total_steps = 1_000_000
//!
//! [eval]                     # ALGORITHM.md §8 (these are the defaults)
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
//! eval_freq_steps = 50       # optional: evaluate every 50 steps instead of the scaled frequency
//!
//! [run]
//! threads_per_cell = 2       # optional: threads inside each cell (results do not depend on it)
//!
//! [report]
//! tables = ["table2"]        # optional: default, every table whose methods are run
//! normalise_to = "best-baseline"  # optional: 1 on the aggregates' scale (or "paper-c2hrl")
//! confirmatory_seeds = [5, 6]     # optional: the fidelity table's seeds its protocol was not fitted to
//! ```
//!
//! Results of a profile other than `paper` go to `<out>/<name>-<profile>/`, so a reduced
//! run never mixes with the full one.
//!
//! **Profiles** scale every step-based parameter by one factor, so that a reduced run keeps
//! the paper's proportions (a quick C2HRL run still has T_m/T iterations): here the budget,
//! the evaluation frequency and C2HRL's iteration length T; inside the methods
//! ([`resolve::StepScale`]) TD3's and SAC's warm-ups, SAC's first update, C2HRL's HM
//! capacity and threshold, and CERL's burn-in. The built-in profile `paper` has scale 1.
//! Scaled values are rounded, and never below 1. T may come out shorter than an episode; an
//! iteration then finishes its one episode (D-3). Unknown keys are errors that name the file,
//! the key and what is allowed.
mod canonical;
pub mod command_line;
pub mod env_options;
pub mod file;
pub mod overrides;
mod problem;
pub mod resolve;
mod sections;
mod select;
pub mod tables;
#[cfg(test)]
mod tests;
pub mod variants;
mod warnings;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use algorithms::evaluation::EvalConfig;
use algorithms::methods::MethodName;
use algorithms::named::{Named as _, UnknownName};

pub use canonical::{first_difference, lineage_of};
pub use env_options::EnvOptions;
pub use file::{ExperimentFile, Profile};
use overrides::MethodOverrides;
pub(crate) use problem::Invalid;
pub use problem::Problem;
pub use resolve::{MethodConfig, ResolveError, ResolvedCell, StepScale};
use sections::{Sections, check_overrides, parse_overrides};
pub use tables::{NormaliseTo, TableId};
pub use variants::{VariantName, VariantSpec};

use crate::world::tasks::TaskId;

/// One run of the grid: a task, a variant (of its method) and a seed.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cell {
    pub task: TaskId,
    pub method: MethodName,
    /// The configuration's name: the method's own for a plain method.
    pub variant: VariantName,
    pub seed: u64,
}

impl Cell {
    /// The cell of a plain method (a variant of itself).
    #[must_use]
    pub fn plain(task: TaskId, method: MethodName, seed: u64) -> Self {
        Self { task, method, variant: VariantName::of_method(method), seed }
    }
}

impl std::fmt::Display for Cell {
    /// `hopper td3 seed 0` (`hopper c2hrl[mu=0.1] seed 0` for a variant), as progress bars,
    /// logs and errors name a cell.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} seed {}", self.task, self.variant, self.seed)
    }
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
    /// Task-major, then variant, then seed (the order of the file's lists).
    pub cells: Vec<Cell>,
    /// Every configuration: the plain methods, then `[[variants]]`, then `[sweep]`'s points.
    pub variants: Vec<VariantSpec>,
    pub total_steps: usize,
    pub eval: EvalConfig,
    pub iteration_steps: usize,
    /// Per-method hyper-parameters (T excluded: it is `iteration_steps`).
    pub overrides: MethodOverrides,
    /// The tables `report` renders.
    pub tables: Vec<TableId>,
    /// `report.videos`: a GIF per task and method in the report.
    pub videos: bool,
    /// `report.normalise_to`: the reference of normalised scores.
    pub normalise_to: NormaliseTo,
    /// `report.confirmatory_seeds`: the fidelity table's seeds its protocol could not have
    /// been fitted to (empty: none declared).
    pub confirmatory_seeds: Vec<u64>,
    /// `metrics.std_ddof`: 0 (population) or 1 (sample) for every std the tables print.
    pub std_ddof: usize,
    /// Environment steps between a cell's checkpoints (0 = only on a stop request).
    pub checkpoint_every: usize,
    /// `checkpoint.keep_final`: a complete cell keeps its state at its budget, to be extended.
    pub keep_final: bool,
    /// Threads inside each cell (`run.threads_per_cell`, or `--threads-per-cell`); results do
    /// not depend on it.
    pub threads_per_cell: usize,
    /// Every cell with all its hyper-parameters ([`Self::resolved`]).
    resolved: BTreeMap<Cell, ResolvedCell>,
    /// Values that are allowed but probably not meant (`validate` and `run` print them).
    pub warnings: Vec<String>,
}

/// A file that cannot be run, and why.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read experiment file {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {source}", path.display())]
    Syntax { path: PathBuf, source: toml::de::Error },
    /// A bug: the command line's one cell could not be written as an experiment file.
    #[error("cannot write the command line's cell as an experiment: {source}")]
    CommandLine { source: toml::ser::Error },
    #[error("{}: `{key}`: {problem}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        #[source]
        problem: Problem,
    },
}

/// Why `threads` cannot be a cell's thread count, if it cannot.
///
/// # Errors
/// If it is 0 or above [`file::MAX_THREADS_PER_CELL`].
pub fn check_threads_per_cell(threads: usize) -> Result<(), ThreadCountError> {
    if (1..=file::MAX_THREADS_PER_CELL).contains(&threads) {
        Ok(())
    } else {
        Err(ThreadCountError { threads })
    }
}

/// A thread count a cell cannot run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "must be a number of threads from 1 to {} (1 runs each cell on one core), not {threads}",
    file::MAX_THREADS_PER_CELL
)]
pub struct ThreadCountError {
    pub threads: usize,
}

/// The built-in full-scale profile.
pub const PAPER_PROFILE: &str = "paper";

impl Experiment {
    /// `--threads-per-cell`, when the command line gives it, over the file's
    /// `run.threads_per_cell` (already checked by the argument parser).
    pub fn override_threads_per_cell(&mut self, threads: Option<usize>) {
        if let Some(threads) = threads {
            self.threads_per_cell = threads;
        }
    }

    /// Reads, parses and validates `path` with profile `profile` (`paper` = as written).
    pub fn load(path: &Path, profile: &str) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Io { path: path.to_owned(), source })?;
        Self::parse(&text, path, profile)
    }

    /// Parses and validates the text of an experiment file (`path` is for messages).
    pub fn parse(text: &str, path: &Path, profile: &str) -> Result<Self, ConfigError> {
        let file: ExperimentFile =
            toml::from_str(text).map_err(|source| ConfigError::Syntax { path: path.to_owned(), source })?;
        let invalid = Invalid { path };
        if file.name.trim().is_empty() || file.name.contains(['/', '\\']) {
            return Err(
                invalid.at("name", "must be a non-empty name without slashes (it names the results folder)")
            );
        }
        let tasks = parse_list(&file.tasks, "tasks", TaskId::from_str, &invalid)?;
        let variants = parse_variants(&file, &invalid)?;
        let methods = distinct(variants.iter().map(|v| v.method));
        let (iteration_steps, overrides) = parse_overrides(&Sections::of_file(&file), &invalid)?;
        check_overrides(&overrides, tasks[0], &invalid)?;
        check_profiles(&file.profiles, &invalid)?;
        check_threads_per_cell(file.run.threads_per_cell)
            .map_err(|problem| invalid.at("run.threads_per_cell", problem))?;
        let (scale, seeds) = if profile == PAPER_PROFILE {
            (1.0, file.seeds.clone())
        } else {
            let p = file.profiles.get(profile).ok_or_else(|| {
                let mut known: Vec<&str> = vec![PAPER_PROFILE];
                known.extend(file.profiles.keys().map(String::as_str));
                invalid.at("profiles", format!("has no profile {profile:?}; known: {}", known.join(", ")))
            })?;
            (p.scale, p.seeds.clone().unwrap_or_else(|| file.seeds.clone()))
        };
        let (eval_episodes, eval_freq_steps) = profile_evaluation(&file, profile, &invalid)?;
        let key =
            if profile == PAPER_PROFILE { "seeds".to_owned() } else { format!("profiles.{profile}.seeds") };
        check_unique(&seeds, &key, &invalid)?;
        // A positive count never scales to 0; a 0 stays 0, for the cell's check to refuse
        // under its key (`ResolvedCell::check`).
        let scaled =
            |steps: usize| if steps == 0 { 0 } else { ((steps as f64 * scale).round() as usize).max(1) };
        let mut cells = Vec::with_capacity(tasks.len() * variants.len() * seeds.len());
        for &task in &tasks {
            for v in &variants {
                cells.extend(seeds.iter().map(|&seed| Cell {
                    task,
                    method: v.method,
                    variant: v.name.clone(),
                    seed,
                }));
            }
        }
        let (total_steps, iteration_steps) = (scaled(file.total_steps), scaled(iteration_steps));
        // The profile's settings win; otherwise each evaluation section's own (a variant's
        // `[eval]` over the file's).
        let scale_eval = |eval: &EvalConfig| EvalConfig {
            freq_steps: eval_freq_steps.unwrap_or_else(|| scaled(eval.freq_steps)),
            episodes: eval_episodes.unwrap_or(eval.episodes),
            ..eval.clone()
        };
        let eval = scale_eval(&file.eval);
        let diagnostics_every_steps =
            if file.diagnostics.every_steps == 0 { 0 } else { scaled(file.diagnostics.every_steps) };
        let base = VariantBase {
            file: &file,
            total_steps,
            eval: &eval,
            scaled: &scaled,
            scale_eval: &scale_eval,
            diagnostics_every_steps,
            scale: StepScale(scale),
        };
        let resolved = resolve_variants(&variants, &cells, &base, &invalid)?;
        let warnings = warnings::of(resolved.values());
        let (tables, normalise_to) = parse_report(&file, &methods, &tasks, &invalid)?;
        let confirmatory_seeds = file.report.confirmatory_seeds.clone().unwrap_or_default();
        if let Some(seed) = confirmatory_seeds.iter().find(|s| !file.seeds.contains(s)) {
            return Err(invalid.at(
                "report.confirmatory_seeds",
                format!("lists seed {seed}, which is not one of the file's seeds; list only seeds the experiment runs"),
            ));
        }
        if !confirmatory_seeds.is_empty() {
            check_unique(&confirmatory_seeds, "report.confirmatory_seeds", &invalid)?;
        }
        Ok(Self {
            results_name: results_name(&file.name, profile),
            name: file.name,
            path: path.to_owned(),
            profile: profile.to_owned(),
            scale,
            cells,
            variants,
            total_steps,
            eval,
            iteration_steps,
            overrides,
            tables,
            videos: file.report.videos,
            normalise_to,
            confirmatory_seeds,
            std_ddof: file.metrics.std_ddof,
            checkpoint_every: file.checkpoint.every_steps,
            keep_final: file.checkpoint.keep_final,
            threads_per_cell: file.run.threads_per_cell,
            resolved,
            warnings,
        })
    }

    /// `cell` with every hyper-parameter it runs with (preset → override → scale), as
    /// resolved once when the file was loaded.
    ///
    /// # Panics
    /// If `cell` is not a cell of this experiment (cells come from [`Self::cells`]).
    #[must_use]
    pub fn resolved(&self, cell: &Cell) -> &ResolvedCell {
        self.resolved.get(cell).unwrap_or_else(|| panic!("{cell} is not a cell of experiment {}", self.name))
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

    /// The distinct variants of the cells, in the file's order (for a file without variants,
    /// its methods' names).
    #[must_use]
    pub fn variant_names(&self) -> Vec<VariantName> {
        distinct(self.cells.iter().map(|c| c.variant.clone()))
    }

    /// The declared variant named `name`, if any cell runs it.
    #[must_use]
    pub fn variant(&self, name: &str) -> Option<&VariantSpec> {
        self.variants.iter().find(|v| v.name.as_str() == name)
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

/// The results folder's name: `name`, with `-<profile>` for a profile other than `paper`.
fn results_name(name: &str, profile: &str) -> String {
    if profile == PAPER_PROFILE { name.to_owned() } else { format!("{name}-{profile}") }
}

/// `report.tables` (default: every table whose methods and tasks the experiment runs) and
/// `report.normalise_to`, with `metrics.std_ddof` checked.
fn parse_report(
    file: &ExperimentFile,
    methods: &[MethodName],
    tasks: &[TaskId],
    invalid: &Invalid<'_>,
) -> Result<(Vec<TableId>, NormaliseTo), ConfigError> {
    let report = &file.report;
    if file.metrics.std_ddof > 1 {
        return Err(invalid.at(
            "metrics.std_ddof",
            format!("is {}; it must be 0 (the population std) or 1 (the sample std)", file.metrics.std_ddof),
        ));
    }
    let tables = match &report.tables {
        Some(names) => parse_list(names, "report.tables", TableId::from_str, invalid)?,
        None => TableId::ALL.into_iter().filter(|t| t.applies_to(methods, tasks)).collect(),
    };
    let normalise_to = match &report.normalise_to {
        Some(name) => name.parse().map_err(|e: UnknownName| invalid.at("report.normalise_to", e))?,
        None => NormaliseTo::default(),
    };
    Ok((tables, normalise_to))
}

/// The configurations of `file`: its plain `methods` (which may be left out when it declares
/// `[[variants]]` or a `[sweep]`), its variants and its sweep's points.
fn parse_variants(file: &ExperimentFile, invalid: &Invalid<'_>) -> Result<Vec<VariantSpec>, ConfigError> {
    let declares_variants = !file.variants.is_empty() || file.sweep.is_some();
    let methods = if file.methods.is_empty() && declares_variants {
        Vec::new()
    } else {
        parse_list(&file.methods, "methods", MethodName::from_str, invalid)?
    };
    variants::declared(&methods, &file.variants, file.sweep.as_ref())
        .map_err(|(key, message)| invalid.at(&key, message))
}

/// The profile's evaluation episodes and frequency where it sets them (else the evaluation
/// sections' own, the frequency scaled), each checked positive.
fn profile_evaluation(
    file: &ExperimentFile,
    profile: &str,
    invalid: &Invalid<'_>,
) -> Result<(Option<usize>, Option<usize>), ConfigError> {
    let chosen = file.profiles.get(profile);
    // The profile's own 0 is its key's fault; the file's 0 is refused as `eval.episodes` by
    // the cells' check.
    if chosen.and_then(|p| p.eval_episodes) == Some(0) {
        return Err(invalid.at(&format!("profiles.{profile}.eval_episodes"), "must be positive"));
    }
    let episodes = chosen.and_then(|p| p.eval_episodes);
    let freq_steps = chosen.and_then(|p| p.eval_freq_steps);
    if freq_steps == Some(0) {
        return Err(invalid.at(&format!("profiles.{profile}.eval_freq_steps"), "must be positive"));
    }
    Ok((episodes, freq_steps))
}

/// Profiles other than the built-in `paper`, with scales in (0, 1].
fn check_profiles(profiles: &BTreeMap<String, Profile>, invalid: &Invalid<'_>) -> Result<(), ConfigError> {
    for (name, p) in profiles {
        if name == PAPER_PROFILE {
            return Err(
                invalid.at("profiles.paper", "is built in (the file as written) and cannot be redefined")
            );
        }
        if !(p.scale > 0.0 && p.scale <= 1.0) {
            return Err(invalid.at(
                &format!("profiles.{name}.scale"),
                format!("is {}; a scale must lie in (0, 1]", p.scale),
            ));
        }
    }
    Ok(())
}

/// What every variant's cells are resolved from besides the variant's own keys.
struct VariantBase<'a> {
    file: &'a ExperimentFile,
    total_steps: usize,
    /// The experiment's evaluation, scaled.
    eval: &'a EvalConfig,
    /// A step count under the profile's scale.
    scaled: &'a dyn Fn(usize) -> usize,
    /// An evaluation under the profile's scale and episode count.
    scale_eval: &'a dyn Fn(&EvalConfig) -> EvalConfig,
    diagnostics_every_steps: usize,
    scale: StepScale,
}

/// Every cell resolved under its variant's sections (the file's, with the variant's keys
/// merged over them); an error names the key.
fn resolve_variants(
    variants: &[VariantSpec],
    cells: &[Cell],
    base: &VariantBase<'_>,
    invalid: &Invalid<'_>,
) -> Result<BTreeMap<Cell, ResolvedCell>, ConfigError> {
    let VariantBase { file, total_steps, eval, scaled, scale_eval, diagnostics_every_steps, scale } = *base;
    let mut resolved = BTreeMap::new();
    for v in variants {
        let sections = Sections::of_file(file).with(&v.overrides);
        let (variant_t, variant_overrides) = parse_overrides(&sections, invalid)?;
        let variant_eval = match v.overrides.get("eval") {
            Some(toml::Value::Table(table)) => {
                let eval = overrides::overlay(&file.eval, table, "eval")
                    .map_err(|message| invalid.at(&format!("variant {}", v.name), message))?;
                scale_eval(&eval)
            }
            _ => eval.clone(),
        };
        let settings = resolve::Settings {
            total_steps,
            eval: &variant_eval,
            iteration_steps: scaled(variant_t),
            diagnostics_every_steps,
            policies_every_evaluation: file.policies.every_evaluation,
            policies_final: file.policies.final_policies,
            scale,
            overrides: &variant_overrides,
            variant: (!v.is_plain()).then_some(&v.name),
            env: &sections.env,
        };
        let of_variant: Vec<Cell> = cells.iter().filter(|c| c.variant == v.name).cloned().collect();
        resolved.extend(resolve_cells(&of_variant, &settings, invalid)?);
    }
    Ok(resolved)
}

/// Every cell resolved under `settings`; an error names the method's section.
fn resolve_cells(
    cells: &[Cell],
    settings: &resolve::Settings<'_>,
    invalid: &Invalid<'_>,
) -> Result<BTreeMap<Cell, ResolvedCell>, ConfigError> {
    cells
        .iter()
        .map(|c| {
            let section = if c.method.c2hrl_variant().is_some() { "c2hrl" } else { c.method.name() };
            let config =
                resolve::resolve(c.task, c.method, c.seed, settings).map_err(|e| invalid.at(section, e))?;
            config.check().map_err(|e| invalid.out_of_range(e))?;
            resolve::check_measurement(&config).map_err(|(key, message)| invalid.at(&key, message))?;
            Ok((c.clone(), config))
        })
        .collect()
}

/// Parses every name of a list key, refusing empty lists and duplicates.
fn parse_list<T: PartialEq, P: Into<Problem>>(
    names: &[String],
    key: &str,
    parse: impl Fn(&str) -> Result<T, P>,
    invalid: &Invalid<'_>,
) -> Result<Vec<T>, ConfigError> {
    if names.is_empty() {
        return Err(invalid.at(key, "must list at least one"));
    }
    let values =
        names.iter().map(|n| parse(n).map_err(|m| invalid.at(key, m))).collect::<Result<Vec<T>, _>>()?;
    match first_repeat(&values) {
        Some(i) => Err(invalid.at(key, format!("lists {:?} twice", names[i]))),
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

fn check_unique(seeds: &[u64], key: &str, invalid: &Invalid<'_>) -> Result<(), ConfigError> {
    if seeds.is_empty() {
        return Err(invalid.at(key, "must list at least one seed"));
    }
    match first_repeat(seeds) {
        Some(i) => Err(invalid.at(key, format!("lists seed {} twice", seeds[i]))),
        None => Ok(()),
    }
}
