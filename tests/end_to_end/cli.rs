//! End-to-end tests of the `c2hrl` binary: what a user types, what they see.

use std::path::Path;
use std::process::{Command, Output};

fn c2hrl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_c2hrl")).args(args).output().expect("the binary runs")
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// `c2hrl … | head`: a reader that closes the pipe ends the program quietly, as SIGPIPE would.
#[test]
fn a_closed_output_pipe_ends_the_program_without_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args(["env", "list"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // closed before the first line is written
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(141), "{}", stderr(&output));
    assert!(!stderr(&output).contains("panicked"), "{}", stderr(&output));
}

#[test]
fn env_list_shows_the_six_tasks_with_their_dimensions() {
    let output = c2hrl(&["env", "list"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    for line in ["Hopper-v4", "Walker2d-v4", "HalfCheetah-v4", "Ant-v4", "Humanoid-v4", "Swimmer-v4"] {
        assert!(text.contains(line), "{line} missing from:\n{text}");
    }
    let humanoid = text.lines().find(|l| l.starts_with("humanoid")).unwrap();
    assert!(humanoid.contains(" 376 ") && humanoid.contains("[-0.4, 0.4]^17"), "{humanoid}");
}

#[test]
fn env_conformance_passes_on_the_shipped_vectors() {
    let output = c2hrl(&["env", "conformance", "tests/data/conformance"]);
    let text = stdout(&output);
    assert!(output.status.success(), "{text}{}", stderr(&output));
    assert_eq!(text.matches(" PASS").count(), 10, "{text}");
    assert!(text.contains("10 variants, 8334 steps: 10 passed, 0 failed"), "{text}");
}

#[test]
fn env_conformance_fails_with_the_first_bad_step_on_a_corrupted_copy() {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir("tests/data/conformance").unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
    }
    // Episode 0, step 1 of swimmer: change its reward.
    let steps = dir.path().join("swimmer.steps.csv");
    let text = std::fs::read_to_string(&steps).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let reward = lines[0].split(',').position(|h| h == "reward").unwrap();
    let mut fields: Vec<&str> = lines[1].split(',').collect();
    fields[reward] = "123.0";
    lines[1] = fields.join(",");
    std::fs::write(&steps, lines.join("\n") + "\n").unwrap();

    let output = c2hrl(&["env", "conformance", dir.path().to_str().unwrap()]);
    let text = stdout(&output);
    assert!(!output.status.success(), "{text}");
    let swimmer = text.lines().find(|l| l.starts_with("swimmer")).unwrap();
    assert!(swimmer.ends_with("FAIL"), "{swimmer}");
    assert!(text.contains("first failure: episode 0 step 1 column reward"), "{text}");
    assert!(text.contains("9 passed, 1 failed"), "{text}");
}

#[test]
fn env_conformance_on_a_folder_without_vectors_says_what_is_missing() {
    let output = c2hrl(&["env", "conformance", "/nonexistent/folder"]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("/nonexistent/folder/manifest.json"), "{}", stderr(&output));
}

#[test]
fn an_unknown_task_lists_the_known_ones() {
    let output = c2hrl(&["bench", "env", "--task", "hoper", "--steps", "10"]);
    assert!(!output.status.success());
    let err = stderr(&output);
    assert!(err.contains("unknown task \"hoper\"") && err.contains("hopper, walker2d"), "{err}");
}

#[test]
fn bench_env_prints_both_rates_and_their_ratio() {
    let output = c2hrl(&["bench", "env", "--task", "hopper", "--steps", "500", "--trials", "1"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let row: Vec<&str> = text.lines().find(|l| l.starts_with("hopper")).unwrap().split_whitespace().collect();
    let (task_rate, bare_rate, ratio): (f64, f64, f64) =
        (row[1].parse().unwrap(), row[2].parse().unwrap(), row[3].parse().unwrap());
    assert!(task_rate > 0.0 && bare_rate > 0.0, "{text}");
    assert!((ratio - task_rate / bare_rate).abs() < 0.01, "{text}");
}

/// `c2hrl bench learner` on Hopper, short: 20 updates, one trial, then `args`.
fn bench_learner_on_hopper(args: &[&str]) -> Output {
    let short = ["bench", "learner", "--task", "hopper", "--updates", "20", "--trials", "1"];
    c2hrl(&[&short[..], args].concat())
}

#[test]
fn bench_learner_splits_an_update_into_its_products_and_the_rest() {
    let output = bench_learner_on_hopper(&["--method", "td3"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    // TD3 paper2018 on Hopper: 14 → 400 → 300 → 1 critics and an 11 → 400 → 300 → 3 actor.
    for shape in ["300x400 . 400x100      NNN", "400x14 . 14x100        NNN", "11x100 . 100x400       TNT"] {
        assert!(text.contains(shape), "{shape} in {text}");
    }
    let number_after = |label: &str| -> f64 {
        let rest = &text[text.find(label).unwrap_or_else(|| panic!("{label} in {text}")) + label.len()..];
        rest.split(|c: char| !(c.is_ascii_digit() || c == '.')).next().unwrap().parse().unwrap()
    };
    let share = number_after("GEMM), ");
    let ceiling = number_after("the ratio to GEMM would be ");
    let ratio = number_after("ratio to GEMM ");
    assert!(share > 0.0 && ceiling > 0.0, "{text}");
    // The update's ratio is the ceiling times the products' share (to the printed rounding).
    assert!((ceiling * share / 100.0 - ratio).abs() < 0.02, "{ceiling} × {share}% against {ratio}: {text}");
}

/// `bench learner --json` is what the peer benchmark's driver (bench/peers/compare.py) reads;
/// a stand-in peer with fixed rates (100 updates/s, 50 env steps/s) checks the driver's
/// reading, interleaving and ratios without PyTorch.
#[test]
fn the_peer_benchmark_reads_our_learner_rates_and_divides_them_by_the_peers() {
    let output = bench_learner_on_hopper(&["--method", "sac", "--preset", "spinup2020", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let line: serde_json::Value = serde_json::from_str(stdout(&output).trim()).expect("one JSON object");
    assert_eq!(
        (line["method"].as_str(), line["preset"].as_str()),
        (Some("sac"), Some("spinup2020")),
        "{line}"
    );
    for key in ["updates_per_sec", "env_steps_per_sec", "gemm_gflops", "ratio_to_gemm"] {
        assert!(line[key].as_f64().is_some_and(|v| v > 0.0), "{key} in {line}");
    }

    // C2HRL's line is its overhead over its TD3 member, not a learner's rates: no JSON for it.
    let pool = bench_learner_on_hopper(&["--method", "c2hrl", "--json"]);
    assert!(
        !pool.status.success() && stderr(&pool).contains("--json prints a learner's rates"),
        "{}",
        stderr(&pool)
    );

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The PyTorch loops need a 6 GB venv to run; here they are at least parsed (without
    // writing bytecode into the tree).
    let peers: Vec<_> = std::fs::read_dir(root.join("bench/peers"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "py"))
        .collect();
    assert!(peers.len() >= 6, "{peers:?}");
    let parsed = Command::new("python3")
        .args(["-c", "import ast, sys\nfor f in sys.argv[1:]: ast.parse(open(f).read(), f)"])
        .args(&peers)
        .output()
        .expect("python3 runs (the project's setup needs it too)");
    assert!(parsed.status.success(), "{}", stderr(&parsed));
    let driver = Command::new("python3")
        .arg(root.join("bench/peers/compare.py"))
        .args([
            "--c2hrl",
            env!("CARGO_BIN_EXE_c2hrl"),
            "--methods",
            "td3",
            "--trials",
            "2",
            "--updates",
            "20",
        ])
        .arg("--peer")
        .arg(root.join("tests/python/stub_peer.py"))
        .output()
        .expect("python3 runs (the project's setup needs it too)");
    assert!(driver.status.success(), "{}{}", stdout(&driver), stderr(&driver));
    let text = stdout(&driver);
    assert_eq!(text.matches(" td3    ours: ").count() + text.matches(" td3 pytorch: ").count(), 4, "{text}");
    for (label, peer_rate) in [("updates/s", 100.0), ("env steps/s", 50.0)] {
        let row = text
            .lines()
            .find(|l| l.trim_start().starts_with("td3 repo2019") && l.contains(label))
            .unwrap_or_else(|| panic!("a {label} row in {text}"));
        // ours, PyTorch, the ratio of the medians, the per-trial ratios' median (min–max, n).
        let numbers: Vec<f64> =
            row.split_whitespace().filter_map(|w| w.trim_end_matches('x').parse().ok()).collect();
        let [ours, peer, ratio, per_trial] = numbers[..4] else { panic!("four numbers in {row:?}") };
        assert!(ours > 0.0 && (peer - peer_rate).abs() < 1e-9, "{row}");
        assert!((ratio - ours / peer).abs() < 0.006, "{row}");
        // With a constant peer, each trial's ratio is ours / peer: their median is the ratio.
        assert!((per_trial - ratio).abs() < 0.011 && row.ends_with(", n 2)"), "{row}");
    }
}

#[test]
fn demo_runs_an_episode_of_every_task() {
    let output = c2hrl(&["demo", "--episodes", "1", "--seed", "3"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    for task in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"] {
        assert!(text.lines().any(|l| l.starts_with(task)), "{task} missing from:\n{text}");
    }
    // Same seed, same output: the demo is reproducible too.
    assert_eq!(stdout(&c2hrl(&["demo", "--episodes", "1", "--seed", "3"])), text);
}

#[test]
fn missing_model_files_name_the_fix() {
    let output = Command::new(env!("CARGO_BIN_EXE_c2hrl"))
        .args(["demo"])
        .env("C2HRL_ASSETS_DIR", "/nonexistent/models")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let err = stderr(&output);
    assert!(err.contains("/nonexistent/models/hopper.xml") && err.contains("just setup"), "{err}");
}

/// `train` of `method` on `task` for 150 steps, evaluated at 0, 100 and 150, into `out`.
fn short_train<'a>(task: &'a str, method: &'a str, out: &'a Path) -> [&'a str; 13] {
    let out = out.to_str().unwrap();
    [
        "train",
        "--task",
        task,
        "--method",
        method,
        "--total-steps",
        "150",
        "--eval-freq-steps",
        "100",
        "--eval-episodes",
        "1",
        "--out",
        out,
    ]
}

#[test]
fn train_runs_both_methods_on_every_task_and_writes_the_curve() {
    let dir = tempfile::tempdir().unwrap();
    for task in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"] {
        for method in ["td3", "sac"] {
            let out = dir.path().join(format!("{task}-{method}"));
            let output = c2hrl(&short_train(task, method, &out));
            assert!(output.status.success(), "{task} {method}: {}", stderr(&output));
            // The folder a grid cell would be, curve first.
            let curve = harness::output::curves_summary::read_curve(&out).unwrap();
            let steps: Vec<usize> = curve.iter().map(|p| p.env_steps).collect();
            assert_eq!(steps, [0, 100, 150], "{task} {method}");
            assert!(out.join(harness::run::results::DONE_MARKER).exists());
        }
    }
    // The grid's own records: the final agents' digest a `run` cell carries.
    let out = dir.path().join("hopper-td3");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("meta.json")).unwrap()).unwrap();
    assert!(meta["final_agents_sha256"].as_str().is_some_and(|d| d.len() == 64), "{meta}");
    // And its rules: a complete cell is not run over.
    let again = c2hrl(&short_train("hopper", "td3", &out));
    assert!(!again.status.success() && stderr(&again).contains("complete run"), "{}", stderr(&again));
}

#[test]
fn train_names_the_known_methods_and_presets() {
    let output = c2hrl(&["train", "--task", "hopper", "--method", "ddpg", "--total-steps", "10"]);
    assert!(!output.status.success());
    assert!(
        stderr(&output)
            .contains("unknown method \"ddpg\"; known: td3, sac, ea, cerl, c2hrl, c2hrl-hm, c2hrl-gc"),
        "{}",
        stderr(&output)
    );
    let output =
        c2hrl(&["train", "--task", "hopper", "--method", "td3", "--preset", "v2", "--total-steps", "10"]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("paper2018 (default), repo2019, repo2023"), "{}", stderr(&output));
}

#[test]
fn training_is_reproducible_from_the_command_line() {
    let run = || {
        // Hopper's short episodes make paper2018 train from the first one, so the curve moves.
        let args = "train --task hopper --method td3 --seed 5 --total-steps 300 --eval-freq-steps 100 --eval-episodes 2";
        let output = c2hrl(&args.split(' ').collect::<Vec<_>>());
        assert!(output.status.success(), "{}", stderr(&output));
        // The curve rows: two numeric columns (the timing line differs between runs).
        stdout(&output)
            .lines()
            .filter(|l| {
                let fields: Vec<&str> = l.split_whitespace().collect();
                fields.len() == 2 && fields.iter().all(|f| f.parse::<f64>().is_ok())
            })
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let first = run();
    assert_eq!(first.len(), 4, "{first:?}");
    assert_ne!(first[1], first[3], "the policy trains between evaluations: {first:?}");
    assert_eq!(run(), first);
}

#[test]
fn the_population_methods_run_on_every_task_and_c2hrl_prints_its_selections() {
    let dir = tempfile::tempdir().unwrap();
    for task in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"] {
        // The ablations are the same code with a switch: one task is enough for them.
        let methods: &[&str] = if task == "hopper" {
            &["ea", "cerl", "c2hrl", "c2hrl-hm", "c2hrl-gc"]
        } else {
            &["ea", "cerl", "c2hrl"]
        };
        for &method in methods {
            let out = dir.path().join(format!("{task}-{method}"));
            let args = format!(
                "train --task {task} --method {method} --total-steps 120 --iteration-steps 40 --eval-freq-steps 60 --eval-episodes 1 --out {}",
                out.display()
            );
            let output = c2hrl(&args.split(' ').collect::<Vec<_>>());
            assert!(output.status.success(), "{task} {method}: {}", stderr(&output));
            let text = stdout(&output);
            assert!(!harness::output::curves_summary::read_curve(&out).unwrap().is_empty());
            if method.starts_with("c2hrl") {
                // The forced generation, each iteration printed. Where random episodes last
                // 1000 steps (halfcheetah, swimmer, often ant), TD3's first iteration finishes
                // its episode (D-3) and already spends this tiny budget.
                let agents: &[&str] = if ["hopper", "walker2d", "humanoid"].contains(&task) {
                    &["td3", "sac", "ea"]
                } else {
                    &["td3"]
                };
                for agent in agents {
                    assert!(
                        text.lines()
                            .any(|l| l.starts_with("gen   1 ") && l.contains(agent) && l.contains("forced")),
                        "{task} {method}:\n{text}"
                    );
                }
                assert!(text.contains("step share: td3"), "{text}");
                let log = harness::run::results::parquet::read_parquet(
                    &out.join(harness::run::results::parquet::ITERATIONS_FILE),
                )
                .unwrap();
                assert!(log.height() >= agents.len(), "{log}");
            }
        }
    }
}

#[test]
fn validate_checks_experiment_files_and_names_what_is_wrong() {
    let output = c2hrl(&["validate", "experiments/table2.toml", "--profile", "quick"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(
        text.contains("48 cells = 6 tasks")
            && text.contains("scale 0.005")
            && text.contains("5000 env steps per cell"),
        "{text}"
    );
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\ntasks = [\"hopper\"]\nmethods = [\"ppo\"]\nseeds = [0]\ntotal_steps = 10\n",
    )
    .unwrap();
    let output = c2hrl(&["validate", bad.to_str().unwrap()]);
    assert!(!output.status.success());
    let err = stderr(&output);
    assert!(
        err.contains("bad.toml") && err.contains("`methods`") && err.contains("unknown method \"ppo\""),
        "{err}"
    );
}
