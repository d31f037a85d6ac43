//! C1–C6, each decided by its pre-registered test (the header of `experiments/claims.toml`).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::super::paper;
use super::super::runs::{Iteration, Runs};
use super::super::stats::{ALPHA, std_ddof0};
use super::comparison::{Comparison, Verdict, compare, pooled, std_ratio_interval, values};
use super::per_seed::Statistics;
use super::{
    ABLATIONS, BASELINES, ClaimResult, DOMINANT_SHARE, OTHER_BASELINE, PAPER_BEST_BASELINE, SEEDS,
    TD3_FAILS_BELOW, TD3_LEARNS_ABOVE, adjust,
};

/// Every (task, other) pair, tasks outermost.
pub(super) fn pairs<'a>(
    tasks: &'a [&'a str],
    others: &'a [&'a str],
) -> impl Iterator<Item = (&'a str, &'a str)> + 'a {
    tasks.iter().flat_map(move |t| others.iter().map(move |o| (*t, *o)))
}

/// The verdict of "C2HRL above the other in each of `expected` comparisons" (C1, C1-CERL):
/// supported if every one is significant upward at 0.05 (an intersection-union test, no Holm
/// step), reversed if some is significant downward after Holm's step, which it applies in
/// place; missing if a comparison is.
pub(super) fn above_in_every_comparison(comparisons: &mut [Comparison], expected: usize) -> Verdict {
    let complete = comparisons.len() == expected;
    let all_up = complete && comparisons.iter().all(|c| c.p < ALPHA && c.difference > 0.0);
    adjust(comparisons);
    if !complete {
        Verdict::Missing
    } else if all_up {
        Verdict::Supported
    } else if comparisons.iter().any(|c| c.significant() && c.difference < 0.0) {
        Verdict::Reversed
    } else {
        Verdict::Inconclusive
    }
}

/// The verdict of "C2HRL behind the other in each of `expected` comparisons" (C3's "slower
/// early", C3-CERL), after Holm's step, which it applies in place: supported if every one is
/// significant downward, contradicted if any is significant upward; missing if a
/// comparison is.
pub(super) fn behind_in_every_comparison(comparisons: &mut [Comparison], expected: usize) -> Verdict {
    adjust(comparisons);
    if comparisons.len() < expected {
        Verdict::Missing
    } else if comparisons.iter().any(|c| c.significant() && c.difference > 0.0) {
        Verdict::Contradicted
    } else if comparisons.iter().all(|c| c.significant() && c.difference < 0.0) {
        Verdict::Supported
    } else {
        Verdict::Inconclusive
    }
}

/// C1: C2HRL above every baseline on each task.
pub(super) fn c1(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let m = tasks.len() * BASELINES.len();
    // The detectable difference at 0.05/m, Holm's strictest step over the claim's m tests
    // (the protocol's rule for every claim; "supported" itself takes each at 0.05).
    let mut c1: Vec<Comparison> = pairs(tasks, &BASELINES)
        .filter_map(|(t, b)| {
            compare(
                format!("{t}: C2HRL − {b} (final)"),
                &final_of(t, "c2hrl"),
                &final_of(t, b),
                false,
                pooled(t, "c2hrl", b),
                m,
            )
        })
        .collect();
    let verdict = above_in_every_comparison(&mut c1, m);
    // The secondary statistic beside it, descriptive (no Holm step, no verdict).
    let auc_of = |t: &str, v: &str| values(stats, t, v, |s| s.auc);
    c1.extend(pairs(tasks, &BASELINES).filter_map(|(t, b)| {
        let what = format!("{t}: C2HRL − {b} (auc, descriptive)");
        compare(what, &auc_of(t, "c2hrl"), &auc_of(t, b), false, pooled(t, "c2hrl", b), 1)
    }));
    ClaimResult {
        id: "C1",
        verdict,
        comparisons: c1,
        note:
            "supported needs all four at 0.05 (an intersection-union test); reversed uses Holm over the four"
                .into(),
    }
}

/// C2: TD3 and SAC ordered in opposite directions on the two tasks.
pub(super) fn c2(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let mut c2: Vec<Comparison> = tasks
        .iter()
        .filter_map(|t| {
            compare(
                format!("{t}: TD3 − SAC (final)"),
                &final_of(t, "td3"),
                &final_of(t, "sac"),
                false,
                pooled(t, "td3", "sac"),
                tasks.len(),
            )
        })
        .collect();
    adjust(&mut c2);
    let verdict = if c2.len() < tasks.len() {
        Verdict::Missing
    } else if c2.iter().all(Comparison::significant) {
        let signs: Vec<bool> = c2.iter().map(|c| c.difference > 0.0).collect();
        if signs.iter().any(|s| *s) && signs.iter().any(|s| !*s) {
            Verdict::Supported
        } else {
            Verdict::Reversed
        }
    } else {
        Verdict::Inconclusive
    };
    ClaimResult { id: "C2", verdict, comparisons: c2, note: "Holm over the two tasks".into() }
}

/// C3: slower early than the paper's best baseline; the end is not testable here.
pub(super) fn c3(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let m = PAPER_BEST_BASELINE.iter().filter(|(t, _)| tasks.contains(t)).count();
    let mut c3 = at_comparisons(stats, tasks, &PAPER_BEST_BASELINE, &[(0, "100k")], Some(m));
    let early = behind_in_every_comparison(&mut c3, m);
    // Descriptive: the other baseline at 100k.
    c3.extend(at_comparisons(stats, tasks, &OTHER_BASELINE, &[(0, "100k")], None));
    ClaimResult {
        id: "C3 (slower early)",
        verdict: early,
        comparisons: c3,
        note: "Holm over the tasks; the other baseline, descriptive".into(),
    }
}

/// C3's second part, "better at the end": the paper's end is 1M steps, so it is not tested;
/// both baselines at 200k and 300k are its evidence so far, descriptive.
pub(super) fn c3_end(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let later = [(1, "200k"), (2, "300k")];
    let mut comparisons = at_comparisons(stats, tasks, &PAPER_BEST_BASELINE, &later, None);
    comparisons.extend(at_comparisons(stats, tasks, &OTHER_BASELINE, &later, None));
    ClaimResult {
        id: "C3 (better at the end)",
        verdict: Verdict::NotTestable,
        comparisons,
        note:
            "the paper's end is 1M steps; the evidence so far: both baselines at 200k and 300k (descriptive) \
               and the C2HRL − best baseline difference curve"
                .into(),
    }
}

/// C2HRL against one baseline per task on `at(x)` for the given points (index into `at`,
/// label): tested with Holm over `holm_over` comparisons, or, with `None`, descriptive (its
/// own test, no Holm step, and labelled so).
fn at_comparisons(
    stats: &Statistics,
    tasks: &[&str],
    baselines: &[(&str, &str)],
    points: &[(usize, &str)],
    holm_over: Option<usize>,
) -> Vec<Comparison> {
    let at_of = |t: &str, v: &str, k: usize| values(stats, t, v, move |s| s.at[k]);
    baselines
        .iter()
        .filter(|(t, _)| tasks.contains(t))
        .flat_map(|(t, b)| points.iter().map(move |&(k, x)| (*t, *b, k, x)))
        .filter_map(|(t, b, k, x)| {
            let descriptive = if holm_over.is_some() { "" } else { ", descriptive" };
            compare(
                format!("{t}: C2HRL − {b} (at {x}{descriptive})"),
                &at_of(t, "c2hrl", k),
                &at_of(t, b, k),
                false,
                pooled(t, "c2hrl", b),
                holm_over.unwrap_or(1),
            )
        })
        .collect()
}

/// C4: ablations ahead at 100k, C2HRL ahead at 300k; paired by seed.
pub(super) fn c4(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let at_of = |t: &str, v: &str, k: usize| values(stats, t, v, move |s| s.at[k]);
    let mut c4: Vec<Comparison> = Vec::new();
    for t in tasks {
        for a in ABLATIONS {
            c4.extend(compare(
                format!("{t}: {a} − C2HRL (at 100k, paired)"),
                &at_of(t, a, 0),
                &at_of(t, "c2hrl", 0),
                true,
                pooled(t, "c2hrl", a),
                8,
            ));
            c4.extend(compare(
                format!("{t}: C2HRL − {a} (at 300k, paired)"),
                &at_of(t, "c2hrl", 2),
                &at_of(t, a, 2),
                true,
                pooled(t, "c2hrl", a),
                8,
            ));
        }
    }
    let complete = c4.len() == tasks.len() * ABLATIONS.len() * 2;
    adjust(&mut c4);
    let verdict = if !complete {
        Verdict::Missing
    } else if c4.iter().any(|c| c.significant() && c.difference < 0.0) {
        Verdict::Contradicted
    } else if c4.iter().all(|c| c.significant() && c.difference > 0.0) {
        Verdict::Supported
    } else {
        Verdict::Inconclusive
    };
    ClaimResult {
        id: "C4",
        verdict,
        comparisons: c4,
        note: "Holm over the 8 paired tests: ablations ahead at 100k, C2HRL ahead at 300k".into(),
    }
}

/// C4's Table 4 part, "a higher mean and a smaller std" at 1M: not testable here; the std
/// (ddof 0) of `final` across seeds, C2HRL's against each ablation's, is reported with a
/// bootstrap interval of the ratio, outside any verdict.
pub(super) fn c4_spread(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let stds: Vec<String> = pairs(tasks, &ABLATIONS)
        .map(|(t, a)| {
            let seeds = |v: &str| final_of(t, v).values().copied().collect::<Vec<_>>();
            let (ours, theirs) = (seeds("c2hrl"), seeds(a));
            let (low, high) = std_ratio_interval(&ours, &theirs, &format!("{t}/{a}"));
            format!(
                "{t}: std C2HRL {:.0} vs {a} {:.0}, ratio {:.2} [{low:.2}, {high:.2}]",
                std_ddof0(&ours),
                std_ddof0(&theirs),
                std_ddof0(&ours) / std_ddof0(&theirs)
            )
        })
        .collect();
    ClaimResult {
        id: "C4 (Table 4: higher mean, smaller std)",
        verdict: Verdict::NotTestable,
        comparisons: Vec::new(),
        note: format!("Table 4 is at 1M steps; the std of `final` at this budget: {}", stds.join("; ")),
    }
}

/// Each agent's environment steps in a run's completed iterations (the iteration the budget
/// cuts is never logged), and their total.
pub(super) fn steps_by_agent(log: &[Iteration]) -> (BTreeMap<&str, u64>, u64) {
    let mut by_agent: BTreeMap<&str, u64> = BTreeMap::new();
    for i in log {
        *by_agent.entry(i.agent_name.as_str()).or_default() += i.steps;
    }
    (by_agent, log.iter().map(|i| i.steps).sum())
}

/// A run's top agent, `None` on a tie for the top, with its share.
pub(super) fn top_agent(log: &[Iteration]) -> (Option<String>, f64, bool, bool) {
    let (by_agent, total) = steps_by_agent(log);
    let most = by_agent.values().copied().max().unwrap_or(0);
    let tops: Vec<&str> = by_agent.iter().filter(|(_, s)| **s == most).map(|(a, _)| *a).collect();
    let top = (tops.len() == 1).then(|| tops[0].to_owned());
    // Integer steps: exactly half is neither above nor below 0.5.
    (top, most as f64 / total.max(1) as f64, 2 * most > total, 2 * most < total)
}

/// The iterations of `log` that end within `budget` steps (a cell extended past the
/// experiment's budget is read as its first `budget` steps).
fn within(log: &[Iteration], budget: usize) -> &[Iteration] {
    &log[..log.partition_point(|i| i.total_steps as usize <= budget)]
}

/// C5: one agent takes most of the steps in every run (C5a), and which (C5b, in the note);
/// beside each run, the paper's top agent for that seed number (Table 3, descriptive only).
pub(super) fn c5(runs: &Runs, tasks: &[&str], budget: usize) -> ClaimResult {
    let mut lines = Vec::new();
    let (mut dominated, mut below, mut total) = (0, 0, 0);
    let mut c5b = Vec::new();
    for t in tasks {
        let tops: Vec<(u64, Option<String>)> = runs
            .selections
            .iter()
            .filter(|(k, _)| k.is(t, "c2hrl"))
            .map(|(k, log)| {
                let (top, share, above, under) = top_agent(within(log, budget));
                total += 1;
                dominated += usize::from(above);
                below += usize::from(under);
                let paper_top = paper::table3_top(t, k.seed).unwrap_or("none");
                lines.push(format!(
                    "{t} seed {}: {} {share:.2} (paper: {paper_top})",
                    k.seed,
                    top.as_deref().unwrap_or("(tie)")
                ));
                (k.seed, top)
            })
            .collect();
        // A tie counts for no agent.
        let count = |agent: &str| tops.iter().filter(|(_, a)| a.as_deref() == Some(agent)).count();
        let distinct =
            tops.iter().filter_map(|(_, a)| a.as_deref()).collect::<std::collections::BTreeSet<_>>().len();
        c5b.push((tops.len() == SEEDS).then(|| match *t {
            "walker2d" => count("td3") >= 4,
            "hopper" => distinct >= 2,
            _ => true,
        }));
    }
    let c5a = if total < SEEDS * tasks.len() {
        Verdict::Missing
    } else if dominated == total {
        Verdict::Supported
    } else if below >= 3 {
        Verdict::Contradicted
    } else {
        Verdict::Inconclusive
    };
    let which = match c5b.iter().copied().collect::<Option<Vec<bool>>>() {
        None => "C5b: missing runs",
        Some(all) if all.iter().all(|b| *b) => "C5b supported",
        Some(all) if all.iter().all(|b| !*b) => "C5b contradicted",
        Some(_) => "C5b inconclusive",
    };
    ClaimResult {
        id: "C5",
        verdict: c5a,
        comparisons: Vec::new(),
        note: format!(
            "C5a (top share > {DOMINANT_SHARE} in every run); {which}; top agents: {}",
            lines.join(", ")
        ),
    }
}

/// C6: Hopper seeds where TD3 alone fails and the pool's TD3 learns (counts, no verdict).
/// A seed with only one of the two runs is named as missing.
pub(super) fn c6(runs: &Runs, stats: &Statistics, budget: usize) -> ClaimResult {
    let td3 = values(stats, "hopper", "td3", |s| s.final_return);
    let pool: BTreeMap<u64, Option<f64>> = runs
        .selections
        .iter()
        .filter(|(k, _)| k.is("hopper", "c2hrl"))
        .map(|(k, log)| {
            let latest = within(log, budget).iter().rev().find(|i| i.agent_name == "td3").map(|i| i.fitness);
            (k.seed, latest)
        })
        .collect();
    let seeds: std::collections::BTreeSet<u64> = td3.keys().chain(pool.keys()).copied().collect();
    let (mut lines, mut missing) = (Vec::new(), Vec::new());
    let (mut fails, mut learns, mut both) = (0, 0, 0);
    for seed in &seeds {
        let (Some(alone), Some(Some(pooled))) = (td3.get(seed), pool.get(seed)) else {
            missing.push(seed.to_string());
            continue;
        };
        let (failed, learned) = (*alone < TD3_FAILS_BELOW, *pooled > TD3_LEARNS_ABOVE);
        fails += usize::from(failed);
        learns += usize::from(learned);
        both += usize::from(failed && learned);
        lines.push(format!(
            "seed {seed}: TD3 alone {alone:.0}, in the pool {pooled:.0}{}",
            if failed && learned { " (shown)" } else { "" }
        ));
    }
    let complete = seeds.len() - missing.len();
    let mut note = format!(
        "of {complete} seeds: TD3 alone fails (final < {TD3_FAILS_BELOW:.0}) in {fails}, the pool's TD3 learns \
         (latest FITNESS > {TD3_LEARNS_ABOVE:.0}) in {learns}, both in {both}; {}",
        lines.join("; ")
    );
    if !missing.is_empty() {
        let _ = write!(note, "; missing a run: seed {}", missing.join(", "));
    }
    ClaimResult { id: "C6", verdict: Verdict::Descriptive, comparisons: Vec::new(), note }
}
