//! `c2hrl estimate`, and the estimate `run` prints first: per configuration and in all, with
//! C2HRL as a range; a paper-profile run projected past a day stops before it starts, naming
//! the cluster command and `--yes`.

use crate::common::{c2hrl, text};

/// Far past a day on any machine: 500M steps of TD3 and of C2HRL on Hopper (TD3 alone at 10× the
/// fastest rate measured here, 300 updates/s, would still take 46 h).
const LONG: &str = "name = \"long\"\ntasks = [\"hopper\"]\nmethods = [\"td3\", \"c2hrl\"]\nseeds = [0]\n\
                    total_steps = 500_000_000\n";

#[test]
fn estimate_prices_each_configuration_and_c2hrl_as_a_range() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("long.toml");
    std::fs::write(&file, LONG).unwrap();
    let output = c2hrl(&["estimate", file.to_str().unwrap(), "--jobs", "2", "--cluster-cores", "16"]);
    let shown = text(&output);
    assert!(output.status.success(), "{shown}");
    let row =
        |name: &str| shown.lines().find(|l| l.trim_start().starts_with(name)).unwrap_or_default().to_owned();
    let td3: f64 =
        row("td3").split_whitespace().last().unwrap().parse().expect("td3's core-hours are one number");
    assert!(td3 > 24.0, "500M TD3 steps take more than a day of one core: {shown}");
    assert!(row("c2hrl").contains('–'), "C2HRL's cost depends on its selections: {shown}");
    assert!(
        row("all").contains('–')
            && shown.contains("on 2 workers here")
            && shown.contains("cluster of 16 cores"),
        "{shown}"
    );
}

#[test]
fn a_paper_run_past_a_day_stops_before_it_starts_and_names_the_way_on() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("long.toml");
    std::fs::write(&file, LONG).unwrap();
    let out = dir.path().join("runs");
    let run = c2hrl(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let shown = text(&run);
    assert_eq!(run.status.code(), Some(3), "{shown}");
    assert!(shown.contains("core-hours") && shown.contains("not starting"), "{shown}");
    assert!(shown.contains("c2hrl submit --slurm") && shown.contains("--yes"), "{shown}");
    assert!(!out.join("long").exists(), "nothing ran");
}
