//! Helpers the end-to-end tests share (each test crate uses its own subset).
#![allow(dead_code)]

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

use std::collections::BTreeMap;

/// The seven methods, as experiment files name them.
pub const METHODS: [&str; 7] = ["td3", "sac", "ea", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"];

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

/// Every result file of the complete cells under `out`, by path relative to `out`, with its
/// bytes: every file a cell folder holds but those that record measured time (`meta.json`)
/// or a digest of it (`DONE`). Equal maps mean byte-identical results, as `sha256sum` sees
/// them.
pub fn result_files(out: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![out.to_owned()];
    while let Some(dir) = stack.pop() {
        let complete = dir.join(harness::run::results::DONE_MARKER).exists();
        for entry in std::fs::read_dir(&dir).into_iter().flatten() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                stack.push(path);
            } else if complete && !harness::run::results::MEASURED_FILES.contains(&name.as_str()) {
                let relative = path.strip_prefix(out).unwrap().display().to_string();
                files.insert(relative, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}

/// The names of `files` (for failure messages that do not print megabytes).
pub fn names(files: &BTreeMap<String, Vec<u8>>) -> Vec<&str> {
    files.keys().map(String::as_str).collect()
}
