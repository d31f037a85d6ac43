//! Helpers the end-to-end tests share (each test crate uses its own subset).
#![allow(dead_code)]

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

use harness::experiment::Experiment;
use harness::polars::prelude::DataFrame;

/// Runs the `c2hrl` binary under test.
pub fn c2hrl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_c2hrl")).args(args).output().expect("the binary runs")
}

/// Starts the `c2hrl` binary under test with its output captured.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// stdout then stderr, for assertions and failure messages.
pub fn text(output: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr))
}

/// Every result of the experiment in `file` (paper profile) under `out`, gathered into
/// frames: curves, and selection logs without their informational wall-clock column.
pub fn results(file: &Path, out: &Path) -> (DataFrame, DataFrame) {
    let experiment = Experiment::load(file, "paper").unwrap();
    let gathered = harness::output::gather::gather(&experiment, out).unwrap();
    (gathered.curves, gathered.selections.drop("wall_seconds").unwrap())
}
