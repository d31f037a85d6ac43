//! One function per subcommand: call the harness, print the result.

use std::path::Path;
use std::process::ExitCode;
use std::str::FromStr;

use std::time::Instant;

use algorithms::env::Env;
use algorithms::evaluation::EvalConfig;
use algorithms::methods::MethodName;
use algorithms::methods::c2hrl::IterationRecord;
use anyhow::{Context, Result};
use harness::progress::ProgressObserver;
use harness::tasks::{self, TaskId, TaskOptions};
use harness::train::{self, TrainSpec};
use harness::{assets, bench, conformance, mujoco};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn demo(episodes: usize, seed: u64) -> Result<ExitCode> {
    println!(
        "MuJoCo {} · models from {}",
        mujoco::version_string(mujoco::library_version()),
        assets::assets_dir().display()
    );
    println!(
        "{:<12} {:>4} {:>4} {:>7} {:>7} {:>10}  warnings",
        "task", "obs", "act", "episode", "steps", "return"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for task in TaskId::ALL {
        let mut env = tasks::make(task, TaskOptions::default())?;
        let bounds = env.action_bounds().clone();
        let mut action = vec![0.0; env.action_dim()];
        for episode in 0..episodes {
            env.reset(&mut rng)?;
            let (mut steps, mut total) = (0, 0.0);
            loop {
                for (a, (lo, hi)) in action.iter_mut().zip(bounds.low.iter().zip(&bounds.high)) {
                    *a = rng.random_range(*lo..*hi);
                }
                let outcome = env.step(&action)?;
                steps += 1;
                total += outcome.reward;
                if outcome.done() {
                    break;
                }
            }
            let warnings = env.warnings();
            let warnings = if warnings.is_empty() { "none".to_owned() } else { warnings.join("; ") };
            println!(
                "{:<12} {:>4} {:>4} {:>7} {:>7} {:>10.2}  {warnings}",
                task.name(),
                env.observation_dim(),
                env.action_dim(),
                episode,
                steps,
                total
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn train(args: &crate::TrainArgs) -> Result<ExitCode> {
    let spec = TrainSpec {
        task: TaskId::from_str(&args.task)?,
        method: MethodName::from_str(&args.method).map_err(anyhow::Error::msg)?,
        preset: args.preset.clone(),
        seed: args.seed,
        total_steps: args.steps,
        eval: EvalConfig {
            episodes: args.eval_episodes,
            freq_steps: args.eval_every,
            ..EvalConfig::default()
        },
        iteration_steps: args.iteration_steps,
        step_scale: train::StepScale::FULL,
        overrides: harness::overrides::MethodOverrides::default(),
    };
    let label = format!("{} {} seed {}", spec.task, spec.method, spec.seed);
    println!(
        "{label}: {} environment steps, {} evaluation episodes every {} steps",
        spec.total_steps, spec.eval.episodes, spec.eval.freq_steps
    );
    let mut observer = ProgressObserver::new(&label, spec.total_steps);
    let start = Instant::now();
    let result = train::train(&spec, &mut observer);
    observer.finish();
    let result = result?;
    let seconds = start.elapsed().as_secs_f64();
    println!("{:>10} {:>12}", "env steps", "eval return");
    for point in &result.curve {
        println!("{:>10} {:>12.2}", point.env_steps, point.mean_return);
    }
    if !result.iterations.is_empty() {
        print_step_shares(&result.iterations);
    }
    println!(
        "{seconds:.1} s, {:.0} env steps/s (training and evaluation)",
        spec.total_steps as f64 / seconds
    );
    if let Some(path) = &args.out {
        harness::curve_file::write_curve_csv(path, &result.curve)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("curve written to {}", path.display());
        if !result.iterations.is_empty() {
            let log = path.with_extension("iterations.csv");
            harness::curve_file::write_iterations_csv(&log, &result.iterations)
                .with_context(|| format!("writing {}", log.display()))?;
            println!("iteration log written to {}", log.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Each agent's share of the environment steps (Table 3's statistic, D-25).
fn print_step_shares(iterations: &[IterationRecord]) {
    let total: usize = iterations.iter().map(|r| r.steps).sum();
    let mut agents: Vec<(usize, &str)> =
        iterations.iter().map(|r| (r.agent, r.agent_name.as_str())).collect();
    agents.sort_unstable();
    agents.dedup();
    let shares: Vec<String> = agents
        .iter()
        .map(|&(index, name)| {
            let steps: usize = iterations.iter().filter(|r| r.agent == index).map(|r| r.steps).sum();
            let runs = iterations.iter().filter(|r| r.agent == index).count();
            format!("{name} {:.2} ({runs} iterations)", steps as f64 / total as f64)
        })
        .collect();
    println!("step share: {}", shares.join(", "));
}

pub fn env_list() -> Result<ExitCode> {
    println!(
        "{:<12} {:<15} {:>4} {:>4} {:>4} {:>4} {:>6} {:>10}  action bounds",
        "task", "gymnasium id", "obs", "act", "nq", "nv", "skip", "dt"
    );
    for task in TaskId::ALL {
        let env = tasks::make(task, TaskOptions::default())?;
        let spec = env.spec();
        let bounds = env.action_bounds();
        let symmetric = bounds
            .low
            .iter()
            .zip(&bounds.high)
            .all(|(l, h)| (l + h).abs() < f64::EPSILON && (h - bounds.high[0]).abs() < f64::EPSILON);
        let bounds_text = if symmetric {
            // The bounds are float32 in Gymnasium (a Box); print them as such.
            format!("[{}, {}]^{}", bounds.low[0] as f32, bounds.high[0] as f32, env.action_dim())
        } else {
            format!("low {:?} high {:?}", bounds.low, bounds.high)
        };
        println!(
            "{:<12} {:<15} {:>4} {:>4} {:>4} {:>4} {:>6} {:>10}  {bounds_text}",
            spec.name,
            spec.gym_id,
            env.observation_dim(),
            env.action_dim(),
            env.qpos().len(),
            env.qvel().len(),
            spec.frame_skip,
            env.dt()
        );
    }
    println!(
        "ant with use_contact_forces: obs {}",
        tasks::make(TaskId::Ant, TaskOptions { use_contact_forces: true, ..TaskOptions::default() })?
            .observation_dim()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn env_conformance(dir: &Path) -> Result<ExitCode> {
    let reports = conformance::check_folder(dir, &assets::assets_dir())
        .with_context(|| format!("conformance check of {}", dir.display()))?;
    println!(
        "max relative error per column group (tolerance: state {:e}, rewards {:e}, flags exact)",
        conformance::STATE_TOLERANCE,
        conformance::REWARD_TOLERANCE
    );
    println!("{}", conformance::VariantReport::header());
    for report in &reports {
        println!("{report}");
    }
    let failed = reports.iter().filter(|r| !r.passed()).count();
    println!(
        "{} variants, {} steps: {} passed, {} failed",
        reports.len(),
        reports.iter().map(|r| r.steps_checked).sum::<usize>(),
        reports.len() - failed,
        failed
    );
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn bench_env(task: Option<&str>, steps: usize, trials: usize) -> Result<ExitCode> {
    anyhow::ensure!(steps > 0 && trials > 0, "--steps and --trials must be positive");
    let tasks = match task {
        Some(name) => vec![TaskId::from_str(name)?],
        None => TaskId::ALL.to_vec(),
    };
    println!("{steps} random-action steps per trial, {trials} interleaved trials, medians");
    println!("{:<12} {:>14} {:>14} {:>7} {:>9}", "task", "task steps/s", "bare steps/s", "ratio", "episodes");
    for task in tasks {
        let mut env = tasks::make(task, TaskOptions::default())?;
        let result = bench::env::bench_env(&mut env, steps, trials, 0)?;
        println!(
            "{:<12} {:>14.0} {:>14.0} {:>7.3} {:>9}",
            result.task,
            result.task_steps_per_sec,
            result.bare_steps_per_sec,
            result.ratio(),
            result.episodes
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn bench_checkpoint(
    task: Option<&str>,
    transitions: usize,
    every: Option<usize>,
    trials: usize,
    dir: &Path,
) -> Result<ExitCode> {
    anyhow::ensure!(transitions > 0 && trials > 0, "--transitions and --trials must be positive");
    let every = every.unwrap_or(harness::checkpoint::DEFAULT_EVERY_STEPS);
    anyhow::ensure!(every > 0, "--every must be positive");
    let tasks = match task {
        Some(name) => vec![TaskId::from_str(name)?],
        None => TaskId::ALL.to_vec(),
    };
    let scratch = tempfile::tempdir_in(dir).with_context(|| format!("cannot write in {}", dir.display()))?;
    println!(
        "TD3 checkpoint with {transitions} transitions in memory, written to {} ({trials} trials, medians); \
         cost = write time / training time of {every} steps",
        dir.display()
    );
    println!(
        "{:<12} {:>9} {:>9} {:>8} {:>8} {:>9} {:>11} {:>11}",
        "task", "size MB", "B/trans.", "write s", "read s", "write MB/s", "train st/s", "cost full"
    );
    for task in tasks {
        let r = harness::bench::checkpoint::bench_checkpoint(task, transitions, trials, scratch.path())?;
        println!(
            "{:<12} {:>9.1} {:>9.0} {:>8.2} {:>8.2} {:>9.0} {:>11.0} {:>10.2}%",
            task.name(),
            r.bytes as f64 / 1e6,
            r.bytes_per_transition(),
            r.write_seconds,
            r.read_seconds,
            r.bytes as f64 / 1e6 / r.write_seconds,
            r.train_steps_per_sec,
            100.0 * r.cost_at_full_memory(every)
        );
    }
    println!("(cost full: with the memory full, at the end of a run; over a run from empty, about half)");
    Ok(ExitCode::SUCCESS)
}

pub fn bench_learner(
    method: &str,
    preset: Option<&str>,
    task: &str,
    updates: usize,
    trials: usize,
) -> Result<ExitCode> {
    anyhow::ensure!(updates > 0 && trials > 0, "--updates and --trials must be positive");
    let method = MethodName::from_str(method).map_err(anyhow::Error::msg)?;
    let task = TaskId::from_str(task)?;
    if method.c2hrl_variant().is_some() {
        let r = bench::learner::bench_pool_overhead(task, updates, trials)?;
        println!(
            "{method} on {task}: {updates} steps per trial with its TD3 member running, {trials} interleaved trials, medians"
        );
        println!("  standalone td3:          {:>7.1} env steps/s", r.standalone_steps_per_sec);
        println!(
            "  {method} (td3 running): {:>7.1} env steps/s, overhead {:+.1}%",
            r.pool_steps_per_sec,
            100.0 * r.overhead()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let r = bench::learner::bench_learner(method, preset, task, updates, trials)?;
    println!(
        "{} {} on {task} ({updates} updates per trial, {trials} interleaved trials, medians)",
        r.method, r.preset
    );
    println!("  GEMM 256x256x256 f32, one thread: {:>7.1} GFLOP/s", r.gemm_gflops);
    println!(
        "  gradient updates:                 {:>7.1} updates/s x {:.3} GFLOP = {:.1} GFLOP/s, ratio to GEMM {:.2}",
        r.updates_per_sec,
        r.gflop_per_update,
        r.update_gflops(),
        r.ratio()
    );
    println!(
        "  training loop (act, step, store, train on its schedule): {:.1} env steps/s",
        r.env_steps_per_sec
    );
    if method == MethodName::Cerl {
        // CERL's four learners each take one gradient iteration per env step (§10.4).
        let learners = 4.0;
        println!(
            "  CERL runs {learners} such learners, one update each per env step: {:.1} ms of updates per env step ({:.1} env steps/s at most)",
            1e3 * learners / r.updates_per_sec,
            r.updates_per_sec / learners
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn curves_summary(files: &[std::path::PathBuf]) -> Result<ExitCode> {
    let mut finals = Vec::new();
    let mut bests = Vec::new();
    println!("{:<50} {:>10} {:>12} {:>12}", "curve", "env steps", "final eval", "best eval");
    for path in files {
        let curve = harness::curve_file::read_curve_csv(path).map_err(anyhow::Error::msg)?;
        let last = curve.last().with_context(|| format!("{} has no evaluations", path.display()))?;
        // The best over the curve excludes the untrained evaluation at step 0 (§8).
        let best =
            curve.iter().filter(|p| p.env_steps > 0).map(|p| p.mean_return).fold(f64::NEG_INFINITY, f64::max);
        println!("{:<50} {:>10} {:>12.1} {:>12.1}", path.display(), last.env_steps, last.mean_return, best);
        finals.push(last.mean_return);
        bests.push(best);
    }
    let (final_mean, final_std) = mean_std(&finals);
    let (best_mean, best_std) = mean_std(&bests);
    println!(
        "{} runs: final {final_mean:.1} ± {final_std:.1}, best {best_mean:.1} ± {best_std:.1} (mean ± std, ddof 0)",
        files.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// Mean and population standard deviation (ddof 0, spec/ALGORITHMS.md D-27).
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

pub fn validate(file: &Path, profile: &str, list_cells: bool) -> Result<ExitCode> {
    let e = harness::config::Experiment::load(file, profile)?;
    let tasks: Vec<String> = e.tasks().iter().map(ToString::to_string).collect();
    let methods: Vec<String> = e.methods().iter().map(ToString::to_string).collect();
    let seeds: Vec<String> = e.seeds().iter().map(ToString::to_string).collect();
    println!("{}: experiment {:?} is valid", file.display(), e.name);
    println!("  {}", e.scaling_summary());
    println!(
        "  {} cells = {} tasks ({}) × {} methods ({}) × {} seeds ({})",
        e.cells.len(),
        tasks.len(),
        tasks.join(", "),
        methods.len(),
        methods.join(", "),
        seeds.len(),
        seeds.join(", ")
    );
    println!("  {} environment steps in all", e.cells.len() * e.total_steps);
    if list_cells {
        for (k, c) in e.cells.iter().enumerate() {
            println!("  cell {k:>4}: {} {} seed {}", c.task, c.method, c.seed);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Which cells `run` runs, and how often they checkpoint.
#[derive(Debug, Default)]
pub struct Cells<'a> {
    pub only: Option<&'a str>,
    pub seeds: Option<&'a str>,
    pub checkpoint_every: Option<usize>,
}

/// The exit status of a run stopped by SIGTERM/SIGINT after checkpointing: EX_TEMPFAIL
/// (sysexits.h), "try again later" — rerunning the same command resumes.
const INTERRUPTED: u8 = 75;

pub fn run(
    file: &Path,
    profile: &str,
    jobs: Option<usize>,
    out: &Path,
    force: bool,
    cells: &Cells<'_>,
) -> Result<ExitCode> {
    let mut experiment = harness::config::Experiment::load(file, profile)?;
    experiment.select(cells.only, cells.seeds)?;
    if let Some(every) = cells.checkpoint_every {
        experiment.checkpoint_every = every;
    }
    harness::checkpoint::signals::install().context("cannot install the SIGTERM/SIGINT handlers")?;
    let jobs = jobs.unwrap_or_else(default_jobs);
    println!(
        "{}: {} cells, {} workers, results in {}",
        experiment.name,
        experiment.cells.len(),
        jobs,
        out.display()
    );
    println!("  {}", experiment.scaling_summary());
    let options = harness::grid::RunOptions { jobs, out: out.to_owned(), force };
    let summary = harness::grid::run_experiment(&experiment, &options)?;
    println!(
        "{} cells ran, {} were already complete, {} failed",
        summary.ran,
        summary.skipped,
        summary.failed.len()
    );
    for (cell, reason) in &summary.failed {
        println!("  FAILED {} {} seed {}: {reason}", cell.task, cell.method, cell.seed);
    }
    if !summary.interrupted.is_empty() || summary.not_started > 0 {
        println!(
            "stopped by a signal: {} cells checkpointed, {} not started; rerun the same command to resume",
            summary.interrupted.len(),
            summary.not_started
        );
        for (cell, steps) in &summary.interrupted {
            println!("  interrupted {} {} seed {} at step {steps}", cell.task, cell.method, cell.seed);
        }
        return Ok(ExitCode::from(INTERRUPTED));
    }
    Ok(if summary.failed.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn submit(args: &crate::SubmitArgs) -> Result<ExitCode> {
    use harness::slurm::{self, ScriptPaths, SlurmOptions};
    let experiment = harness::config::Experiment::load(&args.experiment.file, &args.experiment.profile)?;
    let (pending, _) = harness::grid::pending_cells(&experiment, &args.out, false)?;
    let indices: Vec<usize> =
        experiment.cells.iter().enumerate().filter(|(_, c)| pending.contains(c)).map(|(k, _)| k).collect();
    if indices.is_empty() {
        println!("{}: every cell is complete; nothing to submit", experiment.results_name);
        return Ok(ExitCode::SUCCESS);
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let out = std::fs::canonicalize(&args.out)?;
    if let Some(warning) = slurm::shared_filesystem_warning(&out) {
        eprintln!("{warning}");
    }
    let paths = ScriptPaths {
        binary: std::env::current_exe().context("cannot locate this c2hrl binary")?,
        experiment: std::fs::canonicalize(&args.experiment.file)?,
        slurm_dir: out.join(&experiment.results_name).join("slurm"),
        out,
        assets: std::fs::canonicalize(harness::assets::assets_dir())
            .context("cannot find the MuJoCo models; run `just setup`")?,
    };
    let options = SlurmOptions {
        partition: args.partition.clone(),
        time: args.time.clone(),
        mem: args.mem.clone(),
        cpus_per_task: args.cpus_per_task,
        max_parallel: args.max_parallel,
        sbatch_args: args.sbatch_arg.clone(),
    };
    let cells = slurm::array_script(&experiment, &paths, &indices, &options);
    let report = slurm::report_script(&experiment, &paths, &options);
    if args.dry_run {
        println!("{cells}\n{report}");
        return Ok(ExitCode::SUCCESS);
    }
    if !slurm::sbatch_available() {
        return Err(slurm::SlurmError::NoSbatch.into());
    }
    let (cells_path, report_path) =
        (paths.slurm_dir.join("cells.sbatch"), paths.slurm_dir.join("report.sbatch"));
    slurm::write_script(&cells_path, &cells)?;
    slurm::write_script(&report_path, &report)?;
    let array = slurm::sbatch(&cells_path, &[])?;
    let after = slurm::sbatch(&report_path, &[format!("--dependency=afterany:{array}")])?;
    println!(
        "{}: submitted {} cells as job array {array} and the report as job {after}; logs in {}",
        experiment.results_name,
        indices.len(),
        paths.slurm_dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn run_cell(
    file: &Path,
    profile: &str,
    index: usize,
    out: &Path,
    force: bool,
    checkpoint_every: Option<usize>,
) -> Result<ExitCode> {
    use harness::grid::CellOutcome;
    let mut experiment = harness::config::Experiment::load(file, profile)?;
    if let Some(every) = checkpoint_every {
        experiment.checkpoint_every = every;
    }
    harness::checkpoint::signals::install().context("cannot install the SIGTERM/SIGINT handlers")?;
    let outcome = harness::grid::run_one(&experiment, index, out, force)?;
    let cell = experiment.cells[index];
    let label = format!(
        "{} cell {index} ({} {} seed {})",
        experiment.results_name, cell.task, cell.method, cell.seed
    );
    Ok(match outcome {
        CellOutcome::AlreadyComplete => {
            println!("{label}: already complete");
            ExitCode::SUCCESS
        }
        CellOutcome::Ran => {
            println!("{label}: done");
            ExitCode::SUCCESS
        }
        CellOutcome::Failed(reason) => {
            println!("{label}: FAILED: {reason}");
            ExitCode::FAILURE
        }
        CellOutcome::Interrupted(steps) => {
            println!("{label}: stopped by a signal; checkpoint at step {steps}, rerun to resume");
            ExitCode::from(INTERRUPTED)
        }
    })
}

pub fn status(file: &Path, profile: &str, out: &Path, jobs: Option<usize>) -> Result<ExitCode> {
    let experiment = harness::config::Experiment::load(file, profile)?;
    let gathered = harness::results::gather(&experiment, out).map_err(anyhow::Error::msg)?;
    let report = harness::status::StatusReport::from_cells(&gathered.cells)?;
    println!("{} ({} profile) in {}", experiment.name, experiment.profile, out.display());
    print!("{}", report.render(jobs.unwrap_or_else(default_jobs)));
    if let Some(queued) = harness::slurm::queued_cells(&format!("c2hrl-{}", experiment.results_name)) {
        for (index, state) in queued {
            if let Some(c) = experiment.cells.get(index) {
                println!("  SLURM {state:<9} cell {index}: {} {} seed {}", c.task, c.method, c.seed);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn report(file: &Path, profile: &str, out: &Path, dir: Option<&Path>) -> Result<ExitCode> {
    let experiment = harness::config::Experiment::load(file, profile)?;
    let dir = dir.map_or_else(|| Path::new("reports").join(&experiment.results_name), Path::to_owned);
    let summary = harness::report::render(&experiment, out, &dir).map_err(anyhow::Error::msg)?;
    let tables: Vec<String> = summary.tables.iter().map(ToString::to_string).collect();
    println!(
        "report of {} in {}: {} ({} figures), from {} of {} cells",
        experiment.results_name,
        summary.dir.display(),
        tables.join(", "),
        summary.figures.len(),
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

pub fn regression(
    file: &Path,
    golden: &Path,
    profile: &str,
    jobs: Option<usize>,
    out: Option<&Path>,
    update: bool,
) -> Result<ExitCode> {
    let experiment = harness::config::Experiment::load(file, profile)?;
    let scratch = tempfile::tempdir().context("cannot create a temporary results folder")?;
    let out = out.unwrap_or(scratch.path());
    println!(
        "{}: {} cells; {}",
        experiment.results_name,
        experiment.cells.len(),
        experiment.scaling_summary()
    );
    let options = harness::grid::RunOptions {
        jobs: jobs.unwrap_or_else(default_jobs),
        out: out.to_owned(),
        force: false,
    };
    let summary = harness::grid::run_experiment(&experiment, &options)?;
    for (cell, reason) in &summary.failed {
        println!("  FAILED {} {} seed {}: {reason}", cell.task, cell.method, cell.seed);
    }
    anyhow::ensure!(summary.failed.is_empty(), "{} cells failed; nothing to compare", summary.failed.len());
    let gathered = harness::results::gather(&experiment, out).map_err(anyhow::Error::msg)?;
    let runs = harness::report::runs::Runs::from_gathered(&gathered)?;
    let now = harness::regression::records(&runs);
    if update {
        std::fs::write(golden, harness::regression::golden_text(&now)?)
            .with_context(|| format!("cannot write {}", golden.display()))?;
        println!(
            "wrote {} records to {}; say in the commit why the numbers moved",
            now.len(),
            golden.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let text = std::fs::read_to_string(golden).with_context(|| {
        format!("cannot read the golden file {} (create it with --update)", golden.display())
    })?;
    let expected =
        harness::regression::parse_golden(&text).map_err(|e| anyhow::anyhow!("{}: {e}", golden.display()))?;
    match harness::regression::compare(&expected, &now) {
        Ok(()) => {
            println!("regression check passed: {} records equal {} to the bit", now.len(), golden.display());
            Ok(ExitCode::SUCCESS)
        }
        Err(difference) => {
            println!(
                "REGRESSION: results differ from {}
  {difference}",
                golden.display()
            );
            Ok(ExitCode::FAILURE)
        }
    }
}

/// Cells in parallel unless told otherwise: one per core.
fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}
