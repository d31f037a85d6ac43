//! Threads inside a cell: every method's result files are the same bytes for 1, 2 and 4
//! threads per cell, and a thread count out of range is refused with the allowed range.

use crate::common::{METHODS, c2hrl, names, result_files, text};

/// Every method on Hopper, long enough for CERL to finish two generations, so that its
/// learners train (the part that runs on several threads), at a twentieth of its update rate;
/// TD3 and SAC (alone and in C2HRL's pool) train small networks.
fn experiment() -> String {
    let methods: Vec<String> = METHODS.iter().map(|m| format!("{m:?}")).collect();
    format!(
        r#"
name = "threads"
tasks = ["hopper"]
methods = [{}]
seeds = [0]
total_steps = 1000

[eval]
episodes = 1
freq_steps = 500

[td3]
hidden = [32, 32]

[sac]
hidden = [32, 32]

[cerl]
burn_in = 100
grad_per_step = 0.05

[c2hrl]
iteration_steps = 300
"#,
        methods.join(", ")
    )
}

#[test]
fn every_method_writes_the_same_bytes_on_one_two_and_four_threads_per_cell() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("threads.toml");
    std::fs::write(&file, experiment()).unwrap();
    let file = file.to_str().unwrap();
    let mut runs = Vec::new();
    for threads in ["1", "2", "4"] {
        let out = dir.path().join(format!("threads-{threads}"));
        let out = out.to_str().unwrap();
        let output = c2hrl(&["run", file, "--jobs", "2", "--threads-per-cell", threads, "--out", out]);
        assert!(output.status.success(), "{}", text(&output));
        assert!(
            text(&output).contains("7 cells ran, 0 were already complete, 0 failed"),
            "{}",
            text(&output)
        );
        runs.push((threads, result_files(dir.path().join(format!("threads-{threads}")).as_path())));
    }
    let (_, one) = &runs[0];
    assert_eq!(names(one).iter().filter(|n| n.ends_with("/curve.parquet")).count(), METHODS.len());
    for (threads, files) in &runs[1..] {
        assert_eq!(names(files), names(one), "{threads} threads per cell wrote other files");
        for (name, bytes) in files {
            assert!(bytes == &one[name], "{name} differs between 1 and {threads} threads per cell");
        }
    }
    // CERL's learners did train, so the comparison covered their parallel updates.
    let out = dir.path().join("threads-4");
    let diagnostics = c2hrl(&["diagnostics", file, "--out", out.to_str().unwrap(), "--cell", "method=cerl"]);
    assert_eq!(text(&diagnostics).matches("critic loss").count(), 4, "{}", text(&diagnostics));
}

#[test]
fn a_thread_count_out_of_range_is_refused_with_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("threads.toml");
    std::fs::write(&file, experiment()).unwrap();
    let out = dir.path().join("out");
    let args = ["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads-per-cell", "0"];
    let output = c2hrl(&args);
    assert!(!output.status.success());
    assert!(text(&output).contains("from 1 to 64"), "{}", text(&output));
    std::fs::write(&file, format!("{}\n[run]\nthreads_per_cell = 65\n", experiment())).unwrap();
    let output = c2hrl(&["validate", file.to_str().unwrap()]);
    assert!(!output.status.success());
    let message = text(&output);
    assert!(message.contains("run.threads_per_cell") && message.contains("not 65"), "{message}");
    assert!(!out.exists(), "a refused run wrote nothing");
}

#[test]
fn bench_cell_times_each_thread_count_and_checks_the_curves() {
    // Evaluations of three episodes, side by side on the two threads, in the timed cell.
    let args = ["--steps", "400", "--threads", "1,2", "--eval-episodes", "3", "--eval-every", "100"];
    let output = c2hrl(&[&["bench", "cell", "--method", "ea"][..], &args].concat());
    assert!(output.status.success(), "{}", text(&output));
    let report = text(&output);
    assert!(report.contains("evaluations of 3 episodes every 100 steps"), "{report}");
    assert!(report.contains(" 1 thread :") && report.contains(" 2 threads:"), "{report}");
    assert!(
        report.contains(" 2 one-thread copies at once:") && report.contains("ceiling for 2 threads"),
        "{report}"
    );
    assert!(report.contains("learning curves identical on every thread count: yes"), "{report}");
}
