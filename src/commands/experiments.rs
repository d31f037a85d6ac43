//! The subcommands that work on an experiment file: validate, run, run-cell, submit, status,
//! report and regression. Each calls the harness and prints what comes back.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use harness::experiment::Experiment;
use harness::run::estimate;
use harness::run::grid::{CellEnd, RunOptions};

/// The exit status of a run stopped by SIGTERM/SIGINT after checkpointing: EX_TEMPFAIL
/// (sysexits.h), "try again later" — rerunning the same command resumes.
const INTERRUPTED: u8 = 75;

/// The exit status of `regression` against a golden file of another platform class:
/// EX_CONFIG (sysexits.h), not a failure of the code.
const OTHER_PLATFORM: u8 = 78;

/// The exit status of `run-cell` on a cell another process is running: EX_UNAVAILABLE
/// (sysexits.h); that process finishes it, or a rerun takes it over if it dies.
const CLAIMED_ELSEWHERE: u8 = 69;

/// Cells in parallel unless told otherwise: one per core.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

/// Cells in parallel unless told otherwise when each has `threads` threads: as many as the
/// cores hold, at least one.
fn default_jobs_for(threads: usize) -> usize {
    (default_jobs() / threads.max(1)).max(1)
}

/// Warns when `jobs` cells of `threads` threads each want more cores than this machine has:
/// they then share cores, and every wall time stretches.
fn warn_if_oversubscribed(jobs: usize, threads: usize) {
    let cores = default_jobs();
    if jobs * threads > cores {
        eprintln!(
            "warning: {jobs} workers of {threads} threads each need {} cores and this machine has {cores}; \
             cells will share cores (times here assume they do not): use --jobs {}",
            jobs * threads,
            default_jobs_for(threads)
        );
    }
}

pub fn validate(file: &Path, profile: &str, list_cells: bool) -> Result<ExitCode> {
    let e = Experiment::load(file, profile)?;
    let tasks: Vec<String> = e.tasks().iter().map(ToString::to_string).collect();
    let methods: Vec<String> = e.variant_names().iter().map(ToString::to_string).collect();
    let kind = if e.variants.iter().all(harness::experiment::VariantSpec::is_plain) {
        "methods"
    } else {
        "configurations"
    };
    let seeds: Vec<String> = e.seeds().iter().map(ToString::to_string).collect();
    println!("{}: experiment {:?} is valid", file.display(), e.name);
    for warning in &e.warnings {
        println!("  warning: {warning}");
    }
    println!("  {}", e.scaling_summary());
    println!(
        "  {} cells = {} tasks ({}) × {} {kind} ({}) × {} seeds ({})",
        e.cells.len(),
        tasks.len(),
        tasks.join(", "),
        methods.len(),
        methods.join(", "),
        seeds.len(),
        seeds.join(", ")
    );
    for v in e.variants.iter().filter(|v| !v.is_plain()) {
        let keys = harness::experiment::variants::dotted(&v.overrides);
        println!(
            "  {} ({}): {}",
            v.name,
            v.method,
            if keys.is_empty() { "as the experiment".into() } else { keys.join(", ") }
        );
    }
    println!("  {} environment steps in all", e.cells.len() * e.total_steps);
    if list_cells {
        for (k, c) in e.cells.iter().enumerate() {
            println!("  cell {k:>4}: {c}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Which cells `run` runs, how often they checkpoint and on how many threads each.
#[derive(Debug, Default)]
pub struct Cells<'a> {
    pub only: Option<&'a str>,
    pub seeds: Option<&'a str>,
    pub checkpoint_every_steps: Option<usize>,
    pub threads_per_cell: Option<usize>,
}

impl Cells<'_> {
    /// The command line's execution settings, over the file's.
    fn apply_to(&self, experiment: &mut Experiment) {
        if let Some(every) = self.checkpoint_every_steps {
            experiment.checkpoint_every = every;
        }
        experiment.override_threads_per_cell(self.threads_per_cell);
    }
}

/// The exit status of a run that did not start because its estimate needs `--yes`.
const NEEDS_CONSENT: u8 = 3;

pub fn run(
    file: &Path,
    profile: &str,
    jobs: Option<usize>,
    out: &Path,
    (force, yes): (bool, bool),
    cells: &Cells<'_>,
) -> Result<ExitCode> {
    let mut experiment = Experiment::load(file, profile)?;
    experiment.select(cells.only, cells.seeds)?;
    cells.apply_to(&mut experiment);
    for warning in &experiment.warnings {
        eprintln!("warning: {warning}");
    }
    harness::run::checkpoint::signals::install().context("cannot install the SIGTERM/SIGINT handlers")?;
    let jobs = jobs.unwrap_or_else(|| default_jobs_for(experiment.threads_per_cell));
    warn_if_oversubscribed(jobs, experiment.threads_per_cell);
    println!(
        "{}: {} cells, {jobs} worker{}{}, results in {}",
        experiment.name,
        experiment.cells.len(),
        if jobs == 1 { "" } else { "s" },
        match experiment.threads_per_cell {
            1 => String::new(),
            k => format!(" of {k} threads each"),
        },
        out.display()
    );
    println!("  {}", experiment.scaling_summary());
    if !estimate_allows(&experiment, file, out, jobs, yes)? {
        return Ok(ExitCode::from(NEEDS_CONSENT));
    }
    let options = RunOptions { jobs, out: out.to_owned(), force };
    let summary = harness::run::grid::run_experiment(&experiment, &options)?;
    println!(
        "{} cells ran, {} were already complete, {} failed",
        summary.ran,
        summary.skipped,
        summary.failed.len()
    );
    for (cell, reason) in &summary.failed {
        println!("  FAILED {cell}: {reason}");
    }
    if !summary.interrupted.is_empty() || summary.not_started > 0 {
        println!(
            "stopped by a signal: {} cells checkpointed, {} not started; rerun the same command to resume",
            summary.interrupted.len(),
            summary.not_started
        );
        for (cell, steps) in &summary.interrupted {
            println!("  interrupted {cell} at step {steps}");
        }
        return Ok(ExitCode::from(INTERRUPTED));
    }
    Ok(if summary.failed.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// Prints the estimate of what `experiment` has left in `out` (for runs large enough to need
/// one) and says whether to go on ([`estimate::gate`]), naming the cluster command when not.
fn estimate_allows(experiment: &Experiment, file: &Path, out: &Path, jobs: usize, yes: bool) -> Result<bool> {
    let (estimate, hours) = match estimate::gate(experiment, out, jobs, yes)? {
        estimate::Gate::Small => return Ok(true),
        estimate::Gate::Go(estimate) => {
            println!("{}", estimate.render(jobs, CLUSTER_CORES));
            return Ok(true);
        }
        estimate::Gate::TooLong { estimate, hours } => (estimate, hours),
    };
    println!("{}", estimate.render(jobs, CLUSTER_CORES));
    println!(
        "not starting: at up to {hours:.0} h of wall time on this machine's {jobs} worker{}, this run is meant for a cluster:\n  \
         c2hrl submit --slurm {} --profile {} --out {}\n\
         or a reduced profile here (`--profile NAME`, one of the file's [profiles]); to run it here anyway, add --yes",
        if jobs == 1 { "" } else { "s" },
        file.display(),
        experiment.profile,
        out.display(),
    );
    Ok(false)
}

/// The cluster size `run`'s estimate projects onto.
const CLUSTER_CORES: usize = 64;

/// `c2hrl estimate`: the projected cost of an experiment (or of what is left in `out`).
pub fn estimate(
    file: &Path,
    profile: &str,
    (jobs, threads_per_cell): (Option<usize>, Option<usize>),
    cluster_cores: usize,
    out: Option<&Path>,
) -> Result<ExitCode> {
    let mut experiment = Experiment::load(file, profile)?;
    experiment.override_threads_per_cell(threads_per_cell);
    let jobs = jobs.unwrap_or_else(|| default_jobs_for(experiment.threads_per_cell));
    warn_if_oversubscribed(jobs, experiment.threads_per_cell);
    println!(
        "{}: {} cells, profile {profile}{}",
        experiment.name,
        experiment.cells.len(),
        out.map_or(String::new(), |o| format!(", work left in {}", o.display()))
    );
    println!("  {}", experiment.scaling_summary());
    let estimate = estimate::estimate(&estimate::work_left(&experiment, out), experiment.threads_per_cell)?;
    println!("{}", estimate.render(jobs, cluster_cores.max(1)));
    Ok(ExitCode::SUCCESS)
}

pub fn submit(args: &crate::cli::SubmitArgs) -> Result<ExitCode> {
    use harness::run::slurm::SlurmOptions;
    use harness::run::slurm::submit::{self, Submission};
    let mut experiment = Experiment::load(&args.experiment.file, &args.experiment.profile)?;
    experiment.override_threads_per_cell(args.threads.threads_per_cell);
    let options = SlurmOptions {
        partition: args.partition.clone(),
        time: args.time.clone(),
        mem: args.mem.clone(),
        cpus_per_task: experiment.threads_per_cell,
        max_parallel: args.max_parallel,
        sbatch_args: args.sbatch_arg.clone(),
    };
    let binary = std::env::current_exe().context("cannot locate this c2hrl binary")?;
    let mut warn = |warning: String| eprintln!("{warning}");
    match submit::submit(&experiment, &args.out, &binary, &options, args.dry_run, &mut warn)? {
        Submission::NothingToDo => {
            println!("{}: every cell is complete; nothing to submit", experiment.results_name);
        }
        Submission::DryRun { scripts, commands } => {
            for (path, text) in scripts {
                println!("# {}\n{text}", path.display());
            }
            println!("# would run, in this order ({} is what the first prints):", submit::ARRAY_ID);
            for command in commands {
                println!("{command}");
            }
        }
        Submission::Submitted { cells, array_job, report_job, slurm_dir } => println!(
            "{}: submitted {cells} cells as job array {array_job} and the report as job {report_job}; logs in {}",
            experiment.results_name,
            slurm_dir.display()
        ),
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_cell(
    file: &Path,
    profile: &str,
    index: usize,
    out: &Path,
    force: bool,
    cells: &Cells<'_>,
) -> Result<ExitCode> {
    let mut experiment = Experiment::load(file, profile)?;
    cells.apply_to(&mut experiment);
    harness::run::checkpoint::signals::install().context("cannot install the SIGTERM/SIGINT handlers")?;
    let outcome = harness::run::grid::run_one(&experiment, index, out, force)?;
    let cell = &experiment.cells[index];
    let label = format!("{} cell {index} ({cell})", experiment.results_name);
    Ok(match outcome {
        CellEnd::AlreadyComplete => {
            println!("{label}: already complete");
            ExitCode::SUCCESS
        }
        CellEnd::Ran => {
            println!("{label}: done");
            ExitCode::SUCCESS
        }
        CellEnd::Failed(reason) => {
            println!("{label}: FAILED: {reason}");
            ExitCode::FAILURE
        }
        CellEnd::Interrupted(steps) => {
            println!("{label}: stopped by a signal; checkpoint at step {steps}, rerun to resume");
            ExitCode::from(INTERRUPTED)
        }
        CellEnd::NotStarted => {
            println!("{label}: not started, a stop was requested; rerun to start it");
            ExitCode::from(INTERRUPTED)
        }
        CellEnd::RunningElsewhere(holder) => {
            println!(
                "{label}: running elsewhere ({holder}); not run twice. Rerun after it ends to take it over if it did not finish"
            );
            ExitCode::from(CLAIMED_ELSEWHERE)
        }
    })
}

pub fn status(file: &Path, profile: &str, out: &Path, jobs: Option<usize>) -> Result<ExitCode> {
    let experiment = Experiment::load(file, profile)?;
    let gathered = harness::output::gather::gather(&experiment, out)?;
    let report = harness::output::status::StatusReport::from_cells(&gathered.cells)?;
    println!("{} ({} profile) in {}", experiment.name, experiment.profile, out.display());
    print!("{}", report.render(jobs.unwrap_or_else(default_jobs)));
    if let Some(queued) = harness::run::slurm::queued_cells(&format!("c2hrl-{}", experiment.results_name)) {
        for (index, state) in queued {
            if let Some(c) = experiment.cells.get(index) {
                println!("  SLURM {state:<9} cell {index}: {c}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn report(
    file: &Path,
    profile: &str,
    out: &Path,
    dir: Option<&Path>,
    allow_stale: bool,
) -> Result<ExitCode> {
    let experiment = Experiment::load(file, profile)?;
    let dir = dir.map_or_else(|| Path::new("reports").join(&experiment.results_name), Path::to_owned);
    let summary = harness::output::report::render(&experiment, out, &dir, allow_stale)?;
    let tables: Vec<String> = summary.tables.iter().map(ToString::to_string).collect();
    println!(
        "report of {} in {}: {} ({} figures, PNG and SVG), from {} of {} cells",
        experiment.results_name,
        summary.dir.display(),
        tables.join(", "),
        summary.figures.iter().filter(|f| f.extension().is_some_and(|e| e == "png")).count(),
        summary.complete_cells,
        summary.cells
    );
    if summary.complete_cells < summary.cells {
        println!(
            "  INCOMPLETE: {} cells have no result yet; the tables' captions list them",
            summary.cells - summary.complete_cells
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn export(
    file: &Path,
    profile: &str,
    out: &Path,
    format: harness::output::export::Format,
    to: Option<&Path>,
    allow_stale: bool,
) -> Result<ExitCode> {
    let experiment = Experiment::load(file, profile)?;
    let to = to.map_or_else(|| Path::new("exports").join(&experiment.results_name), Path::to_owned);
    let written = harness::output::export::export(&experiment, out, &to, format, allow_stale)?;
    println!(
        "{} ({} profile) from {} into {}:",
        experiment.name,
        experiment.profile,
        out.display(),
        to.display()
    );
    for frame in &written {
        println!("  {:<11} {:>8} rows  {}", frame.frame, frame.rows, frame.path.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn diagnostics(file: &Path, profile: &str, out: &Path, only: Option<&str>) -> Result<ExitCode> {
    let mut experiment = Experiment::load(file, profile)?;
    experiment.select(only, None)?;
    let cells = harness::output::diagnostics_summary::summarise(&experiment, out)?;
    if cells.is_empty() {
        println!(
            "no complete cell of {} in {} yet (`c2hrl status` shows where they stand)",
            experiment.results_name,
            out.display()
        );
    }
    for cell in &cells {
        print!("{}", cell.render());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn regression(
    file: &Path,
    golden: &Path,
    profile: &str,
    jobs: Option<usize>,
    out: Option<&Path>,
    update: bool,
) -> Result<ExitCode> {
    use harness::output::regression::{self, Outcome};
    let experiment = Experiment::load(file, profile)?;
    println!(
        "{}: {} cells; {}",
        experiment.results_name,
        experiment.cells.len(),
        experiment.scaling_summary()
    );
    Ok(match regression::check(&experiment, golden, jobs.unwrap_or_else(default_jobs), out, update)? {
        Outcome::Updated(records) => {
            println!(
                "wrote {records} records to {}; say in the commit why the numbers moved",
                golden.display()
            );
            ExitCode::SUCCESS
        }
        Outcome::Passed(records) => {
            println!("regression check passed: {records} records equal {} to the bit", golden.display());
            ExitCode::SUCCESS
        }
        Outcome::Differs(difference) => {
            println!("REGRESSION: results differ from {}\n  {difference}", golden.display());
            ExitCode::FAILURE
        }
        Outcome::OtherPlatform { golden: theirs, this } => {
            println!(
                "golden file of class {theirs}, this machine is class {this}: bits are not expected to match \
                 across classes, so nothing was compared ({}). Results are bit-identical within a class \
                 (README, \"Determinism\"); to check this machine against itself, write a golden file here \
                 with --update into another path.",
                golden.display()
            );
            ExitCode::from(OTHER_PLATFORM)
        }
    })
}
