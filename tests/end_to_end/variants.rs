//! Variants and sweeps through the binary: every configuration gets its cells, folders, key
//! columns, table rows and export rows under its name; a sweep's report has its sensitivity
//! figure; `policies.final = false` keeps the policies out of the cell folders.

use crate::common::{c2hrl, text};

const VARIED: &str = r#"
name = "varied"
tasks = ["hopper"]
methods = ["td3"]
seeds = [0]
total_steps = 300

[eval]
episodes = 1
freq_steps = 100

[c2hrl]
iteration_steps = 100

[policies]
final = false

[[variants]]
name = "td3-repo2019"
method = "td3"
td3.preset = "repo2019"

[sweep]
c2hrl.selection.mu = [0.01, 0.1]

[report]
tables = ["table2", "table3"]
"#;

#[test]
fn variants_and_sweep_points_run_report_and_export_under_their_names() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("varied.toml");
    std::fs::write(&file, VARIED).unwrap();
    let (file, out) = (file.display().to_string(), dir.path().join("runs"));
    let validate = c2hrl(&["validate", &file, "--cells"]);
    let listed = text(&validate);
    assert!(validate.status.success(), "{listed}");
    for line in [
        "4 cells = 1 tasks (hopper) × 4 configurations (td3, td3-repo2019, c2hrl[mu=0.01], c2hrl[mu=0.1])",
        "td3-repo2019 (td3): td3.preset = \"repo2019\"",
        "c2hrl[mu=0.1] (c2hrl): c2hrl.selection.mu = 0.1",
        "cell    3: hopper c2hrl[mu=0.1] seed 0",
    ] {
        assert!(listed.contains(line), "no {line:?} in:\n{listed}");
    }
    let run = c2hrl(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run));
    for variant in ["td3", "td3-repo2019", "c2hrl[mu=0.01]", "c2hrl[mu=0.1]"] {
        let cell = out.join("varied/hopper").join(variant).join("seed0");
        assert!(cell.join("curve.parquet").exists(), "{}", cell.display());
        assert!(!cell.join("policy.safetensors").exists(), "policies.final = false");
    }
    let report = dir.path().join("report");
    let reported =
        c2hrl(&["report", &file, "--out", out.to_str().unwrap(), "--dir", report.to_str().unwrap()]);
    assert!(reported.status.success(), "{}", text(&reported));
    let table2 = std::fs::read_to_string(report.join("table2.md")).unwrap();
    for row in ["| hopper | c2hrl[mu=0.01] |", "| hopper | c2hrl[mu=0.1] |", "| hopper | td3-repo2019 |"] {
        assert!(table2.contains(row), "no row {row:?} in:\n{table2}");
    }
    let table3 = std::fs::read_to_string(report.join("table3.md")).unwrap();
    assert!(table3.contains("configuration") && table3.contains("c2hrl[mu=0.1]"), "{table3}");
    assert!(report.join("sensitivity-mu.png").exists() && report.join("sensitivity-mu.svg").exists());
    let readme = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(readme.contains("Tasks: Gymnasium v4, as specified, in every cell."), "{readme}");
    let to = dir.path().join("export");
    let export = c2hrl(&[
        "export",
        &file,
        "--out",
        out.to_str().unwrap(),
        "--to",
        to.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(export.status.success(), "{}", text(&export));
    let scores = std::fs::read_to_string(to.join("scores.csv")).unwrap();
    assert!(scores.lines().next().unwrap().contains("variant"), "{scores}");
    for (method, variant) in [("td3", "td3-repo2019"), ("c2hrl", "c2hrl[mu=0.1]")] {
        assert!(
            scores.lines().any(|l| l.contains(&format!(",{method},\"{variant}\","))
                || l.contains(&format!(",{method},{variant},"))),
            "no {variant} row:\n{scores}"
        );
    }
}
