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
    assert_eq!(e.cells[0], Cell::plain(TaskId::Hopper, MethodName::Td3, 0));
    assert_eq!(e.cells[11], Cell::plain(TaskId::Walker2d, MethodName::C2hrl, 2));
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
fn a_profile_may_set_the_evaluation_frequency_instead_of_scaling_it() {
    let scaled = parse(GOOD, "quick").unwrap();
    assert_eq!(scaled.eval.freq_steps, 500, "10,000 × 0.05");
    let set =
        parse(&GOOD.replace("seeds = [0]\n", "seeds = [0]\neval_freq_steps = 2000\n"), "quick").unwrap();
    assert_eq!(set.eval.freq_steps, 2_000);
    assert_eq!(set.resolved(&set.cells[0]).eval.freq_steps, 2_000, "and so do the cells");
    let zero =
        parse(&GOOD.replace("seeds = [0]\n", "seeds = [0]\neval_freq_steps = 0\n"), "quick").unwrap_err();
    assert!(zero.to_string().contains("profiles.quick.eval_freq_steps"), "{zero}");
}

#[test]
fn per_method_overrides_are_checked_before_anything_runs() {
    let e = parse(
        &format!("{GOOD}\n[td3]\npreset = \"repo2019\"\nbatch_size = 64\n[c2hrl.hm]\ncapacity = 500\n"),
        PAPER_PROFILE,
    )
    .unwrap();
    assert_eq!(e.overrides.td3.get("batch_size").and_then(toml::Value::as_integer), Some(64));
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
        e.select(Some("colour=red"), None)
            .unwrap_err()
            .to_string()
            .contains("known: task, method (or variant), seed")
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

/// Every numeric key of ALGORITHM.md §12 (and the experiment's own), with a value out
/// of its range: refused at load time with the key, the value and the allowed range.
#[test]
fn an_out_of_range_value_is_refused_with_its_key_and_range() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("td3", "tau", "5.0", "(0, 1]"),
        ("td3", "tau", "0.0", "(0, 1]"),
        ("td3", "actor_lr", "1e300", "(0, 1]"),
        ("td3", "critic_lr", "-0.001", "(0, 1]"),
        ("td3", "gamma", "1.5", "[0, 1]"),
        ("td3", "hidden", "[0, 0]", "[1, 65536]"),
        ("td3", "hidden", "[]", "at least one"),
        ("td3", "batch_size", "0", "[1, 100000000]"),
        ("td3", "batch_size", "2_000_000", "larger than its replay memory"),
        ("td3", "expl_noise", "-0.1", "[0, ∞)"),
        ("td3", "policy_noise", "nan", "is NaN; allowed: [0, ∞) (finite)"),
        ("td3", "noise_clip", "inf", "is inf; allowed: [0, ∞) (finite)"),
        ("td3", "policy_delay", "0", "[1, 10000]"),
        ("sac", "lr", "0.0", "(0, 1]"),
        ("sac", "alpha", "-1.0", "[0, ∞)"),
        ("sac", "tau", "2.0", "(0, 1]"),
        ("sac", "gamma", "-0.5", "[0, 1]"),
        ("sac", "batch_size", "0", "[1, 100000000]"),
        ("sac", "update_every", "0", "[1, 10000]"),
        ("sac", "log_std_min", "3.0", "not below log_std_max"),
        ("ea", "pop_size", "1", "[2, 10000]"),
        ("ea", "elite_fraction", "1.5", "[0, 1]"),
        ("ea", "num_evals", "0", "[1, 10000]"),
        ("ea", "tournament_size", "0", "[1, 10000]"),
        ("ea", "crossover_prob", "2.0", "[0, 1]"),
        ("ea", "mutation_prob", "-0.1", "[0, 1]"),
        ("ea", "mut_frac", "1.1", "[0, 1]"),
        ("ea", "mut_strength", "-1.0", "[0, ∞)"),
        ("ea", "super_mut_prob", "7.0", "[0, 1]"),
        ("ea", "super_mut_strength", "-10.0", "[0, ∞)"),
        ("ea", "reset_prob", "1.01", "[0, 1]"),
        ("ea", "weight_limit", "-1.0", "[0, ∞)"),
        ("ea", "hidden", "[128, 0]", "[1, 65536]"),
        ("cerl", "gammas", "[0.9, 1.5]", "[0, 1]"),
        ("cerl", "rollout_slots", "0", "[1, 10000]"),
        ("cerl", "expl_noise", "-0.1", "[0, ∞)"),
        ("cerl", "ucb_c", "-1.0", "[0, ∞)"),
        ("cerl", "value_alpha", "1.2", "[0, 1]"),
        ("cerl", "grad_per_step", "-1.0", "[0, ∞)"),
        ("cerl", "migration_period", "0", "[1, 10000]"),
        ("cerl", "buffer", "0", "[1, 100000000]"),
        ("c2hrl", "fair_generations", "0", "[1, 10000]"),
        ("c2hrl", "fitness_eval_episodes", "0", "[1, 10000]"),
        ("c2hrl", "shared_capacity", "0", "[1, 100000000]"),
        ("c2hrl.hm", "capacity", "0", "[1, 100000000]"),
        ("c2hrl.hm", "sample_prob_td3", "1.5", "[0, 1]"),
        ("c2hrl.hm", "sample_prob_sac", "-0.2", "[0, 1]"),
        ("c2hrl.selection", "alpha", "2.0", "[0, 1]"),
        ("c2hrl.selection", "c", "-0.9", "[0, ∞)"),
        ("c2hrl.selection", "mu", "-0.01", "[0, ∞)"),
    ];
    for (section, key, value, range) in cases {
        let text = format!("{GOOD}\n[{section}]\n{key} = {value}\n");
        let error = match std::panic::catch_unwind(|| parse(&text, PAPER_PROFILE)) {
            Ok(Err(error)) => error.to_string(),
            Ok(Ok(_)) => panic!("{section}.{key} = {value} was accepted"),
            Err(panic) => std::panic::resume_unwind(panic),
        };
        assert!(
            error.contains("exp.toml")
                && error.contains(&format!("`{section}.{key}`"))
                && error.contains(range),
            "{section}.{key} = {value}: {error}"
        );
    }
    let steps = error(&GOOD.replace("total_steps = 1_000_000", "total_steps = 100_000_000_000"));
    assert!(steps.contains("`total_steps`") && steps.contains("[1, 10000000000]"), "{steps}");
    let eval = error(&format!("{GOOD}\n[eval]\nepisodes = 20000\n"));
    assert!(eval.contains("`eval.episodes`") && eval.contains("[1, 10000]"), "{eval}");
    let huge = error(&format!("{GOOD}\n[td3]\nactor_lr = 1e300\n"));
    assert!(huge.contains("is 1e300; allowed"), "a float reads as written, not as 300 digits: {huge}");
    // A 0 is refused under every profile: scaling never turns it into a positive count.
    for profile in [PAPER_PROFILE, "quick"] {
        let zero = GOOD.replace("total_steps = 1_000_000", "total_steps = 0");
        let zero = parse(&zero, profile).unwrap_err().to_string();
        assert!(zero.contains("`total_steps`: is 0; allowed: a whole number in [1, "), "{profile}: {zero}");
        let never = parse(&format!("{GOOD}\n[eval]\nfreq_steps = 0\n"), profile).unwrap_err().to_string();
        assert!(never.contains("`eval.freq_steps`: is 0"), "{profile}: {never}");
        let none = parse(&format!("{GOOD}\n[eval]\nepisodes = 0\n"), profile).unwrap_err().to_string();
        assert!(none.contains("`eval.episodes`: is 0"), "{profile}: {none}");
    }
}

/// 10,000 mutations of every shipped experiment file (keys deleted, types swapped, extreme
/// numbers, unicode, huge arrays) through `Experiment::parse` under every profile: each is
/// accepted or refused with an error naming the file; none panics.
#[test]
fn mutated_experiment_files_never_panic() {
    use rand::{Rng, SeedableRng};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
    let mut files: Vec<(std::path::PathBuf, toml::Table)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let table = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            (p, table)
        })
        .collect();
    files.sort_by(|a, b| a.0.cmp(&b.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let extremes = [
        toml::Value::Integer(0),
        toml::Value::Integer(-1),
        toml::Value::Integer(i64::MAX),
        toml::Value::Integer(i64::MIN),
        toml::Value::Float(f64::NAN),
        toml::Value::Float(f64::INFINITY),
        toml::Value::Float(-1e308),
        toml::Value::Float(1e-320),
        toml::Value::String("ünïcødé ☃ \u{202e}".into()),
        toml::Value::String(String::new()),
        toml::Value::Boolean(true),
        toml::Value::Array(vec![toml::Value::Integer(7); 2_000]),
        toml::Value::Table(toml::Table::new()),
    ];
    let (mut accepted, mut refused) = (0, 0);
    for round in 0..10_000 {
        let (path, original) = &files[round % files.len()];
        let mut table = original.clone();
        for _ in 0..rng.random_range(1..4) {
            mutate(&mut table, &mut rng, &extremes);
        }
        let text = toml::to_string(&table).unwrap_or_default();
        let mut profiles = vec![PAPER_PROFILE.to_owned()];
        if let Some(toml::Value::Table(p)) = table.get("profiles") {
            profiles.extend(p.keys().cloned());
        }
        for profile in profiles {
            match std::panic::catch_unwind(|| Experiment::parse(&text, path, &profile)) {
                Ok(Ok(_)) => accepted += 1,
                Ok(Err(error)) => {
                    let message = error.to_string();
                    assert!(message.contains(path.to_str().unwrap()), "an error without its file: {message}");
                    refused += 1;
                }
                Err(panic) => {
                    eprintln!("round {round}: parsing panicked on\n{text}");
                    std::panic::resume_unwind(panic)
                }
            }
        }
    }
    assert!(accepted > 0 && refused > 1_000, "accepted {accepted}, refused {refused}");
}

/// One random change somewhere in `table`: a key deleted, a value replaced by an extreme
/// one or by another type, a key renamed to unicode.
fn mutate(table: &mut toml::Table, rng: &mut impl rand::Rng, extremes: &[toml::Value]) {
    let keys: Vec<String> = table.keys().cloned().collect();
    if keys.is_empty() {
        table.insert("ключ".into(), extremes[rng.random_range(0..extremes.len())].clone());
        return;
    }
    let key = keys[rng.random_range(0..keys.len())].clone();
    let extreme = extremes[rng.random_range(0..extremes.len())].clone();
    match rng.random_range(0..5) {
        0 => {
            table.remove(&key);
        }
        3 => {
            let value = table.remove(&key).unwrap_or(toml::Value::Boolean(false));
            table.insert(format!("{key}\u{301}"), value);
        }
        choice => match table.get_mut(&key) {
            Some(toml::Value::Table(inner)) if choice == 1 => mutate(inner, rng, extremes),
            Some(toml::Value::Array(items)) if choice == 2 && !items.is_empty() => {
                let i = rng.random_range(0..items.len());
                items[i] = extreme;
            }
            Some(value) => *value = extreme,
            None => {}
        },
    }
}

#[test]
fn values_a_run_cannot_use_as_meant_are_warnings() {
    let e = parse(&GOOD.replace("total_steps = 1_000_000", "total_steps = 900"), PAPER_PROFILE).unwrap();
    let all = e.warnings.join("\n");
    assert!(all.contains("`eval.freq_steps` is 10000 and the budget 900"), "{all}");
    assert!(all.contains("`td3.start_steps` is 1000, as long as the budget (900 steps)"), "{all}");
    assert_eq!(e.warnings.len(), 2, "once per key: {all}");
    assert!(parse(GOOD, PAPER_PROFILE).unwrap().warnings.is_empty());
    let per_step = parse(&format!("{GOOD}\n[td3]\nschedule = \"every_step\"\n"), PAPER_PROFILE).unwrap();
    assert!(
        per_step.warnings.iter().any(|w| w.contains("`td3.policy_delay` has no effect")),
        "{:?}",
        per_step.warnings
    );
}

#[test]
fn confirmatory_seeds_must_be_seeds_of_the_file() {
    assert!(parse(GOOD, PAPER_PROFILE).unwrap().confirmatory_seeds.is_empty());
    let seed = parse(GOOD, PAPER_PROFILE).unwrap().seeds()[0];
    let declared =
        parse(&format!("{GOOD}\n[report]\nconfirmatory_seeds = [{seed}]\n"), PAPER_PROFILE).unwrap();
    assert_eq!(declared.confirmatory_seeds, [seed]);
    let stray = error(&format!("{GOOD}\n[report]\nconfirmatory_seeds = [977]\n"));
    assert!(stray.contains("report.confirmatory_seeds") && stray.contains("seed 977"), "{stray}");
    let twice = error(&format!("{GOOD}\n[report]\nconfirmatory_seeds = [{seed}, {seed}]\n"));
    assert!(twice.contains("report.confirmatory_seeds"), "{twice}");
}

#[test]
fn the_normalisation_reference_is_one_of_the_named_choices() {
    assert_eq!(parse(GOOD, PAPER_PROFILE).unwrap().normalise_to, NormaliseTo::BestBaseline);
    let chosen =
        parse(&format!("{GOOD}\n[report]\nnormalise_to = \"paper-c2hrl\"\n"), PAPER_PROFILE).unwrap();
    assert_eq!(chosen.normalise_to, NormaliseTo::PaperC2hrl);
    let unknown = error(&format!("{GOOD}\n[report]\nnormalise_to = \"human\"\n"));
    assert!(
        unknown.contains("exp.toml")
            && unknown.contains("report.normalise_to")
            && unknown.contains("\"human\"")
            && unknown.contains("best-baseline")
            && unknown.contains("paper-c2hrl"),
        "{unknown}"
    );
}

const VARIANTS: &str = r#"
name = "variants"
tasks = ["hopper", "ant"]
methods = ["td3", "c2hrl"]
seeds = [0, 1]
total_steps = 1_000_000

[td3]
batch_size = 64

[[variants]]
name = "td3-repo2019"
method = "td3"
td3.preset = "repo2019"

[[variants]]
name = "c2hrl-v2"
method = "c2hrl"
env.ant.compat = "v2-mujoco-py-2.x"

[sweep]
c2hrl.selection.mu = [0.001, 0.1]
c2hrl.iteration_steps = [5_000]

[profiles.quick]
scale = 0.05
"#;

#[test]
fn variants_and_sweep_points_become_cells_with_their_names_and_overrides() {
    let e = parse(VARIANTS, PAPER_PROFILE).unwrap();
    let names: Vec<String> = e.variant_names().iter().map(ToString::to_string).collect();
    assert_eq!(
        names,
        [
            "td3",
            "c2hrl",
            "td3-repo2019",
            "c2hrl-v2",
            "c2hrl[iteration_steps=5000,mu=0.001]",
            "c2hrl[iteration_steps=5000,mu=0.1]"
        ]
    );
    assert_eq!(e.cells.len(), 2 * 6 * 2);
    let cell = |task: TaskId, name: &str| {
        e.cells.iter().find(|c| c.task == task && c.variant.as_str() == name).unwrap()
    };
    let repo = e.resolved(cell(TaskId::Hopper, "td3-repo2019"));
    let MethodConfig::Td3(td3) = &repo.config else { panic!("{repo:?}") };
    assert_eq!(
        (td3.preset.name(), td3.batch_size),
        ("repo2019", 64),
        "the variant's preset, the experiment's key"
    );
    assert_eq!(repo.variant.as_deref(), Some("td3-repo2019"));
    assert_eq!(repo.cell(), *cell(TaskId::Hopper, "td3-repo2019"));
    let point = e.resolved(cell(TaskId::Hopper, "c2hrl[iteration_steps=5000,mu=0.1]"));
    let MethodConfig::C2hrl { c2hrl, .. } = &point.config else { panic!() };
    assert_eq!((c2hrl.selection.mu, c2hrl.iteration_steps), (0.1, 5_000));
    // The task option reaches Ant only, and only that variant's cells.
    assert_eq!(
        e.resolved(cell(TaskId::Ant, "c2hrl-v2")).env.compat,
        crate::world::tasks::Compat::V2MujocoPy2
    );
    assert!(e.resolved(cell(TaskId::Hopper, "c2hrl-v2")).env.is_default());
    assert!(e.resolved(cell(TaskId::Ant, "c2hrl")).env.is_default());
    // A sweep's T shrinks with the profile like the experiment's.
    let quick = parse(VARIANTS, "quick").unwrap();
    let point =
        quick.cells.iter().find(|c| c.variant.as_str() == "c2hrl[iteration_steps=5000,mu=0.1]").unwrap();
    let MethodConfig::C2hrl { c2hrl, .. } = &quick.resolved(point).config else { panic!() };
    assert_eq!(c2hrl.iteration_steps, 250);
}

#[test]
fn a_plain_method_among_variants_keeps_its_configuration_hash_and_folder() {
    let with = parse(VARIANTS, PAPER_PROFILE).unwrap();
    // The same file without its variants and sweep (its [td3] section reaches C2HRL's pool).
    let plain_text = VARIANTS.split("[[variants]]").next().unwrap();
    let without = parse(plain_text, PAPER_PROFILE).unwrap();
    for cell in without.cells.iter().filter(|c| c.seed < 2) {
        let (a, b) = (with.resolved(cell), without.resolved(cell));
        assert_eq!(a.hash(), b.hash(), "{cell}");
        assert!(a.to_json().get("variant").is_none(), "a plain method's configuration names no variant");
    }
    let dir = crate::run::results::cell_dir(
        Path::new("runs"),
        "x",
        &Cell::plain(TaskId::Hopper, MethodName::Td3, 0),
    );
    assert_eq!(dir, Path::new("runs/x/hopper/td3/seed0"));
    let named = with.cells.iter().find(|c| c.variant.as_str() == "td3-repo2019").unwrap();
    assert_eq!(
        crate::run::results::cell_dir(Path::new("runs"), "x", named),
        Path::new("runs/x/hopper/td3-repo2019/seed0")
    );
    assert_eq!(named.to_string(), "hopper td3-repo2019 seed 0");
}

#[test]
fn bad_variants_name_the_key() {
    let only_variants = VARIANTS.replace("methods = [\"td3\", \"c2hrl\"]\n", "");
    assert_eq!(parse(&only_variants, PAPER_PROFILE).unwrap().variants.len(), 4, "methods may be left out");
    let bad_value = error(&VARIANTS.replace("td3.preset = \"repo2019\"", "td3.preset = \"repo2020\""));
    assert!(bad_value.contains("repo2020") && bad_value.contains("paper2018"), "{bad_value}");
    let bad_option = error(&VARIANTS.replace("env.ant.compat", "env.hopper.compat"));
    assert!(bad_option.contains("env.hopper") && bad_option.contains("same as its v4"), "{bad_option}");
    let unused = error(&VARIANTS.replace("method = \"td3\"\ntd3.preset", "method = \"sac\"\ntd3.preset"));
    assert!(unused.contains("variants[0].td3") && unused.contains("no effect on sac"), "{unused}");
    let clash = error(&VARIANTS.replace("name = \"c2hrl-v2\"", "name = \"td3-repo2019\""));
    assert!(clash.contains("two configurations are named \"td3-repo2019\""), "{clash}");
    let range = error(&VARIANTS.replace("[0.001, 0.1]", "[0.001, -1.0]"));
    assert!(range.contains("mu"), "{range}");
}

#[test]
fn a_pool_is_any_set_of_the_three_agents_in_any_order() {
    let pool = |agents: &str| parse(&format!("{GOOD}\n[c2hrl]\nagents = {agents}\n"), PAPER_PROFILE);
    let e = pool("[\"sac\", \"ea\"]").unwrap();
    let c2hrl_cell = e.cells.iter().find(|c| c.method == MethodName::C2hrl).unwrap();
    let MethodConfig::C2hrl { c2hrl, .. } = &e.resolved(c2hrl_cell).config else { panic!() };
    let names: Vec<&str> = c2hrl.agents.iter().map(|m| m.name()).collect();
    assert_eq!(names, ["sac", "ea"]);
    for bad in ["[\"td3\", \"td3\"]", "[]"] {
        let error = pool(bad).unwrap_err().to_string();
        assert!(error.contains("c2hrl.agents") && error.contains("at most once"), "{error}");
    }
    assert!(pool("[\"ddpg\"]").unwrap_err().to_string().contains("ddpg"));
}

#[test]
fn metrics_std_ddof_is_0_or_1() {
    assert_eq!(parse(GOOD, PAPER_PROFILE).unwrap().std_ddof, 0);
    assert_eq!(parse(&format!("{GOOD}\n[metrics]\nstd_ddof = 1\n"), PAPER_PROFILE).unwrap().std_ddof, 1);
    let error = error(&format!("{GOOD}\n[metrics]\nstd_ddof = 2\n"));
    assert!(error.contains("metrics.std_ddof") && error.contains("0 (the population std) or 1"), "{error}");
}

/// D-32's alternative constants reach CERL's population and nothing else.
#[test]
fn cerl_ea_constants_late2019_change_the_population_s_operators() {
    let text = GOOD.replace("methods = [\"td3\", \"c2hrl\"]", "methods = [\"cerl\"]");
    let population = |text: &str| {
        let e = parse(text, PAPER_PROFILE).unwrap();
        let MethodConfig::Cerl { population, .. } = &e.resolved(&e.cells[0]).config else { panic!() };
        population.clone()
    };
    let icml = population(&text);
    let late = population(&format!("{text}\n[cerl]\nea_constants = \"late2019\"\n"));
    assert_eq!((icml.crossover_prob, icml.mutation_prob, icml.mut_frac), (0.15, 0.9, 0.05));
    assert_eq!(
        (late.crossover_prob, late.mutation_prob, late.mut_strength, late.mut_frac),
        (0.01, 0.2, 0.02, 0.03)
    );
    assert_eq!((late.super_mut_strength, late.super_mut_prob, late.reset_prob), (1.0, 0.1, 0.1));
    assert_eq!(
        (late.pop_size, late.hidden.clone(), late.elites()),
        (icml.pop_size, icml.hidden.clone(), icml.elites())
    );
}

/// The one measurement rule and extension, as resolution sees them: TD3's and SAC's cells
/// do not depend on `eval.budget` (their hashes stay), C2HRL's reading and the budget rule
/// go together or are refused naming the key, and a cell's lineage leaves only its budget out.
#[test]
fn the_budget_rule_enters_only_the_cells_it_changes_and_extension_follows_the_lineage() {
    let hard =
        "[eval]\nbudget = \"hard\"\n[c2hrl]\neval_policy = \"deployed\"\ngrowth_horizon_steps = 1_000_000\n";
    let soft = parse(GOOD, PAPER_PROFILE).unwrap();
    let measured = parse(&format!("{GOOD}{hard}"), PAPER_PROFILE).unwrap();
    let td3 = Cell::plain(TaskId::Hopper, MethodName::Td3, 0);
    let c2hrl = Cell::plain(TaskId::Hopper, MethodName::C2hrl, 0);
    assert_eq!(soft.resolved(&td3).hash(), measured.resolved(&td3).hash(), "TD3's hash moved");
    assert_ne!(soft.resolved(&c2hrl).hash(), measured.resolved(&c2hrl).hash());
    assert_eq!(measured.resolved(&c2hrl).eval_episodes(), 5, "deployed: the curve's episodes");
    assert!(measured.resolved(&c2hrl).extends().is_ok());
    assert!(soft.resolved(&c2hrl).extends().unwrap_err().to_string().contains("eval_policy = deployed"));
    let no_horizon =
        parse(&format!("{GOOD}{}", hard.replace("growth_horizon_steps = 1_000_000\n", "")), PAPER_PROFILE);
    assert!(
        no_horizon
            .unwrap()
            .resolved(&c2hrl)
            .extends()
            .unwrap_err()
            .to_string()
            .contains("growth_horizon_steps")
    );
    let longer =
        parse(&format!("{}{hard}", GOOD.replace("1_000_000\n", "2_000_000\n")), PAPER_PROFILE).unwrap();
    assert_eq!(longer.resolved(&c2hrl).lineage_hash(), measured.resolved(&c2hrl).lineage_hash());
    assert_ne!(longer.resolved(&c2hrl).hash(), measured.resolved(&c2hrl).hash());
    let other_seed = Cell::plain(TaskId::Hopper, MethodName::C2hrl, 1);
    assert_ne!(measured.resolved(&other_seed).lineage_hash(), measured.resolved(&c2hrl).lineage_hash());
    let deployed_alone = error(&format!("{GOOD}[c2hrl]\neval_policy = \"deployed\"\n"));
    assert!(
        deployed_alone.contains("c2hrl.eval_policy") && deployed_alone.contains("hard"),
        "{deployed_alone}"
    );
    let hard_alone = error(&format!("{GOOD}[eval]\nbudget = \"hard\"\n"));
    assert!(hard_alone.contains("eval.budget") && hard_alone.contains("deployed"), "{hard_alone}");
}

/// Every configuration key a doc comment names in backticks (`td3.tau`, `c2hrl.hm.mix`) is one
/// the experiment file accepts: set in a file, it is never refused as unknown.
#[test]
fn doc_comments_name_only_real_keys() {
    // The file's sections, and the spec's older spellings (`ucb.*`, `hm.*`), which must not
    // come back.
    const SECTIONS: [&str; 16] = [
        "td3",
        "sac",
        "ea",
        "cerl",
        "c2hrl",
        "eval",
        "checkpoint",
        "run",
        "report",
        "policies",
        "diagnostics",
        "metrics",
        "ucb",
        "hm",
        "selection",
        "env",
    ];
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut keys = std::collections::BTreeSet::new();
    let mut stack: Vec<std::path::PathBuf> =
        ["algorithms/src", "harness/src", "src"].iter().map(|d| root.join(d)).collect();
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let docs =
                text.lines().map(str::trim_start).filter(|l| l.starts_with("///") || l.starts_with("//!"));
            for line in docs {
                for quoted in line.split('`').skip(1).step_by(2) {
                    let Some((section, rest)) = quoted.split_once('.') else { continue };
                    let is_key = !rest.is_empty()
                        && rest
                            .chars()
                            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '.');
                    if SECTIONS.contains(&section) && is_key {
                        keys.insert((quoted.to_owned(), path.display().to_string()));
                    }
                }
            }
        }
    }
    assert!(keys.len() > 30, "only {} keys found in doc comments", keys.len());
    let mut unknown = Vec::new();
    for (key, file) in &keys {
        let (table, name) = key.rsplit_once('.').unwrap();
        // A value of the wrong type on purpose: the parser names a known key's type, and an
        // unknown key as unknown.
        let text = format!("{GOOD}\n[{table}]\n{name} = {{ probe = 1 }}\n");
        let refused = match parse(&text, PAPER_PROFILE) {
            Ok(_) => continue,
            Err(error) => error.to_string(),
        };
        if refused.contains("unknown key") || refused.contains("unknown field") {
            // `c2hrl.hm` is a table of its own: `[c2hrl] hm = {…}` names it as a key.
            let as_table = parse(&format!("{GOOD}\n[{key}]\n"), PAPER_PROFILE);
            if as_table.is_err() {
                unknown.push(format!("{file}: `{key}` ({refused})"));
            }
        }
    }
    assert!(unknown.is_empty(), "doc comments name keys the file does not have:\n{}", unknown.join("\n"));
}

/// A variant's `[eval]` is its cells' evaluation, unless the profile sets its own.
#[test]
fn a_variant_evaluates_with_its_own_episodes_unless_the_profile_overrides() {
    let text =
        format!("{GOOD}\n[[variants]]\nname = \"td3-long-eval\"\nmethod = \"td3\"\neval.episodes = 9\n");
    let paper = parse(&text, PAPER_PROFILE).unwrap();
    let cell = paper.cells.iter().find(|c| c.variant.to_string() == "td3-long-eval").unwrap();
    assert_eq!(paper.resolved(cell).eval.episodes, 9);
    let quick = parse(&text.replace("seeds = [0]\n", "seeds = [0]\neval_episodes = 2\n"), "quick").unwrap();
    let cell = quick.cells.iter().find(|c| c.variant.to_string() == "td3-long-eval").unwrap();
    assert_eq!(quick.resolved(cell).eval.episodes, 2);
}

/// The keys that replaced matching on a preset (`td3.delay_counter`, `td3.schedule`,
/// `sac.init`, `sac.critics`, `sac.log_std`, `sac.squash`, `sac.schedule`) are left out of a
/// cell's record while they hold their preset's value, so that every cell hashed before they
/// existed keeps its hash; an override is recorded and makes another cell.
#[test]
fn behaviour_keys_are_recorded_only_where_they_differ_from_their_preset() {
    const NEW_KEYS: [&str; 6] = ["delay_counter", "schedule", "init", "critics", "log_std", "squash"];
    let presets = r#"
name = "presets"
tasks = ["hopper"]
methods = ["td3", "sac", "c2hrl", "cerl"]
seeds = [0]
total_steps = 100_000

[[variants]]
name = "td3-repo2023"
method = "td3"
td3.preset = "repo2023"

[[variants]]
name = "sac-spinup2020"
method = "sac"
sac.preset = "spinup2020"
"#;
    let e = parse(presets, PAPER_PROFILE).unwrap();
    for cell in &e.cells {
        let json = e.resolved(cell).to_json().to_string();
        for key in NEW_KEYS {
            assert!(!json.contains(&format!("\"{key}\"")), "{key} recorded in {}: {json}", cell.variant);
        }
    }
    let overridden =
        format!("{presets}\n[td3]\ndelay_counter = \"global\"\n[sac]\ncritics = \"twin_q_targets\"\n");
    let o = parse(&overridden, PAPER_PROFILE).unwrap();
    for (plain, changed) in e.cells.iter().zip(&o.cells) {
        let (before, after) = (e.resolved(plain), o.resolved(changed));
        let json = after.to_json().to_string();
        match plain.variant.as_str() {
            "td3" | "sac" | "c2hrl" => {
                assert_ne!(before.hash(), after.hash(), "{}", plain.variant);
                let key = if plain.variant.as_str() == "sac" { "critics" } else { "delay_counter" };
                assert!(json.contains(&format!("\"{key}\"")), "{json}");
            }
            // repo2023 counts globally and spinup2020 has twin Q targets already; CERL's
            // learners take no `td3.*` keys.
            _ => assert_eq!(before.hash(), after.hash(), "{}", plain.variant),
        }
    }
}

/// An error names the file and the key, and keeps its cause typed: a program can match on
/// it, and walk to it through `source()`.
#[test]
fn an_invalid_key_keeps_its_cause_typed_under_the_file_and_the_key() {
    let err = parse(&format!("{GOOD}\n[td3]\npreset = \"paper2030\"\n"), PAPER_PROFILE).unwrap_err();
    let ConfigError::Invalid { key, problem: Problem::Resolve(cause), .. } = &err else { panic!("{err:?}") };
    let ResolveError::Preset(unknown) = cause.as_ref() else { panic!("{cause:?}") };
    assert_eq!((key.as_str(), unknown.kind, unknown.name.as_str()), ("td3", "TD3 preset", "paper2030"));
    let source = std::error::Error::source(&err).expect("the problem is the source");
    assert_eq!(source.to_string(), unknown.to_string());
    let range = parse(&format!("{GOOD}\n[td3]\ntau = 2.0\n"), PAPER_PROFILE).unwrap_err();
    assert!(
        matches!(&range, ConfigError::Invalid { key, problem: Problem::OutOfRange(_), .. } if key == "td3.tau"),
        "{range:?}"
    );
}
