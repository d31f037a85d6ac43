//! The claims' tests: each claim's decision on synthetic runs built to support or contradict it.

use super::per_seed::paper_reading;
use super::*;
use crate::output::report::runs::{Iteration, RunKey};
use algorithms::evaluation::EvalPoint;

const TOTAL: usize = 300_000;
const FREQ: usize = 5_000;

/// A curve on the grid from `value(step)`, with a per-seed wobble so that no test is
/// degenerate.
fn curve(value: impl Fn(usize) -> f64, wobble: f64) -> Vec<EvalPoint> {
    (0..=TOTAL / FREQ)
        .map(|k| EvalPoint {
            env_steps: k * FREQ,
            mean_return: value(k * FREQ) + wobble,
            episode_returns: vec![],
            episode_lengths: vec![],
        })
        .collect()
}

/// C2HRL rising from 0 to 3,000, its ablations flat at 2,000, SAC (the paper's best
/// baseline there) flat at 1,500 on Hopper and TD3 at 1,000, TD3 and SAC the other way round
/// on Walker2d; C2HRL's pool gives TD3 90% of Walker2d
/// and alternates between TD3 and SAC on Hopper.
fn runs() -> Runs {
    let mut runs = Runs::default();
    for task in ["hopper", "walker2d"] {
        for seed in 0..5_u64 {
            let w = |salt: u64| ((seed * 7 + salt * 3) % 5) as f64 * 20.0;
            let (td3, sac) = if task == "hopper" { (1_000.0, 1_500.0) } else { (1_500.0, 1_000.0) };
            let rising = |x: usize| 3_000.0 * x as f64 / TOTAL as f64;
            let rows: [(&str, Vec<EvalPoint>); 5] = [
                ("c2hrl", curve(rising, w(1))),
                ("c2hrl-hm", curve(|_| 2_000.0, w(2))),
                ("c2hrl-gc", curve(|_| 2_000.0, w(3))),
                ("td3", curve(|_| td3, w(4))),
                ("sac", curve(|_| sac, w(5))),
            ];
            for (variant, points) in rows {
                runs.curves.insert(RunKey::new(task, variant, seed), points);
            }
            let top = if task == "walker2d" || seed % 2 == 0 { "td3" } else { "sac" };
            let log: Vec<Iteration> = (1..=30_u64)
                .map(|k| {
                    let agent = match k {
                        1 => "td3",
                        2 => "sac",
                        3 => "ea",
                        _ => top,
                    };
                    Iteration {
                        agent_name: agent.into(),
                        forced: k <= 3,
                        steps: 10_000,
                        total_steps: k * 10_000,
                        fitness: 100.0 * k as f64 + w(6),
                    }
                })
                .collect();
            runs.selections.insert(RunKey::new(task, "c2hrl", seed), log);
        }
    }
    runs
}

#[test]
fn each_claim_follows_its_pre_registered_test() {
    let results = claims(&runs(), &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Fair);
    let verdict = |id: &str| results.iter().find(|r| r.id == id).unwrap().verdict;
    assert_eq!(verdict("C1"), Verdict::Supported, "C2HRL ends near 3,000, the baselines at 1,000-1,500");
    assert_eq!(verdict("C2"), Verdict::Supported, "SAC leads on Hopper, TD3 on Walker2d");
    assert_eq!(verdict("C3 (slower early)"), Verdict::Supported, "C2HRL is near 1,000 at 100k, below 1,500");
    assert_eq!(verdict("C4"), Verdict::Supported, "ablations at 2,000: ahead at 100k, behind at 300k");
    assert_eq!(verdict("C5"), Verdict::Supported, "every run's top agent holds 27 of 30 iterations or more");
    assert!(results.iter().find(|r| r.id == "C5").unwrap().note.contains("C5b supported"));
    assert_eq!(verdict("C6"), Verdict::Descriptive);
    // The parts the paper states at 1M have rows of their own, never a test.
    assert_eq!(verdict("C3 (better at the end)"), Verdict::NotTestable);
    // Its evidence so far is both baselines at 200k and 300k, apart from "slower early"'s.
    let part = |id: &str| &results.iter().find(|r| r.id == id).unwrap().comparisons;
    let end: Vec<&str> = part("C3 (better at the end)").iter().map(|c| c.what.as_str()).collect();
    assert_eq!(end.len(), 8, "{end:?}");
    assert!(end.iter().all(|w| w.contains("at 200k, descriptive") || w.contains("at 300k, descriptive")));
    assert!(part("C3 (slower early)").iter().all(|c| c.what.contains("at 100k")));
    assert_eq!(verdict("C4 (Table 4: higher mean, smaller std)"), Verdict::NotTestable);
    let spread = &results.iter().find(|r| r.id.starts_with("C4 (Table 4")).unwrap().note;
    assert!(spread.contains("ratio") && !spread.contains("NaN"), "{spread}");
    let c1 = &results[0].comparisons;
    assert_eq!(c1.len(), 8, "four on final, four on auc");
    let c1 = &c1[..4];
    assert!(c1.iter().all(|c| c.n == (5, 5) && c.permutation_p < 0.01 && c.detectable.is_finite()));
    assert!(c1.iter().all(|c| c.improvement.point == 1.0 && c.detectable_observed < c.difference));
    assert!(c1.iter().all(|c| !c.exact_only));
    // C1's detectable difference is at 0.05/4 (Holm's strictest step over its four tests), on
    // the paper's std made a sample std: Hopper, C2HRL 125 and SAC 139 (ddof 0 over 5 runs).
    let sigma = (f64::midpoint(125.0_f64.powi(2), 139.0_f64.powi(2)) * 5.0 / 4.0).sqrt();
    let expected = crate::output::report::inference::detectable_difference(sigma, 5, 5, 0.05 / 4.0, 0.8);
    let hopper_sac = c1.iter().find(|c| c.what.starts_with("hopper: C2HRL − sac")).unwrap();
    assert!((hopper_sac.detectable - expected).abs() < 1e-9, "{} against {expected}", hopper_sac.detectable);
    // C5 names the paper's top agent of each seed beside ours (Table 3: Hopper seed 2, SAC).
    let c5 = &results.iter().find(|r| r.id == "C5").unwrap().note;
    assert!(c5.contains("hopper seed 2: td3 0.93 (paper: sac)"), "{c5}");
    // C6 counts: TD3 alone ends near 1,000, not below it, so it fails in no seed.
    let c6 = &results.iter().find(|r| r.id == "C6").unwrap().note;
    assert!(c6.starts_with("of 5 seeds: TD3 alone fails (final < 1000) in 0"), "{c6}");
}

/// An ablation that is C2HRL's run to the bit up to 100k (they share every stream until
/// their choices part) has no spread in its paired differences there: the exact sign-flip
/// test decides (p = 1 for no difference), not a missing comparison; nor a constant shift.
#[test]
fn a_comparison_without_spread_is_decided_by_the_exact_test() {
    let mut runs = runs();
    for task in ["hopper", "walker2d"] {
        for seed in 0..5_u64 {
            let c2hrl = runs.curves[&RunKey::new(task, "c2hrl", seed)].clone();
            let shifted: Vec<EvalPoint> =
                c2hrl.iter().map(|p| EvalPoint { mean_return: p.mean_return + 50.0, ..p.clone() }).collect();
            runs.curves.insert(RunKey::new(task, "c2hrl-gc", seed), c2hrl);
            runs.curves.insert(RunKey::new(task, "c2hrl-hm", seed), shifted);
        }
    }
    let results = claims(&runs, &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Fair);
    let c4 = results.iter().find(|r| r.id == "C4").unwrap();
    assert_eq!(c4.comparisons.len(), 8, "no comparison missing");
    assert_ne!(c4.verdict, Verdict::Missing);
    let row = |what: &str| c4.comparisons.iter().find(|c| c.what == what).unwrap();
    let same = row("hopper: c2hrl-gc − C2HRL (at 100k, paired)");
    assert!(same.exact_only && same.p == 1.0 && same.interval == (0.0, 0.0), "{same:?}");
    // Five equal differences of 50: only the two all-same-sign flips are as extreme, 2/32.
    let shift = row("hopper: c2hrl-hm − C2HRL (at 100k, paired)");
    assert!(shift.exact_only && (shift.p - 2.0 / 32.0).abs() < 1e-12, "{shift:?}");
    assert!((shift.difference - 50.0).abs() < 1e-9 && shift.interval.0 == shift.interval.1, "{shift:?}");
    let table = markdown(&results, &results);
    assert!(table.contains("(exact: no spread)"), "{table}");
    // A paired row counts pairs; an unpaired one both sides.
    let paired_row = table.lines().find(|l| l.contains("(at 100k, paired)")).unwrap();
    assert!(paired_row.contains("| 5 pairs |"), "{paired_row}");
    assert!(table.lines().any(|l| l.contains("(final)") && l.contains("| 5 vs 5 |")), "{table}");
}

/// The per-seed table lists every primary method on every task, each seed's statistics in
/// seed order, as the comparisons read them.
#[test]
fn every_run_s_statistics_are_listed_by_seed() {
    let runs = runs();
    let methods = ["c2hrl", "c2hrl-hm", "c2hrl-gc", "td3", "sac"];
    let table = per_seed_markdown(&runs, &["hopper", "walker2d"], (TOTAL, FREQ), &methods);
    assert!(
        table.starts_with("| task | method | seeds | final | at(100k) | at(200k) | at(300k) | auc |"),
        "{table}"
    );
    let stats = statistics(&runs, TOTAL, FREQ, Reading::Fair);
    let hopper_td3 = &stats[&("hopper".to_owned(), "td3".to_owned())];
    let finals: Vec<String> = hopper_td3.values().map(|s| format!("{:.0}", s.final_return)).collect();
    let row = table.lines().find(|l| l.starts_with("| hopper | TD3 |")).unwrap();
    assert!(row.contains(&format!("| 0, 1, 2, 3, 4 | {} |", finals.join(", "))), "{row}");
    assert_eq!(table.lines().count(), 2 + 2 * methods.len(), "{table}");
}

/// A FITNESS that is not a number makes the paper's reading missing from there on, and the
/// claims that need it missing, instead of passing over it.
#[test]
fn a_fitness_that_is_not_a_number_is_missing_under_the_paper_s_reading() {
    let mut runs = runs();
    let log = runs.selections.get_mut(&RunKey::new("hopper", "c2hrl", 0)).unwrap();
    log.last_mut().unwrap().fitness = f64::NAN;
    let read = paper_reading(&runs.selections[&RunKey::new("hopper", "c2hrl", 0)], TOTAL, FREQ).unwrap();
    assert!(read.final_return.is_nan(), "{read:?}");
    let results = claims(&runs, &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Paper);
    assert_eq!(results[0].verdict, Verdict::Missing, "C1 lacks Hopper seed 0's C2HRL");
}

/// The std ratio's interval keeps the resamples whose second side has no spread (an
/// infinite ratio, the largest draws): here a third of them, so the upper bound is infinite.
#[test]
fn the_std_ratio_interval_keeps_infinite_ratios() {
    let (low, high) =
        comparison::std_ratio_interval(&[1.0, 2.0, 3.0, 4.0, 5.0], &[1.0, 1.0, 1.0, 1.0, 2.0], "t");
    assert!(low.is_finite() && high == f64::INFINITY, "[{low}, {high}]");
}

/// The paper's reading replaces C2HRL's curve by the best latest FITNESS of its log
/// (here rising to 3,000 at 300k as well), and a reversed world reverses C1.
#[test]
fn the_paper_s_reading_comes_from_the_iteration_log_and_reversals_are_named() {
    let runs = runs();
    let log = &runs.selections[&RunKey::new("hopper", "c2hrl", 0)];
    let read = paper_reading(log, TOTAL, FREQ).unwrap();
    // FITNESS 100·k + 60 after iteration k (seed 0's wobble): at 255k, 260k, ..., 300k the
    // latest is iteration 25, 26, 26, 27, ..., 30.
    assert!((read.final_return - 2_810.0).abs() < 1e-9, "{read:?}");
    let mut reversed = runs.clone();
    for (key, curve) in &mut reversed.curves {
        if key.variant == "c2hrl" {
            for p in curve.iter_mut() {
                p.mean_return = 100.0 + p.mean_return / 100.0;
            }
        }
    }
    let results = claims(&reversed, &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Fair);
    assert_eq!(results[0].verdict, Verdict::Reversed);
    let c4 = results.iter().find(|r| r.id == "C4").unwrap();
    assert_eq!(c4.verdict, Verdict::Contradicted, "C2HRL below its ablations at 300k");
    let mut missing = runs;
    missing.curves.retain(|k, _| k.variant != "sac");
    assert_eq!(
        claims(&missing, &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Fair)[0].verdict,
        Verdict::Missing
    );
}

/// The claims' figures for the claims experiment: per task the Figure 3 and Figure 4 shapes
/// and the difference curve against the paper's best baseline, each as PNG and SVG, named in
/// the README text.
#[test]
fn the_claims_figures_are_drawn_for_every_task() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/claims.toml");
    let experiment = crate::experiment::Experiment::load(&file, crate::experiment::PAPER_PROFILE).unwrap();
    // C2HRL_KEEP_FIGURES=<folder> keeps them, to look at.
    let temp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("C2HRL_KEEP_FIGURES")
        .map_or_else(|| temp.path().to_owned(), std::path::PathBuf::from);
    std::fs::create_dir_all(&dir).unwrap();
    let mut readme = String::new();
    let files =
        crate::output::report::report_figures::claims(&experiment, &runs(), &dir, &mut readme).unwrap();
    for task in ["hopper", "walker2d"] {
        for stem in ["figure3", "figure4", "difference"] {
            for extension in ["png", "svg"] {
                let path = dir.join(format!("claims-{stem}-{task}.{extension}"));
                assert!(files.contains(&path) && path.exists(), "{}", path.display());
            }
            assert!(readme.contains(&format!("claims-{stem}-{task}.png")), "{readme}");
        }
    }
}

/// CERL's secondary analysis: absent without CERL's runs; with CERL flat at 2,500 on both
/// tasks (above TD3 and SAC everywhere, below C2HRL's end near 3,000, above its 100k value
/// near 1,000), C1-CERL is supported, C2-CERL contradicted, C3-CERL supported.
#[test]
fn cerl_s_secondary_analysis_follows_its_pre_registered_tests() {
    let mut runs = runs();
    let grid = (TOTAL, FREQ);
    assert!(cerl_secondary(&runs, &["hopper", "walker2d"], grid, Reading::Fair).is_empty());
    for task in ["hopper", "walker2d"] {
        for seed in 0..5_u64 {
            let wobble = ((seed * 7 + 11) % 5) as f64 * 20.0;
            runs.curves.insert(RunKey::new(task, "cerl", seed), curve(|_| 2_500.0, wobble));
        }
    }
    let results = cerl_secondary(&runs, &["hopper", "walker2d"], grid, Reading::Fair);
    let verdict = |id: &str| results.iter().find(|r| r.id.starts_with(id)).unwrap().verdict;
    assert_eq!(verdict("C1-CERL"), Verdict::Supported);
    assert_eq!(verdict("C2-CERL"), Verdict::Contradicted);
    assert_eq!(verdict("C3-CERL"), Verdict::Supported);
    let primary = claims(&runs, &["hopper", "walker2d"], grid, Reading::Fair);
    assert_eq!(primary[1].verdict, Verdict::Supported, "CERL never changes the primary C2");

    // CERL between TD3 and SAC: C2-CERL is the primary C2's verdict, not contradicted.
    for task in ["hopper", "walker2d"] {
        for seed in 0..5_u64 {
            let wobble = ((seed * 7 + 11) % 5) as f64 * 20.0;
            runs.curves.insert(RunKey::new(task, "cerl", seed), curve(|_| 1_250.0, wobble));
        }
    }
    let results = cerl_secondary(&runs, &["hopper", "walker2d"], grid, Reading::Fair);
    let c2 = results.iter().find(|r| r.id == "C2-CERL").unwrap();
    assert_eq!(c2.verdict, Verdict::Supported, "{}", c2.note);
    assert!(c2.note.contains("not contradicted by CERL"), "{}", c2.note);
}
