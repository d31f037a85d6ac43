//! Experiment files: expansion into cells, profiles, errors that name the key, overrides,
//! selection, and every shipped file under every profile.

use super::*;

const GOOD: &str = r#"
name = "demo"
tasks = ["hopper", "Walker2d-v4"]
methods = ["td3", "c2hrl"]
seeds = [0, 1, 2]
total_steps = 1_000_000

[profiles.quick]
scale = 0.05
seeds = [0]
"#;

fn parse(text: &str, profile: &str) -> Result<Experiment, ConfigError> {
    Experiment::parse(text, Path::new("exp.toml"), profile)
}

fn error(text: &str) -> String {
    parse(text, PAPER_PROFILE).unwrap_err().to_string()
}

#[test]
fn a_good_file_expands_into_task_method_seed_cells() {
    let e = parse(GOOD, PAPER_PROFILE).unwrap();
    assert_eq!(e.cells.len(), 2 * 2 * 3);
    assert_eq!(e.cells[0], Cell { task: TaskId::Hopper, method: MethodName::Td3, seed: 0 });
    assert_eq!(e.cells[11], Cell { task: TaskId::Walker2d, method: MethodName::C2hrl, seed: 2 });
    assert_eq!((e.total_steps, e.eval.freq_steps, e.iteration_steps), (1_000_000, 10_000, 10_000));
}

#[test]
fn a_profile_scales_every_step_based_parameter_together() {
    let e = parse(GOOD, "quick").unwrap();
    assert_eq!((e.total_steps, e.eval.freq_steps, e.iteration_steps), (50_000, 500, 500));
    assert_eq!(e.total_steps / e.iteration_steps, 100, "as many C2HRL iterations as at full scale");
    assert_eq!(e.cells.len(), 2 * 2);
    assert!(e.scaling_summary().contains("scale 0.05"));
}

#[test]
fn errors_name_the_file_the_key_and_what_is_allowed() {
    let unknown_task = error(&GOOD.replace("\"hopper\"", "\"hoper\""));
    assert!(
        unknown_task.contains("exp.toml")
            && unknown_task.contains("`tasks`")
            && unknown_task.contains("hopper, walker2d"),
        "{unknown_task}"
    );
    let unknown_method = error(&GOOD.replace("\"td3\"", "\"ddpg\""));
    assert!(
        unknown_method.contains("`methods`") && unknown_method.contains("cerl, c2hrl"),
        "{unknown_method}"
    );
    let unknown_key = error(&format!("budget = 3\n{GOOD}"));
    assert!(
        unknown_key.contains("unknown field `budget`") && unknown_key.contains("`total_steps`"),
        "{unknown_key}"
    );
    let unknown_profile_key = error(&format!("{GOOD}\nbudget = 3\n"));
    assert!(unknown_profile_key.contains("expected one of `scale`, `seeds`"), "{unknown_profile_key}");
    let wrong_type = error(&GOOD.replace("total_steps = 1_000_000", "total_steps = \"lots\""));
    assert!(wrong_type.contains("total_steps") && wrong_type.contains("line"), "{wrong_type}");
    let missing = error(&GOOD.replace("seeds = [0, 1, 2]\n", ""));
    assert!(missing.contains("seeds"), "{missing}");
    assert!(error(&GOOD.replace("1_000_000", "0")).contains("`total_steps`"));
    assert!(error(&GOOD.replace("total_steps = 1_000_000", "total_steps = -5")).contains("total_steps"));
    assert!(error(&GOOD.replace("[0, 1, 2]", "[0, 1, 1]")).contains("seed 1 twice"));
    assert!(error(&GOOD.replace("\"c2hrl\"]", "\"td3\"]")).contains("\"td3\" twice"));
    assert!(error(&GOOD.replace("scale = 0.05", "scale = 2.0")).contains("profiles.quick.scale"));
    let no_profile = parse(GOOD, "huge").unwrap_err().to_string();
    assert!(no_profile.contains("paper, quick"), "{no_profile}");
}

#[test]
fn per_method_overrides_are_checked_before_anything_runs() {
    let e = parse(
        &format!("{GOOD}\n[td3]\npreset = \"repo2019\"\nbatch_size = 64\n[c2hrl.hm]\ncapacity = 500\n"),
        PAPER_PROFILE,
    )
    .unwrap();
    assert_eq!(e.overrides.td3.get("batch_size").and_then(toml::Value::as_integer), Some(64));
    assert!(e.overrides.canonical().contains("batch_size = 64"), "{}", e.overrides.canonical());
    let bad = error(&format!("{GOOD}\n[sac]\nlr = \"fast\"\n"));
    assert!(bad.contains("`sac`") && bad.contains("`sac.lr` must be a number"), "{bad}");
    let unknown = error(&format!("{GOOD}\n[c2hrl.hm]\nsize = 5\n"));
    assert!(unknown.contains("unknown key `c2hrl.hm.size`") && unknown.contains("capacity"), "{unknown}");
    let preset = error(&format!("{GOOD}\n[td3]\npreset = \"paper2030\"\n"));
    assert!(preset.contains("paper2018"), "{preset}");
    assert!(error(&format!("{GOOD}\n[c2hrl]\ntotal_steps = 5\n")).contains("c2hrl.total_steps"));
}

#[test]
fn only_and_seeds_select_a_subset_of_cells() {
    let mut e = parse(GOOD, PAPER_PROFILE).unwrap();
    e.select(Some("task=hopper,method=c2hrl"), Some("0,2")).unwrap();
    let cells: Vec<(TaskId, MethodName, u64)> = e.cells.iter().map(|c| (c.task, c.method, c.seed)).collect();
    assert_eq!(cells, vec![(TaskId::Hopper, MethodName::C2hrl, 0), (TaskId::Hopper, MethodName::C2hrl, 2)]);
    let mut e = parse(GOOD, PAPER_PROFILE).unwrap();
    assert!(e.select(Some("task=ant"), None).unwrap_err().to_string().contains("selects no cell"));
    assert!(
        e.select(Some("colour=red"), None).unwrap_err().to_string().contains("known: task, method, seed")
    );
}

#[test]
fn every_shipped_experiment_file_validates_under_every_profile() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let file: ExperimentFile = toml::from_str(&text).unwrap();
            for profile in std::iter::once(PAPER_PROFILE.to_owned()).chain(file.profiles.keys().cloned()) {
                Experiment::parse(&text, &path, &profile).unwrap_or_else(|e| panic!("{e}"));
                checked += 1;
            }
        }
    }
    assert!(checked >= 6, "only {checked} files × profiles found in {}", dir.display());
}
