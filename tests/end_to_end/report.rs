//! End to end through the binary: Table 2's smoke profile run and reported (what `just
//! reproduce-table2 smoke` does), and the regression check against the committed golden file.

use std::path::Path;

use crate::common::{c2hrl, text};

#[test]
fn the_table2_smoke_run_renders_every_table_and_figure() {
    let dir = tempfile::tempdir().unwrap();
    let (out, reports) = (dir.path().join("runs"), dir.path().join("report"));
    let (out, reports) = (out.to_str().unwrap(), reports.to_str().unwrap());
    let file = "experiments/table2.toml";
    let run = c2hrl(&["run", file, "--profile", "smoke", "--out", out]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(Path::new(out).join("table2-smoke/humanoid/cerl/seed0/curve.parquet").exists());
    let report = c2hrl(&["report", file, "--profile", "smoke", "--out", out, "--dir", reports]);
    assert!(report.status.success(), "{}", text(&report));
    assert!(
        text(&report).contains("table2, table3 (20 figures, PNG and SVG), from 24 of 24 cells"),
        "{}",
        text(&report)
    );
    let dir = Path::new(reports);
    for name in [
        "table2.md",
        "table2.csv",
        "table2.tex",
        "table2-aggregates.md",
        "table2-aggregates.tex",
        "table2-improvement.md",
        "table2-scores.csv",
        "table3.md",
        "table3.csv",
        "table3.tex",
        "table3-runs.csv",
        "curves-panel.png",
        "curves-panel.svg",
        "table2-aggregates-final.png",
        "table2-profile-max_average.svg",
        "table2-improvement-final.png",
        "table2-sample-efficiency.png",
        "README.md",
    ] {
        assert!(dir.join(name).exists(), "{name} missing");
    }
    for task in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"] {
        for figure in [format!("curves-{task}"), format!("selection-{task}")] {
            assert!(dir.join(format!("{figure}.png")).exists() && dir.join(format!("{figure}.svg")).exists());
        }
    }
    let table2 = std::fs::read_to_string(dir.join("table2.md")).unwrap();
    assert_eq!(table2.lines().filter(|l| l.starts_with("| ")).count(), 2 + 24, "header, rule, 24 rows");
    assert!(
        !table2.contains("INCOMPLETE") && table2.contains("profile smoke, 500 env steps per run"),
        "{table2}"
    );
    let csv = std::fs::read_to_string(dir.join("table3-runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "a row per C2HRL run");
    let csv = std::fs::read_to_string(dir.join("table3.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6 * 3, "a row per task and agent");
    let scores = std::fs::read_to_string(dir.join("table2-scores.csv")).unwrap();
    assert_eq!(scores.lines().count(), 1 + 24, "a row per run");
    let aggregates = std::fs::read_to_string(dir.join("table2-aggregates.md")).unwrap();
    assert!(aggregates.contains("| final (last 10) | C2HRL | 6 |"), "{aggregates}");
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(
        readme.contains("**24 of 24 cells complete.**")
            && readme.contains("![humanoid](curves-humanoid.png) ([SVG](curves-humanoid.svg))")
    );

    // Remove one cell: the report says so instead of silently averaging fewer runs.
    std::fs::remove_dir_all(Path::new(out).join("table2-smoke/ant/td3/seed0")).unwrap();
    let partial = c2hrl(&["report", file, "--profile", "smoke", "--out", out, "--dir", reports]);
    assert!(text(&partial).contains("from 23 of 24 cells") && text(&partial).contains("INCOMPLETE"));
    let table2 = std::fs::read_to_string(dir.join("table2.md")).unwrap();
    assert!(
        table2.contains("INCOMPLETE: built from 23 of 24 cells; missing: ant td3 seed 0 (to do)."),
        "{table2}"
    );
}

#[test]
fn the_regression_check_passes_on_the_golden_file_and_names_the_first_difference() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let args =
        ["regression", "experiments/regression.toml", "--profile", "short", "--out", out.to_str().unwrap()];
    let golden = "tests/data/regression-golden.jsonl";
    let check = c2hrl(&[&args[..], &["--golden", golden]].concat());
    assert!(check.status.success(), "{}", text(&check));
    assert!(text(&check).contains("regression check passed"), "{}", text(&check));

    // One return changed in the last bit of a copy of the golden file: the check fails, naming
    // the cell and the step (the results are reused from the run above).
    let lines: Vec<String> = std::fs::read_to_string(golden).unwrap().lines().map(str::to_owned).collect();
    let target = lines
        .iter()
        .position(|l| l.contains("\"cell\":\"hopper/sac/seed0\"") && l.contains("\"env_steps\":500"))
        .unwrap();
    let mut record: serde_json::Value = serde_json::from_str(&lines[target]).unwrap();
    let mean = record["mean_return"].as_f64().unwrap();
    record["mean_return"] = serde_json::json!(f64::from_bits(mean.to_bits() ^ 1));
    let mut changed = lines.clone();
    changed[target] = record.to_string();
    let copy = dir.path().join("golden.jsonl");
    std::fs::write(&copy, changed.join("\n")).unwrap();
    let fail = c2hrl(&[&args[..], &["--golden", copy.to_str().unwrap()]].concat());
    assert!(!fail.status.success());
    assert!(
        text(&fail).contains("hopper/sac/seed0: the golden file has evaluation at step 500"),
        "{}",
        text(&fail)
    );
}
