//! One function per subcommand: call the harness, print the result.

mod experiments;
mod tools;

pub use experiments::{
    Cells, diagnostics, estimate, export, regression, report, run, run_cell, status, submit, validate,
};
pub use tools::{
    BenchEval, bench_cell, bench_checkpoint, bench_env, bench_learner, curves_summary, demo, env_conformance,
    env_list, eval, probe, render, train,
};
