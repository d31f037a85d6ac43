//! The subcommands that need no experiment file: demo, train, curves summary, env and bench.
//! Each calls the harness and prints what comes back.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;
use std::time::Instant;

use anyhow::{Context, Result};
use harness::experiment::command_line::OneCell;
use harness::experiment::{Experiment, MethodConfig};
use harness::run::bench;
use harness::world::tasks::{self, TaskId, TaskOptions};
use harness::world::{assets, conformance, mujoco};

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
    for e in harness::world::demo::random_episodes(episodes, seed)? {
        let warnings = if e.warnings.is_empty() { "none".to_owned() } else { e.warnings.join("; ") };
        println!(
            "{:<12} {:>4} {:>4} {:>7} {:>7} {:>10.2}  {warnings}",
            e.task.name(),
            e.obs_dim,
            e.action_dim,
            e.episode,
            e.steps,
            e.total_return
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn probe() -> Result<ExitCode> {
    println!("class {}", harness::world::platform::PlatformClass::this_machine());
    for line in harness::run::probe::run()? {
        println!("{} {}", line.part, line.sha256);
    }
    Ok(ExitCode::SUCCESS)
}

pub fn train(args: &crate::cli::TrainArgs) -> Result<ExitCode> {
    let mut experiment = Experiment::one_cell(&OneCell {
        task: &args.task,
        method: &args.method,
        preset: args.preset.as_deref(),
        seed: args.seed,
        total_steps: args.total_steps,
        eval_episodes: args.eval_episodes,
        eval_freq_steps: args.eval_freq_steps,
        iteration_steps: args.iteration_steps,
    })?;
    experiment.threads_per_cell = args.threads_per_cell;
    if args.out.is_none() {
        // Nothing outlives this process, so no checkpoint is worth writing (one of a
        // paper-scale Humanoid run is over a gigabyte).
        experiment.checkpoint_every = 0;
    }
    harness::run::checkpoint::signals::install().context("cannot install the SIGTERM/SIGINT handlers")?;
    let cell = &experiment.cells[0];
    let resolved = experiment.resolved(cell);
    let label = cell.to_string();
    println!(
        "{label}: {} environment steps, {} evaluation episodes every {} steps",
        resolved.total_steps,
        resolved.eval_episodes(),
        resolved.eval.freq_steps
    );
    // One cell run by the grid's own function, so it writes what `run` writes: a folder of
    // the user's (or a temporary one, when only the printout is wanted).
    let scratch;
    let dir = if let Some(dir) = &args.out {
        dir.as_path()
    } else {
        scratch = tempfile::tempdir().context("cannot create a temporary folder for the run")?;
        scratch.path()
    };
    let start = Instant::now();
    let result = harness::run::grid::train_in(&experiment, dir)?;
    let seconds = start.elapsed().as_secs_f64();
    println!("{:>10} {:>12}", "env steps", "eval return");
    for point in &result.curve {
        println!("{:>10} {:>12.2}", point.env_steps, point.mean_return);
    }
    if !result.iterations.is_empty() {
        let shares: Vec<String> = harness::output::report::table3::step_shares(&result.iterations)
            .iter()
            .map(|s| format!("{} {:.2} ({} iterations)", s.agent_name, s.share, s.iterations))
            .collect();
        println!("step share: {}", shares.join(", "));
    }
    println!(
        "{seconds:.1} s, {:.0} env steps/s (training and evaluation)",
        resolved.total_steps as f64 / seconds
    );
    if let Some(dir) = &args.out {
        println!("results written to {} (as `run` writes a cell: SCHEMA.md)", dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn eval(policy: &Path, request: &harness::run::saved_policy::EvalRequest) -> Result<ExitCode> {
    let done = harness::run::saved_policy::evaluate(policy, request)?;
    let h = &done.header;
    let pool = h.pool_index.map_or_else(String::new, |i| format!(", pool agent {i}"));
    println!(
        "{} ({} {} seed {}{pool}, {} steps) on {}: {} episodes, start states of seed {} + 100",
        h.agent, h.task, h.method, h.seed, h.env_steps, done.task, done.episodes, done.seed
    );
    for (k, (r, len)) in done.point.episode_returns.iter().zip(&done.point.episode_lengths).enumerate() {
        // `{:?}`: the shortest decimal that reads back to the same double.
        println!("  episode {k}: return {r:?} ({len} steps)");
    }
    println!("mean return {:?}", done.point.mean_return);
    Ok(match done.matches_recorded {
        Some(true) => {
            println!("equal, to the bit, to the evaluation the cell recorded at step {}", h.env_steps);
            ExitCode::SUCCESS
        }
        Some(false) => {
            let recorded = h.recorded.as_ref().map_or(f64::NAN, |p| p.mean_return);
            eprintln!(
                "error: the cell recorded a mean return of {recorded:?} with these settings; this differs"
            );
            ExitCode::FAILURE
        }
        None => ExitCode::SUCCESS,
    })
}

pub fn render(
    policy: &Path,
    out: &Path,
    task: Option<String>,
    seed: Option<u64>,
    seconds: f64,
    size: &str,
) -> Result<ExitCode> {
    let bad_size = || anyhow::anyhow!("--size {size:?}: expected WIDTHxHEIGHT, as 480x360");
    let (width, height) = size.split_once('x').ok_or_else(bad_size)?;
    let (width, height) = (width.parse().map_err(|_| bad_size())?, height.parse().map_err(|_| bad_size())?);
    if !(seconds.is_finite() && seconds > 0.0) {
        anyhow::bail!("--seconds {seconds}: expected a positive number of simulated seconds");
    }
    let request =
        harness::run::video::RenderRequest { task, seed, seconds, width, height, ..Default::default() };
    let rendered = harness::run::video::render(policy, out, &request)?;
    println!(
        "{}: {} frames of {} ({} steps, return {:.1}{}) written to {}",
        policy.display(),
        rendered.frames,
        rendered.task,
        rendered.steps,
        rendered.episode_return,
        if rendered.episode_ended { ", the episode ended" } else { "" },
        rendered.path.display()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn curves_summary(files: &[PathBuf]) -> Result<ExitCode> {
    let summary = harness::output::curves_summary::summarise(files)?;
    let (lines, (final_mean, final_std), (best_mean, best_std)) =
        (summary.lines, summary.final_mean_std, summary.best_mean_std);
    println!("{:<50} {:>10} {:>12} {:>12}", "curve", "env steps", "final eval", "best eval");
    for l in &lines {
        println!(
            "{:<50} {:>10} {:>12.1} {:>12.1}",
            l.path.display(),
            l.last_env_steps,
            l.final_eval,
            l.best_eval
        );
    }
    println!(
        "{} runs: final {final_mean:.1} ± {final_std:.1}, best {best_mean:.1} ± {best_std:.1} (mean ± std, ddof 0)",
        lines.len()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn env_list() -> Result<ExitCode> {
    println!(
        "{:<12} {:<15} {:>4} {:>4} {:>4} {:>4} {:>6} {:>10}  action bounds",
        "task", "gymnasium id", "obs", "act", "nq", "nv", "skip", "dt"
    );
    for t in harness::world::demo::task_facts()? {
        println!(
            "{:<12} {:<15} {:>4} {:>4} {:>4} {:>4} {:>6} {:>10}  {}",
            t.name, t.gym_id, t.obs_dim, t.action_dim, t.nq, t.nv, t.frame_skip, t.dt, t.action_bounds
        );
    }
    println!("ant with use_contact_forces: obs {}", harness::world::demo::ant_contact_obs_dim()?);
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
    checkpoint_every_steps: Option<usize>,
    trials: usize,
    dir: &Path,
) -> Result<ExitCode> {
    anyhow::ensure!(transitions > 0 && trials > 0, "--transitions and --trials must be positive");
    let every = checkpoint_every_steps.unwrap_or(harness::run::checkpoint::DEFAULT_EVERY_STEPS);
    anyhow::ensure!(every > 0, "--checkpoint-every-steps must be positive");
    let tasks = match task {
        Some(name) => vec![TaskId::from_str(name)?],
        None => TaskId::ALL.to_vec(),
    };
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
        let r = harness::run::bench::checkpoint::bench_checkpoint(task, transitions, trials, dir)?;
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

/// The evaluations of a benchmarked cell.
#[derive(Debug, Clone, Copy)]
pub struct BenchEval {
    pub episodes: usize,
    /// `None`: at the start and the end only.
    pub every_steps: Option<usize>,
}

pub fn bench_cell(
    method: &str,
    task: &str,
    steps: usize,
    threads: &[usize],
    trials: usize,
    eval: BenchEval,
) -> Result<ExitCode> {
    anyhow::ensure!(steps > 0 && trials > 0, "--steps and --trials must be positive");
    anyhow::ensure!(!threads.is_empty(), "--threads needs at least one thread count, as in 1,2");
    anyhow::ensure!(
        eval.episodes > 0 && eval.every_steps != Some(0),
        "--eval-episodes and --eval-every must be positive"
    );
    let one = OneCell {
        total_steps: steps,
        eval_episodes: eval.episodes,
        eval_freq_steps: eval.every_steps.unwrap_or(steps),
        ..OneCell::with_defaults(task, method, None)
    };
    let cell = Experiment::resolve_one(&one)?;
    let r = bench::cell::bench_cell(&cell, threads, trials)?;
    let evaluations = match eval.every_steps {
        Some(every) => format!("{} episodes every {every} steps", eval.episodes),
        None => format!("{} episode(s) at the start and the end", eval.episodes),
    };
    println!(
        "{} on {} for {steps} env steps, evaluations of {evaluations} ({trials} interleaved trials, medians)",
        cell.method, cell.task
    );
    for ((count, seconds), (_, speedup)) in r.seconds.iter().zip(r.speedups()) {
        println!(
            "  {count:>2} thread{}: {seconds:>8.1} s, {:>7.1} env steps/s, {speedup:.2}x the first",
            if *count == 1 { " " } else { "s" },
            steps as f64 / seconds
        );
    }
    if let Some(scaling) = r.machine_scaling() {
        let rows = r.copies_seconds.iter().zip(scaling).zip(r.share_of_ceiling());
        for (((count, seconds), (_, ceiling)), (_, share)) in rows {
            println!(
                "  {count:>2} one-thread copies at once: {seconds:>8.1} s, {ceiling:.2}x one alone: \
                 the machine's own ceiling for {count} threads ({:.0}% of it reached)",
                100.0 * share
            );
        }
    }
    println!("  learning curves identical on every thread count: {}", if r.identical { "yes" } else { "NO" });
    Ok(if r.identical { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn bench_learner(
    method: &str,
    preset: Option<&str>,
    task: &str,
    (updates, trials): (usize, usize),
    json: bool,
) -> Result<ExitCode> {
    anyhow::ensure!(updates > 0 && trials > 0, "--updates and --trials must be positive");
    let cell = Experiment::resolve_one(&OneCell::with_defaults(task, method, preset))?;
    let (method, task) = (cell.method, cell.task);
    if let MethodConfig::C2hrl { .. } = cell.config {
        anyhow::ensure!(
            !json,
            "--json prints a learner's rates (td3, sac, cerl); C2HRL's overhead over its TD3 member has the table only"
        );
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
    let r = bench::learner::bench_learner(&cell, updates, trials)?;
    if json {
        let line = serde_json::json!({
            "side": "c2hrl",
            "method": method.to_string(),
            "preset": r.preset,
            "task": task.to_string(),
            "updates": updates,
            "trials": trials,
            "updates_per_sec": r.updates_per_sec,
            "env_steps_per_sec": r.env_steps_per_sec,
            "gemm_gflops": r.gemm_gflops,
            "ratio_to_gemm": r.ratio(),
            "ratio_ceiling": r.ratio_ceiling(),
        });
        println!("{line}");
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{} {} on {task} ({updates} updates per trial, {trials} interleaved trials, medians)",
        r.method, r.preset
    );
    println!(
        "  GEMM 256x256x256 f32, one thread: {:>7.1} GFLOP/s (faer, the networks' kernel)",
        r.gemm_gflops
    );
    println!(
        "                                    {:>7.1} GFLOP/s (matrixmultiply, the kernel before results version 2)",
        r.matrixmultiply_gflops
    );
    println!(
        "  gradient updates:                 {:>7.1} updates/s x {:.3} GFLOP = {:.1} GFLOP/s, ratio to GEMM {:.2} \
         (to matrixmultiply's {:.2})",
        r.updates_per_sec,
        r.gflop_per_update,
        r.update_gflops(),
        r.ratio(),
        r.ratio_to_matrixmultiply()
    );
    println!(
        "  training loop (act, step, store, train on its schedule): {:.1} env steps/s",
        r.env_steps_per_sec
    );
    print_products(&r);
    if let MethodConfig::Cerl { learners, .. } = &cell.config {
        // CERL's learners each take one gradient iteration per env step (§10.4).
        let n = learners.len() as f64;
        println!(
            "  CERL runs {n} such learners, one update each per env step: {:.1} ms of updates per env step ({:.1} env steps/s at most)",
            1e3 * n / r.updates_per_sec,
            r.updates_per_sec / n
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// An update's products, each timed alone, and what they bound.
fn print_products(r: &bench::learner::LearnerBenchResult) {
    let p = &r.products;
    println!(
        "  the update's matrix products on faer, one thread, each timed alone (the FLOP count also has the narrow layers \
         and the first layers' input gradients, which the passes skip):"
    );
    println!(
        "    {:<22} {:>6} {:>10} {:>8} {:>13}",
        "m x k . k x n", "layout", "per update", "GFLOP/s", "share of time"
    );
    let total = p.seconds_per_update();
    for t in &p.products {
        let s = t.shape;
        println!(
            "    {:<22} {}{}{}    {:>10.2} {:>8.1} {:>12.1}%",
            format!("{}x{} . {}x{}", s.m, s.k, s.k, s.n),
            s.dst.letter(),
            s.lhs.letter(),
            s.rhs.letter(),
            t.per_update,
            t.gflops,
            100.0 * t.seconds_per_update() / total
        );
    }
    println!(
        "  products: {:.3} of the update's {:.3} GFLOP in {:.2} ms at {:.1} GFLOP/s ({:.2} of GEMM), {:.0}% of the update's {:.2} ms",
        p.gflop_per_update(),
        r.gflop_per_update,
        1e3 * total,
        p.gflops(),
        p.gflops() / r.gemm_gflops,
        100.0 * r.products_share(),
        1e3 / r.updates_per_sec
    );
    println!(
        "  if nothing but the products took time, the ratio to GEMM would be {:.2} (the layout letters: dst, lhs, rhs; T = a transposed view)",
        r.ratio_ceiling()
    );
}
