//! The command line's grammar: every subcommand, its arguments and their help text (what
//! `c2hrl --help` prints). `main.rs` dispatches them to `commands`.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Reproducible experiments for Competitive and Cooperative Heterogeneous Deep RL (C2HRL).
#[derive(Debug, Parser)]
#[command(name = "c2hrl", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Load every task, run random-policy episodes, print dimensions and returns.
    Demo {
        /// Episodes per task.
        #[arg(long, default_value_t = 1)]
        episodes: usize,
        /// Seed of the reset noise and the random actions.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Run every cell of an experiment that is not complete yet, in parallel.
    Run {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// Cells run in parallel (results do not depend on this).
        #[arg(long)]
        jobs: Option<usize>,
        #[command(flatten)]
        results: ResultsArgs,
        /// Replace complete cells whose configuration changed.
        #[arg(long)]
        force: bool,
        /// Only these cells: `task=hopper,method=td3` (keys task, method, seed).
        #[arg(long)]
        only: Option<String>,
        /// Only these seeds: `0,1`.
        #[arg(long)]
        seeds: Option<String>,
        #[command(flatten)]
        checkpoints: CheckpointArgs,
        #[command(flatten)]
        threads: ThreadArgs,
        /// Start even if the estimate says the paper profile takes more than a day here.
        #[arg(long)]
        yes: bool,
    },
    /// What an experiment will cost: each cell's work priced at unit costs timed here (a few
    /// seconds per task and agent), in core-hours per configuration and in all, and wall time
    /// here and on a cluster.
    Estimate {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// Cells run in parallel here (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Cores of the cluster to project onto.
        #[arg(long, default_value_t = 64)]
        cluster_cores: usize,
        #[command(flatten)]
        threads: ThreadArgs,
        /// Only the work left in this results folder (complete cells none, a checkpointed cell what lies past its checkpoint).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run one cell of an experiment (by its index in the file's task × method × seed order)
    /// into the same results layout as `run`: what each task of a cluster job array executes.
    RunCell {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// The cell's index (0-based; `validate --cells` lists them).
        #[arg(long)]
        cell: usize,
        #[command(flatten)]
        results: ResultsArgs,
        /// Replace the cell's result (or checkpoints) if its configuration changed.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        checkpoints: CheckpointArgs,
        #[command(flatten)]
        threads: ThreadArgs,
    },
    /// Submit the cells of an experiment that are not complete as a SLURM job array, and a
    /// report job that runs after it.
    Submit(SubmitArgs),
    /// Cells of an experiment that are done, running, interrupted, failed (with the reason)
    /// or still to do, and the time left estimated from measured throughput.
    Status {
        #[command(flatten)]
        experiment: ExperimentArgs,
        #[command(flatten)]
        results: ResultsArgs,
        /// Cells in parallel assumed by the estimate (default: this machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Tables 1–4 beside the paper's numbers, training curves and selection timelines, from
    /// an experiment's results (complete or not: captions say what is missing).
    Report {
        #[command(flatten)]
        experiment: ExperimentArgs,
        #[command(flatten)]
        results: ResultsArgs,
        /// Where the report goes (default: reports/<experiment>[-<profile>]).
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Also use cells that ran with another configuration (stale); every caption names them.
        #[arg(long)]
        allow_stale: bool,
    },
    /// Run an experiment afresh and compare every evaluation return and C2HRL selection, to the
    /// bit, with a golden file; name the first cell and step that differs.
    Regression {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// The golden file (JSON Lines).
        #[arg(long)]
        golden: PathBuf,
        /// Cells run in parallel (results do not depend on this).
        #[arg(long)]
        jobs: Option<usize>,
        /// Results folder (default: a fresh temporary one, so nothing stale is compared).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the golden file from this run instead of comparing (explain why in the commit).
        #[arg(long)]
        update: bool,
    },
    /// Write an experiment's results as tidy frames (cells, curves, selections, scores), one
    /// file each, for polars, pandas, R or DuckDB; SCHEMA.md documents every column.
    Export {
        #[command(flatten)]
        experiment: ExperimentArgs,
        #[command(flatten)]
        results: ResultsArgs,
        /// File format.
        #[arg(long, value_enum, default_value_t = ExportFormat::Parquet)]
        format: ExportFormat,
        /// Where the files go (default: exports/<experiment>[-<profile>]).
        #[arg(long)]
        to: Option<PathBuf>,
        /// Also export cells that ran with another configuration (stale); `cells.status` says so.
        #[arg(long)]
        allow_stale: bool,
    },
    /// A compact look inside complete cells, per agent: training episodes, the last window
    /// of updates (losses, Q, entropy), the last EA generation, throughput.
    Diagnostics {
        #[command(flatten)]
        experiment: ExperimentArgs,
        #[command(flatten)]
        results: ResultsArgs,
        /// Only these cells: `task=hopper,method=td3,seed=0` (keys task, method, seed).
        #[arg(long)]
        cell: Option<String>,
    },
    /// This machine's platform class and the platform probe: a few gradient updates of each
    /// learner and 100 steps of each task, hashed (`just check-portability` compares it
    /// natively and on an emulated CPU).
    Probe,
    /// Check an experiment file (and a profile) without running anything.
    Validate {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// Also list every cell with its index (what `run-cell --cell K` runs).
        #[arg(long)]
        cells: bool,
    },
    /// Evaluate a saved policy (a cell's policy.safetensors) with deterministic episodes; at
    /// the cell's settings it reproduces the cell's last evaluation to the bit.
    Eval {
        /// The policy file.
        policy: PathBuf,
        /// Task to act in (default: the policy's own).
        #[arg(long)]
        task: Option<String>,
        /// Episodes (default: the cell's evaluation episodes).
        #[arg(long)]
        episodes: Option<usize>,
        /// Run seed; start states come from seed + 100 (default: the cell's seed).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Render one episode of a saved policy offscreen with MuJoCo's renderer, as a GIF: the
    /// cell's first evaluation episode (start state from seed + 100).
    Render {
        /// The policy file.
        policy: PathBuf,
        /// The GIF to write.
        #[arg(long)]
        out: PathBuf,
        /// Task to act in (default: the policy's own).
        #[arg(long)]
        task: Option<String>,
        /// Run seed; the start state comes from seed + 100 (default: the cell's seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Simulated seconds at most (the episode may end sooner).
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Frame size, WIDTHxHEIGHT.
        #[arg(long, default_value = "480x360")]
        size: String,
    },
    /// Train one method on one task and print its learning curve.
    Train(TrainArgs),
    /// Summarise learning curves (cell folders, or their curve.parquet files).
    #[command(subcommand)]
    Curves(CurvesCommand),
    /// The MuJoCo tasks.
    #[command(subcommand)]
    Env(EnvCommand),
    /// Throughput benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
}

/// The file format of `export`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum ExportFormat {
    Parquet,
    Csv,
}

/// An experiment file and the profile to apply to it.
#[derive(Debug, clap::Args)]
pub(crate) struct ExperimentArgs {
    /// The experiment file (TOML).
    pub(crate) file: PathBuf,
    /// Profile: paper (the file as written) or one the file defines.
    #[arg(long, default_value = "paper")]
    pub(crate) profile: String,
}

/// Where the cell folders are.
#[derive(Debug, clap::Args)]
pub(crate) struct ResultsArgs {
    /// Results folder.
    #[arg(long, default_value = "runs")]
    pub(crate) out: PathBuf,
}

/// How often cells checkpoint.
#[derive(Debug, clap::Args)]
pub(crate) struct CheckpointArgs {
    /// Environment steps between checkpoints, instead of the file's `checkpoint.every_steps`
    /// (0 = only when stopped by SIGTERM/SIGINT).
    #[arg(long)]
    pub(crate) checkpoint_every_steps: Option<usize>,
}

/// Threads inside each cell.
#[derive(Debug, clap::Args)]
pub(crate) struct ThreadArgs {
    /// Threads inside each cell, instead of the file's `run.threads_per_cell` (default 1):
    /// CERL's four learners train side by side, the EA's fitness episodes run side by side.
    /// Results are byte-identical for any count.
    #[arg(long, value_parser = threads_per_cell)]
    pub(crate) threads_per_cell: Option<usize>,
}

/// A thread count from 1 to the maximum a cell may use.
pub(crate) fn threads_per_cell(text: &str) -> Result<usize, String> {
    let threads: usize = text.parse().map_err(|_| format!("{text:?} is not a whole number"))?;
    harness::experiment::check_threads_per_cell(threads).map_err(|e| e.to_string())?;
    Ok(threads)
}

#[derive(Debug, clap::Args)]
pub(crate) struct SubmitArgs {
    #[command(flatten)]
    pub(crate) experiment: ExperimentArgs,
    /// Submit to SLURM (the one cluster executor).
    #[arg(long, required = true)]
    pub(crate) slurm: bool,
    /// Results folder; must be on a filesystem every compute node sees.
    #[arg(long, default_value = "runs")]
    pub(crate) out: PathBuf,
    /// SLURM partition.
    #[arg(long)]
    pub(crate) partition: Option<String>,
    /// Time limit per cell (HH:MM:SS).
    #[arg(long)]
    pub(crate) time: Option<String>,
    /// Memory per cell (e.g. 4G).
    #[arg(long)]
    pub(crate) mem: Option<String>,
    /// Threads per cell, and so SLURM's `--cpus-per-task` (default: the file's
    /// `run.threads_per_cell`, else 1).
    #[command(flatten)]
    pub(crate) threads: ThreadArgs,
    /// At most this many cells at once.
    #[arg(long)]
    pub(crate) max_parallel: Option<usize>,
    /// An extra #SBATCH line (repeatable): --sbatch-arg=--account=lab
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) sbatch_arg: Vec<String>,
    /// Print the scripts instead of submitting them.
    #[arg(long)]
    pub(crate) dry_run: bool,
}

#[derive(Debug, clap::Args)]
pub(crate) struct TrainArgs {
    /// Task: hopper, walker2d, halfcheetah, ant, humanoid, swimmer.
    #[arg(long)]
    pub(crate) task: String,
    /// Method: td3, sac, ea, cerl, c2hrl, c2hrl-hm, c2hrl-gc.
    #[arg(long)]
    pub(crate) method: String,
    /// Hyper-parameter preset (td3: paper2018, repo2019, repo2023; sac: spinup2018, spinup2020).
    #[arg(long)]
    pub(crate) preset: Option<String>,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Environment-step budget (an experiment file's `total_steps`).
    #[arg(long, default_value_t = 1_000_000)]
    pub(crate) total_steps: usize,
    /// Evaluate every this many environment steps, and at 0 and at the end (`eval.freq_steps`).
    #[arg(long, default_value_t = 10_000)]
    pub(crate) eval_freq_steps: usize,
    /// Deterministic episodes per evaluation.
    #[arg(long, default_value_t = 5)]
    pub(crate) eval_episodes: usize,
    /// C2HRL only: iteration length T in environment steps (default 10,000).
    #[arg(long)]
    pub(crate) iteration_steps: Option<usize>,
    /// Write the run's results into this folder, as `run` writes a cell: curve.parquet, the
    /// method's log (C2HRL: iterations.parquet), meta.json and DONE.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Threads inside the cell (CERL's learners, the EA's fitness episodes); results do not depend on it.
    #[arg(long, default_value_t = 1, value_parser = threads_per_cell)]
    pub(crate) threads_per_cell: usize,
}

#[derive(Debug, Subcommand)]
pub(crate) enum CurvesCommand {
    /// Final and best evaluation of each curve, and their mean ± std (ddof 0) over the files.
    Summary {
        /// Cell folders or curve.parquet files (one run each), as `run` and `train --out` write them.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum EnvCommand {
    /// List the tasks with their dimensions, action bounds and dt.
    List,
    /// Replay Gymnasium reference rollouts and compare every column.
    Conformance {
        /// A folder with manifest.json and NAME.init.csv / NAME.steps.csv files.
        #[arg(default_value = "tests/data/conformance")]
        dir: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum BenchCommand {
    /// Task-layer steps/s against a bare `mj_step` loop on the same model.
    Env {
        /// One task (default: all six).
        #[arg(long)]
        task: Option<String>,
        /// Environment steps per trial.
        #[arg(long, default_value_t = 10_000)]
        steps: usize,
        /// Interleaved trials (medians are reported).
        #[arg(long, default_value_t = 5)]
        trials: usize,
    },
    /// A paper-scale checkpoint (TD3, full 1M replay memory) written and read here, against
    /// the training time between two checkpoints.
    Checkpoint {
        /// One task (default: all six).
        #[arg(long)]
        task: Option<String>,
        /// Transitions in the replay memory (the paper's capacity by default).
        #[arg(long, default_value_t = 1_000_000)]
        transitions: usize,
        /// Checkpoint interval whose cost is reported (default: `checkpoint.every_steps`'s).
        #[arg(long)]
        checkpoint_every_steps: Option<usize>,
        /// Write and read trials (medians are reported).
        #[arg(long, default_value_t = 3)]
        trials: usize,
        /// Where to write (the disk the results go to; a temporary folder inside it).
        #[arg(long, default_value = ".")]
        dir: PathBuf,
    },
    /// A short cell's wall time on each thread count, against one thread, with a check that
    /// the learning curves are identical; and, for each count k above one, k independent
    /// one-thread copies run at once, the most this machine gives k workers.
    Cell {
        /// Method: td3, sac, ea, cerl, c2hrl, c2hrl-hm, c2hrl-gc.
        #[arg(long)]
        method: String,
        /// Task.
        #[arg(long, default_value = "hopper")]
        task: String,
        /// Environment steps of the cell (CERL trains from its burn-in, 2,560 frames, on).
        #[arg(long, default_value_t = 5_000)]
        steps: usize,
        /// Thread counts to time, the first being the reference: `1,2`.
        #[arg(long, default_value = "1,2", value_delimiter = ',', value_parser = threads_per_cell)]
        threads: Vec<usize>,
        /// Interleaved trials (medians are reported).
        #[arg(long, default_value_t = 1)]
        trials: usize,
        /// Episodes per evaluation (Table 2's protocol: 5).
        #[arg(long, default_value_t = 1)]
        eval_episodes: usize,
        /// Evaluate every this many environment steps besides the start and the end
        /// (Table 2's protocol: 10000); without it, only at the start and the end, so that
        /// the time is the cell's own work.
        #[arg(long)]
        eval_every: Option<usize>,
    },
    /// Gradient updates/s and the GFLOP/s they imply, against this CPU's GEMM rate.
    Learner {
        /// Method: td3 or sac (gradient updates), cerl (one of its four learners), or c2hrl
        /// (its overhead over its running TD3 member).
        #[arg(long)]
        method: String,
        /// Preset (default: the method's default).
        #[arg(long)]
        preset: Option<String>,
        /// Task whose dimensions the networks get.
        #[arg(long, default_value = "hopper")]
        task: String,
        /// Gradient iterations (and training-loop steps) per trial.
        #[arg(long, default_value_t = 500)]
        updates: usize,
        /// Interleaved trials (medians are reported).
        #[arg(long, default_value_t = 5)]
        trials: usize,
        /// Print the medians as one JSON object instead of the table (what `just bench-peers`
        /// reads).
        #[arg(long)]
        json: bool,
    },
}
