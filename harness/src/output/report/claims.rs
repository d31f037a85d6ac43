//! The paper's claims C1–C6, each decided by the test `experiments/claims.toml`'s header fixed
//! before the results existed: per-seed statistics of the curves, Welch's (or the paired)
//! t-test with Holm's correction within each claim, and a verdict. C2HRL is read two ways:
//! its fair curve (the deployed agent evaluated afresh) and the paper's reading (the best
//! latest FITNESS, from the iteration log); a claim counts as supported only under the first.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use algorithms::evaluation::EvalPoint;

use super::aggregate::{Interval, RESAMPLES, improvement_interval};
use super::inference::{
    detectable_difference, detectable_paired, holm, paired, permutation_p, sign_flip_p, welch_of,
};
use super::paper;
use super::runs::{Iteration, Runs};
use super::stats::{ALPHA, mean, quantile, std_ddof0};
use algorithms::seeding::stream;

/// The baselines of the primary analysis (fixed in the protocol).
pub const BASELINES: [&str; 2] = ["td3", "sac"];
/// The ablations of C4.
pub const ABLATIONS: [&str; 2] = ["c2hrl-hm", "c2hrl-gc"];
/// C3's best baseline per task, from the paper's Table 2 (Hopper: SAC 3599; Walker2d: TD3 4778),
/// and the other one, reported beside it.
const PAPER_BEST_BASELINE: [(&str, &str); 2] = [("hopper", "sac"), ("walker2d", "td3")];
const OTHER_BASELINE: [(&str, &str); 2] = [("hopper", "td3"), ("walker2d", "sac")];
/// Seeds per method and task: the protocol's n, below which a comparison is missing.
const SEEDS: usize = 5;
/// Evaluations in the primary statistic `final`.
const FINAL_EVALUATIONS: usize = 10;
/// C5's share (a run is dominated above it, computed on whole steps) and C6's thresholds
/// (Hopper's return for standing still is about 1,000).
const DOMINANT_SHARE: f64 = 0.5;
const TD3_FAILS_BELOW: f64 = 1_000.0;
const TD3_LEARNS_ABOVE: f64 = 2_000.0;

/// A run's statistics (the protocol's `final`, `auc` and `at(x)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerSeed {
    pub final_return: f64,
    pub auc: f64,
    /// at(x) for x = 100k, 200k, 300k (the budget's thirds): the mean of the evaluations at
    /// x − 2f, x − f and x.
    pub at: [f64; 3],
}

/// The latest score at or before `x` of a curve (§8's step function).
fn latest(points: &[(usize, f64)], x: usize) -> Option<f64> {
    points.iter().take_while(|(s, _)| *s <= x).last().map(|(_, v)| *v)
}

/// `PerSeed` of a curve given as (step, score) in step order, on the grid of `freq` up to
/// `total`; `None` without the grid points of `final`. An `at(x)` whose window has no score
/// yet, and `auc` without every grid point, are NaN (the paper's reading has no score before
/// its forced generation ends).
fn per_seed(points: &[(usize, f64)], total: usize, freq: usize) -> Option<PerSeed> {
    let grid: Vec<usize> = (1..=total / freq).map(|k| k * freq).collect();
    let scores: Vec<Option<f64>> = grid.iter().map(|&x| latest(points, x)).collect();
    let tail: Vec<f64> =
        scores[scores.len().saturating_sub(FINAL_EVALUATIONS)..].iter().copied().collect::<Option<_>>()?;
    // The budget's thirds on the grid: 100k, 200k and 300k at the protocol's 300k (a reduced
    // profile's thirds of its own budget).
    let thirds = [1, 2, 3].map(|k| k * total / 3 / freq * freq);
    let mut at = [f64::NAN; 3];
    for (slot, &x) in at.iter_mut().zip(&thirds) {
        let window: Option<Vec<f64>> = [x.saturating_sub(2 * freq), x.saturating_sub(freq), x]
            .iter()
            .map(|&s| latest(points, s))
            .collect();
        if let Some(window) = window {
            *slot = mean(&window);
        }
    }
    let auc = scores.iter().copied().collect::<Option<Vec<f64>>>().map_or(f64::NAN, |all| mean(&all));
    Some(PerSeed { final_return: mean(&tail), auc, at })
}

/// The fair reading: the measured curve itself.
fn fair(curve: &[EvalPoint], total: usize, freq: usize) -> Option<PerSeed> {
    let points: Vec<(usize, f64)> = curve.iter().map(|p| (p.env_steps, p.mean_return)).collect();
    // Measured at exactly every grid step, or not read: nothing carried forward.
    let on_grid = (0..=total / freq).all(|k| points.iter().any(|(s, _)| *s == k * freq));
    if !on_grid {
        return None;
    }
    per_seed(&points, total, freq)
}

/// The paper's reading (D-24): after each iteration, the best of the agents' latest FITNESS.
/// Defined once every agent has a logged FITNESS (the untrained one is not logged).
fn paper_reading(log: &[Iteration], total: usize, freq: usize) -> Option<PerSeed> {
    let mut latest_of: BTreeMap<&str, f64> = BTreeMap::new();
    let agents = log.iter().map(|i| i.agent_name.as_str()).collect::<std::collections::BTreeSet<_>>().len();
    let mut points = Vec::new();
    for iteration in log {
        latest_of.insert(&iteration.agent_name, iteration.fitness);
        if latest_of.len() == agents {
            points.push((
                iteration.total_steps as usize,
                latest_of.values().copied().fold(f64::NEG_INFINITY, f64::max),
            ));
        }
    }
    per_seed(&points, total, freq)
}

/// How C2HRL's runs are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    Fair,
    Paper,
}

/// Per-seed statistics by (task, variant), then by seed.
type Statistics = BTreeMap<(String, String), BTreeMap<u64, PerSeed>>;

/// Per-seed statistics of every (task, variant), by seed, under `reading` for C2HRL's variants.
fn statistics(runs: &Runs, total: usize, freq: usize, reading: Reading) -> Statistics {
    let mut out = Statistics::new();
    for (key, curve) in &runs.curves {
        let pooled = key.variant.starts_with("c2hrl");
        let value = match (reading, pooled) {
            (Reading::Paper, true) => {
                runs.selections.get(key).and_then(|log| paper_reading(log, total, freq))
            }
            _ => fair(curve, total, freq),
        };
        if let Some(value) = value {
            out.entry((key.task.clone(), key.variant.clone())).or_default().insert(key.seed, value);
        }
    }
    out
}

/// A verdict of the protocol's vocabulary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Supported,
    Contradicted,
    /// Significant against a claim the paper states at 1M, which its "slow at first" allows.
    Reversed,
    Inconclusive,
    /// Reported as counts, no verdict (C6).
    Descriptive,
    /// A comparison lacks a seed on either side, or holds a value that is not a number.
    Missing,
}

impl Verdict {
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Supported => "supported",
            Self::Contradicted => "contradicted",
            Self::Reversed => "reversed at this budget",
            Self::Inconclusive => "inconclusive",
            Self::Descriptive => "descriptive (no verdict)",
            Self::Missing => "missing runs",
        }
    }
}

/// One comparison of a claim: `x` against `y` on a statistic, expected positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub what: String,
    pub n: (usize, usize),
    pub difference: f64,
    pub interval: (f64, f64),
    pub p: f64,
    /// Holm-adjusted within the claim (equal to `p` where the protocol takes no Holm step).
    pub p_adjusted: f64,
    pub permutation_p: f64,
    /// The smallest difference the test detects with power 0.8, std from the paper's tables
    /// (a priori), and the same from the observed std (post hoc).
    pub detectable: f64,
    pub detectable_observed: f64,
    /// P(X > Y) with its 95% stratified-bootstrap interval (descriptive).
    pub improvement: Interval,
}

impl Comparison {
    fn significant(&self) -> bool {
        self.p_adjusted < ALPHA
    }
}

/// The values of `statistic` for (task, variant), by seed.
fn values(
    stats: &Statistics,
    task: &str,
    variant: &str,
    statistic: impl Fn(&PerSeed) -> f64,
) -> BTreeMap<u64, f64> {
    stats
        .get(&(task.to_owned(), variant.to_owned()))
        .map(|by_seed| by_seed.iter().map(|(s, v)| (*s, statistic(v))).collect())
        .unwrap_or_default()
}

/// The paper's std of `variant` on `task` (Tables 2 and 4), for the a priori detectable difference.
fn paper_std(task: &str, variant: &str) -> Option<f64> {
    paper::mean_std(paper::TABLE2, task, variant)
        .or_else(|| paper::mean_std(paper::TABLE4, task, variant))
        .map(|(_, s)| s)
}

/// Welch's comparison of `x` − `y` (or the paired one by seed), before the claim's Holm step.
fn compare(
    what: String,
    x: &BTreeMap<u64, f64>,
    y: &BTreeMap<u64, f64>,
    by_seed: bool,
    sigma: Option<f64>,
    tests: usize,
) -> Option<Comparison> {
    let (a, b): (Vec<f64>, Vec<f64>) = if by_seed {
        x.iter().filter_map(|(s, v)| y.get(s).map(|w| (*v, *w))).unzip()
    } else {
        (x.values().copied().collect(), y.values().copied().collect())
    };
    // A side without every seed, or a value that is not a number (an at(x) window before the
    // paper's reading has a score), is a missing comparison, never a verdict.
    let full = |values: &[f64]| values.len() == SEEDS && values.iter().all(|v| v.is_finite());
    if !full(&a) || !full(&b) {
        return None;
    }
    let differences: Vec<f64> = a.iter().zip(&b).map(|(p, q)| p - q).collect();
    let (difference, interval, p, permutation) = if by_seed {
        let test = paired(&a, &b)?;
        (test.difference, test.interval(ALPHA), test.p, sign_flip_p(&differences))
    } else {
        let test = welch_of(&a, &b)?;
        (test.difference, test.interval(ALPHA), test.p, permutation_p(&a, &b))
    };
    let alpha = ALPHA / tests.max(1) as f64;
    let detectable = sigma.map_or(f64::NAN, |s| {
        if by_seed {
            detectable_paired(s * std::f64::consts::SQRT_2, a.len(), alpha, 0.8)
        } else {
            detectable_difference(s, a.len(), b.len(), alpha, 0.8)
        }
    });
    let detectable_observed = if by_seed {
        detectable_paired(sample_std(&differences), a.len(), alpha, 0.8)
    } else {
        let pooled = f64::midpoint(sample_std(&a).powi(2), sample_std(&b).powi(2)).sqrt();
        detectable_difference(pooled, a.len(), b.len(), alpha, 0.8)
    };
    // One stream per comparison, named after it: an interval does not depend on the others.
    let mut rng = stream(0, &format!("report/claims/{what}"));
    let improvement =
        improvement_interval(std::slice::from_ref(&a), std::slice::from_ref(&b), RESAMPLES, &mut rng);
    Some(Comparison {
        n: (a.len(), b.len()),
        what,
        difference,
        interval,
        p,
        p_adjusted: p,
        permutation_p: permutation,
        detectable,
        detectable_observed,
        improvement,
    })
}

/// The 95% bootstrap interval of std(x) / std(y) (ddof 0), each side's seeds resampled on its
/// own (10,000 resamples, a stream named after the comparison; a resample with no spread on
/// the second side, 5 · 5⁻⁵ of them at 5 seeds, is left out). NaN without two runs a side.
fn std_ratio_interval(x: &[f64], y: &[f64], name: &str) -> (f64, f64) {
    use rand::Rng;
    if x.len() < 2 || y.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = stream(0, &format!("report/claims/std-ratio/{name}"));
    let mut draw = |values: &[f64]| -> Vec<f64> {
        (0..values.len()).map(|_| values[rng.random_range(0..values.len())]).collect()
    };
    let mut ratios: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let (a, b) = (draw(x), draw(y));
            std_ddof0(&a) / std_ddof0(&b)
        })
        .filter(|r| r.is_finite())
        .collect();
    if ratios.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    ratios.sort_by(f64::total_cmp);
    (quantile(&ratios, 0.025), quantile(&ratios, 0.975))
}

/// The sample std (ddof 1) of per-seed values.
fn sample_std(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (values.len() as f64 - 1.0)).sqrt()
}

/// The pooled paper std of two rows.
fn pooled(task: &str, x: &str, y: &str) -> Option<f64> {
    Some(f64::midpoint(paper_std(task, x)?.powi(2), paper_std(task, y)?.powi(2)).sqrt())
}

/// A claim's row: its comparisons and its verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimResult {
    pub id: &'static str,
    pub verdict: Verdict,
    pub comparisons: Vec<Comparison>,
    pub note: String,
}

/// Holm's step over the claim's comparisons, in place.
fn adjust(comparisons: &mut [Comparison]) {
    let adjusted = holm(&comparisons.iter().map(|c| c.p).collect::<Vec<_>>());
    for (c, p) in comparisons.iter_mut().zip(adjusted) {
        c.p_adjusted = p;
    }
}

/// Every claim under `reading`, from the runs of a claims experiment on `tasks`.
#[must_use]
pub fn claims(
    runs: &Runs,
    tasks: &[&str],
    (total, freq): (usize, usize),
    reading: Reading,
) -> Vec<ClaimResult> {
    let stats = statistics(runs, total, freq, reading);
    vec![
        c1(&stats, tasks),
        c2(&stats, tasks),
        c3(&stats, tasks),
        c4(&stats, tasks),
        c5(runs, tasks),
        c6(runs, &stats),
    ]
}

/// Every (task, other) pair, tasks outermost.
fn pairs<'a>(tasks: &'a [&'a str], others: &'a [&'a str]) -> impl Iterator<Item = (&'a str, &'a str)> + 'a {
    tasks.iter().flat_map(move |t| others.iter().map(move |o| (*t, *o)))
}

/// C1: C2HRL above every baseline on each task.
fn c1(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let mut c1: Vec<Comparison> = pairs(tasks, &BASELINES)
        .filter_map(|(t, b)| {
            compare(
                format!("{t}: C2HRL − {b} (final)"),
                &final_of(t, "c2hrl"),
                &final_of(t, b),
                false,
                pooled(t, "c2hrl", b),
                1,
            )
        })
        .collect();
    let complete = c1.len() == tasks.len() * BASELINES.len();
    let all_up = complete && c1.iter().all(|c| c.p < ALPHA && c.difference > 0.0);
    adjust(&mut c1);
    let verdict = if !complete {
        Verdict::Missing
    } else if all_up {
        Verdict::Supported
    } else if c1.iter().any(|c| c.significant() && c.difference < 0.0) {
        Verdict::Reversed
    } else {
        Verdict::Inconclusive
    };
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
fn c2(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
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
fn c3(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let at_of = |t: &str, v: &str, k: usize| values(stats, t, v, move |s| s.at[k]);
    let mut c3: Vec<Comparison> = PAPER_BEST_BASELINE
        .iter()
        .filter(|(t, _)| tasks.contains(t))
        .filter_map(|(t, b)| {
            compare(
                format!("{t}: C2HRL − {b} (at 100k)"),
                &at_of(t, "c2hrl", 0),
                &at_of(t, b, 0),
                false,
                pooled(t, "c2hrl", b),
                2,
            )
        })
        .collect();
    adjust(&mut c3);
    let early = if c3.len() < 2 {
        Verdict::Missing
    } else if c3.iter().any(|c| c.significant() && c.difference > 0.0) {
        Verdict::Contradicted
    } else if c3.iter().all(|c| c.significant() && c.difference < 0.0) {
        Verdict::Supported
    } else {
        Verdict::Inconclusive
    };
    // Descriptive: the same baseline later, and the other baseline at every third.
    let best_later =
        PAPER_BEST_BASELINE.iter().flat_map(|(t, b)| [(1, "200k"), (2, "300k")].map(|(k, x)| (t, b, k, x)));
    let other = OTHER_BASELINE
        .iter()
        .flat_map(|(t, b)| [(0, "100k"), (1, "200k"), (2, "300k")].map(|(k, x)| (t, b, k, x)));
    let later: Vec<Comparison> = best_later
        .chain(other)
        .filter(|(t, ..)| tasks.contains(t))
        .filter_map(|(t, b, k, x)| {
            compare(
                format!("{t}: C2HRL − {b} (at {x}, descriptive)"),
                &at_of(t, "c2hrl", k),
                &at_of(t, b, k),
                false,
                pooled(t, "c2hrl", b),
                1,
            )
        })
        .collect();
    c3.extend(later);
    ClaimResult { id: "C3 (slower early)", verdict: early, comparisons: c3, note: "verdict of \"slower early\" (Holm over the two tasks); \"better at the end\" (1M) is not testable at this budget".into() }
}

/// C4: ablations ahead at 100k, C2HRL ahead at 300k; paired by seed.
fn c4(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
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
        id: "C4",
        verdict,
        comparisons: c4,
        note: format!(
            "Holm over the 8 paired tests; the std part (Table 4, at 1M) is not testable here: {}",
            stds.join("; ")
        ),
    }
}

/// Each agent's environment steps in a run's completed iterations (the iteration the budget
/// cuts is never logged), and their total.
fn steps_by_agent(log: &[Iteration]) -> (BTreeMap<&str, u64>, u64) {
    let mut by_agent: BTreeMap<&str, u64> = BTreeMap::new();
    for i in log {
        *by_agent.entry(i.agent_name.as_str()).or_default() += i.steps;
    }
    (by_agent, log.iter().map(|i| i.steps).sum())
}

/// A run's top agent, `None` on a tie for the top, with its share.
fn top_agent(log: &[Iteration]) -> (Option<String>, f64, bool, bool) {
    let (by_agent, total) = steps_by_agent(log);
    let most = by_agent.values().copied().max().unwrap_or(0);
    let tops: Vec<&str> = by_agent.iter().filter(|(_, s)| **s == most).map(|(a, _)| *a).collect();
    let top = (tops.len() == 1).then(|| tops[0].to_owned());
    // Integer steps: exactly half is neither above nor below 0.5.
    (top, most as f64 / total.max(1) as f64, 2 * most > total, 2 * most < total)
}

/// C5: one agent takes most of the steps in every run (C5a), and which (C5b, in the note).
fn c5(runs: &Runs, tasks: &[&str]) -> ClaimResult {
    let mut lines = Vec::new();
    let (mut dominated, mut below, mut total) = (0, 0, 0);
    let mut c5b = Vec::new();
    for t in tasks {
        let tops: Vec<(u64, Option<String>)> = runs
            .selections
            .iter()
            .filter(|(k, _)| k.is(t, "c2hrl"))
            .map(|(k, log)| {
                let (top, share, above, under) = top_agent(log);
                total += 1;
                dominated += usize::from(above);
                below += usize::from(under);
                lines.push(format!("{t} seed {}: {} {share:.2}", k.seed, top.as_deref().unwrap_or("(tie)")));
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
fn c6(runs: &Runs, stats: &Statistics) -> ClaimResult {
    let td3 = values(stats, "hopper", "td3", |s| s.final_return);
    let mut seeds = Vec::new();
    for (key, log) in runs.selections.iter().filter(|(k, _)| k.is("hopper", "c2hrl")) {
        let pool_td3 = log.iter().rev().find(|i| i.agent_name == "td3").map(|i| i.fitness);
        if let (Some(alone), Some(pooled)) = (td3.get(&key.seed), pool_td3) {
            let shown = *alone < TD3_FAILS_BELOW && pooled > TD3_LEARNS_ABOVE;
            seeds.push(format!(
                "seed {}: TD3 alone {alone:.0}, in the pool {pooled:.0}{}",
                key.seed,
                if shown { " (shown)" } else { "" }
            ));
        }
    }
    ClaimResult { id: "C6", verdict: Verdict::Descriptive, comparisons: Vec::new(), note: seeds.join("; ") }
}

/// The claims table in Markdown: a row per claim, both readings, then every comparison.
#[must_use]
pub fn markdown(fair: &[ClaimResult], paper_reading: &[ClaimResult]) -> String {
    let mut text = String::from(
        "| claim | verdict (fair reading) | verdict (paper's reading) | note |\n| --- | --- | --- | --- |\n",
    );
    for (f, p) in fair.iter().zip(paper_reading) {
        let _ = writeln!(text, "| {} | {} | {} | {} |", f.id, f.verdict.word(), p.verdict.word(), f.note);
    }
    text.push_str(
        "\n| claim | comparison | n | difference [95% CI] | p | p (Holm) | p (exact permutation) | P(X > Y) [95% CI] | \
         detectable: a priori | post hoc |\n| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for claim in fair {
        for c in &claim.comparisons {
            let _ = writeln!(
                text,
                "| {} | {} | {} vs {} | {:.0} [{:.0}, {:.0}] | {:.3} | {:.3} | {:.3} | {:.2} [{:.2}, {:.2}] | {:.0} | {:.0} |",
                claim.id,
                c.what,
                c.n.0,
                c.n.1,
                c.difference,
                c.interval.0,
                c.interval.1,
                c.p,
                c.p_adjusted,
                c.permutation_p,
                c.improvement.point,
                c.improvement.low,
                c.improvement.high,
                c.detectable,
                c.detectable_observed
            );
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::report::runs::RunKey;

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
        assert_eq!(
            verdict("C3 (slower early)"),
            Verdict::Supported,
            "C2HRL is near 1,000 at 100k, below 1,500"
        );
        assert_eq!(verdict("C4"), Verdict::Supported, "ablations at 2,000: ahead at 100k, behind at 300k");
        assert_eq!(
            verdict("C5"),
            Verdict::Supported,
            "every run's top agent holds 27 of 30 iterations or more"
        );
        assert!(results.iter().find(|r| r.id == "C5").unwrap().note.contains("C5b supported"));
        assert_eq!(verdict("C6"), Verdict::Descriptive);
        let c4 = &results.iter().find(|r| r.id == "C4").unwrap().note;
        assert!(c4.contains("ratio") && !c4.contains("NaN"), "{c4}");
        let c1 = &results[0].comparisons;
        assert_eq!(c1.len(), 8, "four on final, four on auc");
        let c1 = &c1[..4];
        assert!(c1.iter().all(|c| c.n == (5, 5) && c.permutation_p < 0.01 && c.detectable.is_finite()));
        assert!(c1.iter().all(|c| c.improvement.point == 1.0 && c.detectable_observed < c.difference));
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
        assert_eq!(results[3].verdict, Verdict::Contradicted, "C2HRL below its ablations at 300k");
        let mut missing = runs;
        missing.curves.retain(|k, _| k.variant != "sac");
        assert_eq!(
            claims(&missing, &["hopper", "walker2d"], (TOTAL, FREQ), Reading::Fair)[0].verdict,
            Verdict::Missing
        );
    }
}
