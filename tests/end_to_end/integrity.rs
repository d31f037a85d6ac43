//! Results that cannot be silently wrong, through the binary: a damaged result file is found
//! by `status`, left out (and named) by `report`, and rerun by `run` alone, to the same bytes;
//! a cell that ran with another configuration is stale everywhere; two runners sharing a
//! folder run each cell once, and one killed mid-cell is taken over from its checkpoint.

use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use crate::common::{c2hrl, spawn, text};

/// A TD3 cell and a C2HRL cell (which also writes an iteration log), a few seconds each.
const TWO_CELLS: &str = r#"
name = "integrity"
tasks = ["hopper"]
methods = ["td3", "c2hrl"]
seeds = [0]
total_steps = 400

[eval]
episodes = 1
freq_steps = 100

[c2hrl]
iteration_steps = 100
"#;

fn setup(text: &str) -> (tempfile::TempDir, String, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("integrity.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("runs");
    (dir, file.display().to_string(), out)
}

fn cell(out: &Path, method: &str) -> PathBuf {
    out.join("integrity/hopper").join(method).join("seed0")
}

fn run(file: &str, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["run", file, "--jobs", "2", "--out", out.to_str().unwrap()];
    args.extend(extra);
    let output = c2hrl(&args);
    assert!(output.status.success(), "{}", text(&output));
    text(&output)
}

fn status(file: &str, out: &Path) -> String {
    let output = c2hrl(&["status", file, "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "status failed: {}", text(&output));
    text(&output)
}

/// What must come back bit for bit when a cell is rerun: its curve file, and the digest of
/// its final agents.
fn fingerprint(cell: &Path) -> (Vec<u8>, String) {
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(cell.join("meta.json")).unwrap()).unwrap();
    (std::fs::read(cell.join("curve.parquet")).unwrap(), meta["final_agents_sha256"].to_string())
}

/// A way of damaging a file.
type Damage = dyn Fn(&Path);

#[test]
fn a_damaged_result_file_is_named_left_out_of_the_report_and_rerun_alone_to_the_same_bytes() {
    let (dir, file, out) = setup(TWO_CELLS);
    run(&file, &out, &[]);
    let (td3, c2hrl_cell) = (cell(&out, "td3"), cell(&out, "c2hrl"));
    let (td3_before, c2hrl_before) = (fingerprint(&td3), fingerprint(&c2hrl_cell));
    let damages: [(&str, &Damage); 3] = [
        ("truncated", &|p| {
            let bytes = std::fs::read(p).unwrap();
            std::fs::write(p, &bytes[..bytes.len() / 2]).unwrap();
        }),
        ("deleted", &|p| std::fs::remove_file(p).unwrap()),
        ("flipped", &|p| {
            let mut bytes = std::fs::read(p).unwrap();
            let middle = bytes.len() / 2;
            bytes[middle] ^= 0x01;
            std::fs::write(p, bytes).unwrap();
        }),
    ];
    for (target, name) in [
        (&c2hrl_cell, "curve.parquet"),
        (&c2hrl_cell, "iterations.parquet"),
        (&c2hrl_cell, "meta.json"),
        (&c2hrl_cell, "DONE"),
    ] {
        for (how, damage) in &damages {
            damage(&target.join(name));
            let case = format!("{name} {how}");
            let shown = status(&file, &out);
            let line = shown.lines().find(|l| l.contains("hopper c2hrl seed 0")).unwrap_or_default();
            assert!(line.contains("damaged"), "{case}: {shown}");
            // A flipped byte inside DONE may land in one file's digest: that file is named.
            assert!(line.contains(name) || name == "DONE", "{case}: the file is not named: {line}");
            let report_dir = dir.path().join("report");
            let report = c2hrl(&[
                "report",
                &file,
                "--out",
                out.to_str().unwrap(),
                "--dir",
                report_dir.to_str().unwrap(),
            ]);
            assert!(report.status.success(), "{case}: the report failed: {}", text(&report));
            let table = std::fs::read_to_string(report_dir.join("table2.md")).unwrap();
            assert!(table.contains("missing: hopper c2hrl seed 0"), "{case}: {table}");
            let ran = run(&file, &out, &[]);
            assert!(ran.contains("1 cells ran, 1 were already complete, 0 failed"), "{case}: {ran}");
            assert_eq!(fingerprint(&c2hrl_cell), c2hrl_before, "{case}: the rerun differs");
            assert_eq!(fingerprint(&td3), td3_before, "{case}: the other cell moved");
        }
    }
    let kept = std::fs::read_dir(c2hrl_cell.parent().unwrap())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".damaged-"))
        .count();
    assert_eq!(kept, 12, "every damaged folder is kept beside the cell");
}

#[test]
fn a_cell_from_another_configuration_is_stale_with_its_first_difference() {
    let (dir, file, out) = setup(TWO_CELLS);
    run(&file, &out, &[]);
    // What a changed default in the code does: the stored configuration differs from the
    // one this build resolves, and so does its hash (written with a valid manifest).
    let td3 = cell(&out, "td3");
    let mut meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(td3.join("meta.json")).unwrap()).unwrap();
    meta["config"]["config"]["td3"]["tau"] = serde_json::json!(0.01);
    meta["config_hash"] = serde_json::json!("0".repeat(64));
    std::fs::write(td3.join("meta.json"), serde_json::to_string_pretty(&meta).unwrap()).unwrap();
    harness::run::results::manifest::write(&td3, &"0".repeat(64), &["curve.parquet", "meta.json"]).unwrap();
    let shown = status(&file, &out);
    assert!(shown.contains("1 stale") && shown.contains("config.td3.tau: 0.01 → 0.005"), "{shown}");
    let report_dir = dir.path().join("report");
    let report = |extra: &[&str]| {
        let mut args = vec![
            "report",
            file.as_str(),
            "--out",
            out.to_str().unwrap(),
            "--dir",
            report_dir.to_str().unwrap(),
        ];
        args.extend(extra);
        let output = c2hrl(&args);
        assert!(output.status.success(), "{}", text(&output));
        std::fs::read_to_string(report_dir.join("table2.md")).unwrap()
    };
    assert!(report(&[]).contains("missing: hopper td3 seed 0 (stale)"), "a stale cell was used");
    let allowed = report(&["--allow-stale"]);
    assert!(allowed.contains("STALE: includes 1 cells") && !allowed.contains("missing"), "{allowed}");
    let refused = c2hrl(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(!refused.status.success() && text(&refused).contains("stale"), "{}", text(&refused));
    assert!(run(&file, &out, &["--force"]).contains("1 cells ran, 1 were already complete"));
    assert!(status(&file, &out).contains("0 stale"));
    // A folder of an older c2hrl: its DONE held only the hash, its meta.json the
    // configuration as text. Stale, with that reason, not an error.
    let mut meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(td3.join("meta.json")).unwrap()).unwrap();
    meta["config"] = serde_json::json!("task=hopper method=td3 seed=0 total_steps=400");
    std::fs::write(td3.join("meta.json"), serde_json::to_string_pretty(&meta).unwrap()).unwrap();
    std::fs::write(td3.join("DONE"), "ab".repeat(32)).unwrap();
    let shown = status(&file, &out);
    assert!(shown.contains("1 stale") && shown.contains("written by an older c2hrl"), "{shown}");
}

fn finish(child: Child) -> String {
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "{}", text(&output));
    text(&output)
}

/// The "N cells ran" count of a run's summary.
fn ran(summary: &str) -> usize {
    summary
        .lines()
        .find_map(|l| l.split(" cells ran").next()?.trim().parse().ok())
        .unwrap_or_else(|| panic!("{summary}"))
}

/// Six cells long enough that two runners started together overlap.
const SIX_CELLS: &str = r#"
name = "integrity"
tasks = ["hopper"]
methods = ["td3", "sac", "ea"]
seeds = [0, 1]
total_steps = 1_500

[eval]
episodes = 1
freq_steps = 500
"#;

#[test]
fn two_runners_on_one_folder_run_each_cell_once_and_match_a_single_runner() {
    let (_dir, file, out) = setup(SIX_CELLS);
    let args = ["run", file.as_str(), "--jobs", "1", "--out", out.to_str().unwrap()];
    let (a, b) = (spawn(&args), spawn(&args));
    let (a, b) = (finish(a), finish(b));
    assert_eq!(ran(&a) + ran(&b), 6, "each cell runs exactly once:\n{a}\n{b}");
    let single = out.with_file_name("single");
    run(&file, &single, &[]);
    for method in ["td3", "sac", "ea"] {
        for seed in ["seed0", "seed1"] {
            let (shared, alone) =
                (cell(&out, method).with_file_name(seed), cell(&single, method).with_file_name(seed));
            assert_eq!(fingerprint(&shared), fingerprint(&alone), "{method} {seed}");
        }
    }
}

#[test]
fn a_runner_killed_mid_cell_is_taken_over_from_its_checkpoint() {
    // TD3 trains after its 1,000-step warm-up, so the 2,000 steps after the checkpoint the
    // second runner waits for take seconds: time to start it and kill the first.
    let one = SIX_CELLS
        .replace("total_steps = 1_500", "total_steps = 4_000")
        .replace("seeds = [0, 1]", "seeds = [0]");
    let (_dir, file, out) =
        setup(&one.replace("methods = [\"td3\", \"sac\", \"ea\"]", "methods = [\"td3\"]"));
    let target = cell(&out, "td3");
    let runner = [
        "run",
        file.as_str(),
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--checkpoint-every-steps",
        "500",
    ];
    let first = spawn(&runner);
    let deadline = Instant::now() + Duration::from_secs(120);
    while harness::run::checkpoint::newest_step(&target).is_none_or(|s| s < 2_000) {
        assert!(Instant::now() < deadline, "no checkpoint within two minutes");
        std::thread::sleep(Duration::from_millis(50));
    }
    // A second runner meanwhile: it finds the cell claimed and waits for it.
    let second = spawn(&runner);
    std::thread::sleep(Duration::from_millis(500));
    let claimed = c2hrl(&["run-cell", &file, "--cell", "0", "--out", out.to_str().unwrap()]);
    assert_eq!(claimed.status.code(), Some(69), "run-cell on a claimed cell: {}", text(&claimed));
    assert!(text(&claimed).contains("running elsewhere (host"), "{}", text(&claimed));
    let mut first = first;
    first.kill().unwrap();
    first.wait().unwrap();
    let summary = finish(second);
    assert!(summary.contains("1 cells ran"), "{summary}");
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(target.join("meta.json")).unwrap()).unwrap();
    let resumed = meta["resumed_from"].as_array().unwrap();
    assert!(!resumed.is_empty() && resumed[0].as_u64().unwrap() >= 2_000, "{meta}");
    let single = out.with_file_name("single");
    run(&file, &single, &[]);
    assert_eq!(fingerprint(&target), fingerprint(&cell(&single, "td3")), "the taken-over cell differs");
}
