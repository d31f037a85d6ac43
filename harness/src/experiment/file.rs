//! The experiment file as written: its keys and their types (TOML, every table with
//! `deny_unknown_fields`, so a misspelt key is an error naming the allowed ones). Checking
//! values and expanding the file into cells is [`super::Experiment::parse`]'s job.

use std::collections::BTreeMap;

use algorithms::evaluation::EvalConfig;
use serde::Deserialize;

/// An experiment file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    pub name: String,
    pub tasks: Vec<String>,
    /// Plain methods, each a variant of itself (may be empty when `variants` or `sweep` give
    /// the configurations).
    #[serde(default)]
    pub methods: Vec<String>,
    /// Named configurations (crate::experiment::variants): `name`, `method` and dotted
    /// override keys.
    #[serde(default)]
    pub variants: Vec<toml::Table>,
    /// Lists of values whose cartesian product becomes one variant per point.
    #[serde(default)]
    pub sweep: Option<toml::Table>,
    /// Task options by task name (`[env.ant] compat = "v2-mujoco-py-2.x"`).
    #[serde(default)]
    pub env: toml::Table,
    pub seeds: Vec<u64>,
    pub total_steps: usize,
    #[serde(default)]
    pub eval: EvalConfig,
    /// Per-method hyper-parameters (crate::experiment::overrides): `[td3]`, `[sac]`, `[ea]`, `[cerl]`,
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
    #[serde(default)]
    pub run: RunSection,
    #[serde(default)]
    pub diagnostics: DiagnosticsSection,
    #[serde(default)]
    pub policies: PoliciesSection,
    #[serde(default)]
    pub metrics: MetricsSection,
}

/// How the reports compute their statistics (`metrics.*` keys). Not part of a cell's
/// configuration: they change no result file, only what the tables print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Delta degrees of freedom of every printed std over runs: 0 (the population std,
    /// NumPy's default, D-27) or 1 (the sample std).
    pub std_ddof: usize,
}

/// Which policies a cell saves (`policies.*` keys). Part of a cell's configuration: it
/// decides which files the cell holds.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoliciesSection {
    /// Besides the final policy, the policy of every evaluation of the curve
    /// (`policies/step-<N>.safetensors`). Off by default: a paper-scale cell has 101
    /// evaluations, up to 50 MB of policies.
    pub every_evaluation: bool,
    /// The final policies (`policy.safetensors`, and C2HRL's pool members'). On by default;
    /// off for experiments whose cell folders are kept as data (half a megabyte a cell).
    #[serde(rename = "final")]
    pub final_policies: bool,
}

impl Default for PoliciesSection {
    fn default() -> Self {
        Self { every_evaluation: false, final_policies: true }
    }
}

/// The default of `diagnostics.every_steps`. At 1,000 a 1M-step cell's update log has 1,000
/// rows per learner (CERL: 4,000), a few hundred kilobytes of Parquet.
pub const DEFAULT_DIAGNOSTICS_EVERY_STEPS: usize = 1_000;

/// The training diagnostics (`diagnostics.*` keys). Part of a cell's configuration: it
/// decides what the cell's update log holds.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiagnosticsSection {
    /// Environment steps per window of the learners' update statistics (losses, Q values,
    /// entropy), scaled by profiles like every step count; 0 = no update log. Training
    /// episodes and EA generations are always logged, every one.
    pub every_steps: usize,
}

impl Default for DiagnosticsSection {
    fn default() -> Self {
        Self { every_steps: DEFAULT_DIAGNOSTICS_EVERY_STEPS }
    }
}

/// The default of `checkpoint.every_steps`: at paper scale a Humanoid checkpoint with a full
/// memory is 1.6 GB and takes about 6 s to write, 1.4% of the time of 50,000 training steps.
pub const DEFAULT_CHECKPOINT_EVERY_STEPS: usize = 50_000;

/// When cells write checkpoints (`checkpoint.*` keys). Not part of a cell's configuration:
/// checkpoints never change results.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointSection {
    /// Environment steps between checkpoints; 0 = only when stopped by a signal.
    pub every_steps: usize,
    /// Keep a complete cell's state at its budget (`checkpoints/final-<budget>.ckpt`, outside
    /// its result files), so that raising `total_steps` extends the cell instead of rerunning it.
    pub keep_final: bool,
}

impl Default for CheckpointSection {
    fn default() -> Self {
        Self { every_steps: DEFAULT_CHECKPOINT_EVERY_STEPS, keep_final: false }
    }
}

/// How cells execute (`run.*` keys). Not part of a cell's configuration: a cell's result
/// files are byte-identical for any number of threads.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Threads inside each cell, for the parts of a method that are independent of each
    /// other (CERL's four learners train side by side, the EA's fitness episodes run side by
    /// side); `--threads-per-cell` overrides it.
    pub threads_per_cell: usize,
}

impl Default for RunSection {
    fn default() -> Self {
        Self { threads_per_cell: 1 }
    }
}

/// The most threads a cell may use: more than any cell has independent parts to give them.
pub const MAX_THREADS_PER_CELL: usize = 64;

/// What `c2hrl report` renders (`report.*` keys).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportSection {
    /// The paper's tables to compute (`table1` … `table4`); default: each one whose methods
    /// the experiment runs.
    pub tables: Option<Vec<String>>,
    /// A short GIF per task and method of its best seed's saved policy (MuJoCo's offscreen
    /// renderer; needs Mesa's EGL).
    pub videos: bool,
    /// What a normalised score of 1 is in the aggregates over tasks: `best-baseline`
    /// (default) or `paper-c2hrl`.
    pub normalise_to: Option<String>,
    /// The fidelity table's confirmatory seeds: those its protocol, written after the other
    /// seeds were read, could not have been fitted to. Their verdict (the same tests, on
    /// these seeds alone, Holm-adjusted across the rows) stands beside the all-seeds one.
    pub confirmatory_seeds: Option<Vec<u64>>,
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
    /// Evaluate every this many steps instead of every scaled `eval.freq_steps` (a smoke
    /// test's shortcut: at a tiny scale, evaluations would outweigh the training).
    pub eval_freq_steps: Option<usize>,
}
