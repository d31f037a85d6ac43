//! `c2hrl`: the command line. Thin by design: it parses arguments, calls `harness`, and
//! prints what comes back.

mod cli;
mod commands;
mod error_text;

use std::process::ExitCode;

use clap::Parser;

use cli::{BenchCommand, Cli, Command, CurvesCommand, EnvCommand, ExportFormat};

/// Exit status of a program whose output pipe closed (128 + SIGPIPE, as a shell reports it).
const BROKEN_PIPE_EXIT: i32 = 141;

/// Output piped into a reader that stops early (`c2hrl validate … | head`) ends the program
/// quietly, as SIGPIPE ends any Unix tool, instead of a panic from `println!` (Rust ignores
/// SIGPIPE, so the write fails with EPIPE and `println!` panics). Other panics are reported
/// as usual.
fn exit_quietly_on_a_closed_stdout() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied());
        if message.is_some_and(|m| m.starts_with("failed printing to stdout") && m.contains("Broken pipe")) {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        report(info);
    }));
}

fn main() -> ExitCode {
    exit_quietly_on_a_closed_stdout();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo { episodes, seed } => commands::demo(episodes, seed),
        Command::Probe => commands::probe(),
        Command::Validate { experiment: e, cells } => commands::validate(&e.file, &e.profile, cells),
        Command::Run { experiment: e, jobs, results, force, only, seeds, checkpoints, threads, yes } => {
            let cells = commands::Cells {
                only: only.as_deref(),
                seeds: seeds.as_deref(),
                checkpoint_every_steps: checkpoints.checkpoint_every_steps,
                threads_per_cell: threads.threads_per_cell,
            };
            commands::run(&e.file, &e.profile, jobs, &results.out, (force, yes), &cells)
        }
        Command::Estimate { experiment: e, jobs, cluster_cores, threads, out } => commands::estimate(
            &e.file,
            &e.profile,
            (jobs, threads.threads_per_cell),
            cluster_cores,
            out.as_deref(),
        ),
        Command::Submit(args) => commands::submit(&args),
        Command::RunCell { experiment: e, cell, results, force, checkpoints, threads } => commands::run_cell(
            &e.file,
            &e.profile,
            cell,
            &results.out,
            force,
            &commands::Cells {
                checkpoint_every_steps: checkpoints.checkpoint_every_steps,
                threads_per_cell: threads.threads_per_cell,
                ..commands::Cells::default()
            },
        ),
        Command::Status { experiment: e, results, jobs } => {
            commands::status(&e.file, &e.profile, &results.out, jobs)
        }
        Command::Report { experiment: e, results, dir, allow_stale } => {
            commands::report(&e.file, &e.profile, &results.out, dir.as_deref(), allow_stale)
        }
        Command::Regression { experiment: e, golden, jobs, out, update } => {
            commands::regression(&e.file, &golden, &e.profile, jobs, out.as_deref(), update)
        }
        Command::Export { experiment: e, results, format, to, allow_stale } => {
            let format = match format {
                ExportFormat::Parquet => harness::output::export::Format::Parquet,
                ExportFormat::Csv => harness::output::export::Format::Csv,
            };
            commands::export(&e.file, &e.profile, &results.out, format, to.as_deref(), allow_stale)
        }
        Command::Diagnostics { experiment: e, results, cell } => {
            commands::diagnostics(&e.file, &e.profile, &results.out, cell.as_deref())
        }
        Command::Eval { policy, task, episodes, seed } => {
            commands::eval(&policy, &harness::run::saved_policy::EvalRequest { task, episodes, seed })
        }
        Command::Render { policy, out, task, seed, seconds, size } => {
            commands::render(&policy, &out, task, seed, seconds, &size)
        }
        Command::Train(args) => commands::train(&args),
        Command::Curves(CurvesCommand::Summary { files }) => commands::curves_summary(&files),
        Command::Env(EnvCommand::List) => commands::env_list(),
        Command::Env(EnvCommand::Conformance { dir }) => commands::env_conformance(&dir),
        Command::Bench(BenchCommand::Env { task, steps, trials }) => {
            commands::bench_env(task.as_deref(), steps, trials)
        }
        Command::Bench(BenchCommand::Checkpoint {
            task,
            transitions,
            checkpoint_every_steps,
            trials,
            dir,
        }) => commands::bench_checkpoint(task.as_deref(), transitions, checkpoint_every_steps, trials, &dir),
        Command::Bench(BenchCommand::Cell {
            method,
            task,
            steps,
            threads,
            trials,
            eval_episodes,
            eval_every,
        }) => {
            let eval = commands::BenchEval { episodes: eval_episodes, every_steps: eval_every };
            commands::bench_cell(&method, &task, steps, &threads, trials, eval)
        }
        Command::Bench(BenchCommand::Learner { method, preset, task, updates, trials, json }) => {
            commands::bench_learner(&method, preset.as_deref(), &task, (updates, trials), json)
        }
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {}", error_text::error_text(&error));
            ExitCode::FAILURE
        }
    }
}
