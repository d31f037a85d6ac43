//! `c2hrl export` through the binary, and a real client: a fresh Python virtual environment
//! with polars, pandas and pyarrow from PyPI loads the export and the raw cell folders
//! (tests/python/read_export.py) and checks them against the report's Table 2, and reads the
//! saved policies with safetensors and numpy.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{c2hrl, text};

const SMALL: &str = r#"
name = "small"
tasks = ["hopper"]
methods = ["c2hrl", "td3"]
seeds = [0, 1]
total_steps = 300

[eval]
episodes = 2
freq_steps = 100

[c2hrl]
iteration_steps = 100

[report]
tables = ["table2", "table3"]
"#;

/// The experiment, run and reported, in a temporary folder: (folder, file, results).
fn ran() -> (tempfile::TempDir, String, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let out = dir.path().join("runs");
    let file = file.display().to_string();
    let run = c2hrl(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run));
    let report = dir.path().join("report");
    let reported =
        c2hrl(&["report", &file, "--out", out.to_str().unwrap(), "--dir", report.to_str().unwrap()]);
    assert!(reported.status.success(), "{}", text(&reported));
    (dir, file, out)
}

fn export(file: &str, out: &Path, to: &Path, format: &str) -> String {
    let args =
        ["export", file, "--out", out.to_str().unwrap(), "--to", to.to_str().unwrap(), "--format", format];
    let output = c2hrl(&args);
    assert!(output.status.success(), "{}", text(&output));
    text(&output)
}

#[test]
fn the_export_holds_every_frame_with_its_rows_and_a_python_client_reads_it() {
    let (dir, file, out) = ran();
    let to = dir.path().join("export");
    let printed = export(&file, &out, &to, "parquet");
    // 4 cells; every episode of every evaluation, as the cells' curve files hold them; 3
    // C2HRL iterations of 100 steps per C2HRL cell; a score per cell.
    let experiment = harness::experiment::Experiment::load(Path::new(&file), "paper").unwrap();
    let curves = harness::output::gather::gather(&experiment, &out).unwrap().curves;
    assert!(curves.height() >= 4 * 4, "at least steps 0, 100, 200 and 300 in every cell");
    let episodes: usize = (0..curves.height())
        .map(|i| curves.column("episode_returns").unwrap().list().unwrap().get_as_series(i).unwrap().len())
        .sum();
    for (frame, rows) in [("cells", 4), ("curves", episodes), ("selections", 2 * 3), ("scores", 4)] {
        let line = printed.lines().find(|l| l.trim_start().starts_with(frame)).unwrap_or_default();
        assert!(line.contains(&format!(" {rows} rows")), "{frame}: expected {rows} rows:\n{printed}");
        assert!(to.join(format!("{frame}.parquet")).exists());
    }
    for frame in ["updates", "train_episodes", "ea_generations"] {
        assert!(to.join(format!("{frame}.parquet")).exists(), "{frame}:\n{printed}");
    }
    for frame in ["updates", "train_episodes"] {
        let line = printed.lines().find(|l| l.trim_start().starts_with(frame)).unwrap_or_default();
        assert!(!line.contains(" 0 rows"), "every cell trained and finished episodes:\n{printed}");
    }
    let csv = to.join("csv");
    export(&file, &out, &csv, "csv");
    let scores = std::fs::read_to_string(csv.join("scores.csv")).unwrap();
    assert!(scores.starts_with("experiment,profile,task,method,variant,seed,"), "{scores}");
    assert_eq!(scores.lines().count(), 1 + 4);

    let Some(python) = python_client() else { return };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/read_export.py");
    let client = Command::new(python)
        .arg(script)
        .args([&to, &out.join("small"), &dir.path().join("report")])
        .output()
        .unwrap();
    assert!(client.status.success(), "the Python client failed:\n{}", text(&client));
    let passed = format!("client checks passed: 4 cells, {episodes} episodes, 6 iterations");
    assert!(text(&client).contains(&passed), "{}", text(&client));
}

#[test]
fn exporting_an_experiment_without_results_gives_empty_frames_with_every_column() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let file = file.display().to_string();
    let to = dir.path().join("export");
    let printed = export(&file, &dir.path().join("nothing"), &to, "csv");
    assert!(printed.contains("cells") && printed.contains("4 rows"), "{printed}");
    let curves = std::fs::read_to_string(to.join("curves.csv")).unwrap();
    assert_eq!(
        curves.trim(),
        "experiment,profile,task,method,variant,seed,env_steps,evaluation,episode,return,length"
    );
}

/// A Python with polars, pandas, pyarrow, safetensors and numpy: a virtual environment made once under
/// `target/`, from PyPI. `None` (with a message) where there is no python3; a failed install
/// fails the test unless `C2HRL_SKIP_PYTHON_CLIENT` is set (say, offline).
fn python_client() -> Option<PathBuf> {
    let skip = |why: &str| {
        eprintln!("skipping the Python client check: {why}");
        None
    };
    if Command::new("python3").arg("--version").output().is_err() {
        return skip("python3 is not installed");
    }
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-client");
    let python = venv.join("bin/python");
    let ready = || {
        Command::new(&python)
            .args(["-c", "import polars, pandas, pyarrow, safetensors, numpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !ready() {
        let made = Command::new("python3").args(["-m", "venv"]).arg(&venv).output().unwrap();
        let installed = made.status.success()
            && Command::new(&python)
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "polars",
                    "pandas",
                    "pyarrow",
                    "safetensors",
                    "numpy",
                ])
                .status()
                .is_ok_and(|s| s.success());
        if !installed || !ready() {
            if std::env::var_os("C2HRL_SKIP_PYTHON_CLIENT").is_some() {
                return skip("polars/pandas could not be installed and C2HRL_SKIP_PYTHON_CLIENT is set");
            }
            panic!(
                "could not install polars, pandas, pyarrow, safetensors and numpy into {} ({}); set C2HRL_SKIP_PYTHON_CLIENT=1 to skip this check offline",
                venv.display(),
                text(&made)
            );
        }
    }
    Some(python)
}
