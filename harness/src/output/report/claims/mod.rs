//! The paper's claims C1–C6, each decided by the test `experiments/claims.toml`'s header fixed
//! before the results existed: per-seed statistics of the curves, Welch's (or the paired)
//! t-test with Holm's correction within each claim, and a verdict. C2HRL is read two ways:
//! its fair curve (the deployed agent evaluated afresh) and the paper's reading (the best
//! latest FITNESS, from the iteration log); a claim counts as supported only under the first.

mod comparison;
mod decisions;
mod per_seed;
mod secondary;
#[cfg(test)]
mod tests;

use std::fmt::Write as _;

use super::inference::holm;
use super::runs::Runs;
pub use comparison::{Comparison, Verdict};
use decisions::{c1, c2, c3, c3_end, c4, c4_spread, c5, c6};
pub use per_seed::PerSeed;
use per_seed::statistics;

/// The baselines of the primary analysis (fixed in the protocol).
pub const BASELINES: [&str; 2] = ["td3", "sac"];
/// The ablations of C4.
pub const ABLATIONS: [&str; 2] = ["c2hrl-hm", "c2hrl-gc"];
/// C3's best baseline per task, from the paper's Table 2 (Hopper: SAC 3599; Walker2d: TD3 4778),
/// and the other one, reported beside it.
pub const PAPER_BEST_BASELINE: [(&str, &str); 2] = [("hopper", "sac"), ("walker2d", "td3")];
pub(super) const OTHER_BASELINE: [(&str, &str); 2] = [("hopper", "td3"), ("walker2d", "sac")];
/// Seeds per method and task: the protocol's n, below which a comparison is missing.
pub(super) const SEEDS: usize = 5;
/// Evaluations in the primary statistic `final`.
pub(super) const FINAL_EVALUATIONS: usize = 10;
/// C5's share (a run is dominated above it, computed on whole steps) and C6's thresholds
/// (Hopper's return for standing still is about 1,000).
pub(super) const DOMINANT_SHARE: f64 = 0.5;
pub(super) const TD3_FAILS_BELOW: f64 = 1_000.0;
pub(super) const TD3_LEARNS_ABOVE: f64 = 2_000.0;

/// How C2HRL's runs are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    Fair,
    Paper,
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
        c3_end(&stats, tasks),
        c4(&stats, tasks),
        c4_spread(&stats, tasks),
        c5(runs, tasks, total),
        c6(runs, &stats, total),
    ]
}

/// CERL's secondary analysis of C1–C3 under `reading` (empty if no CERL run is complete):
/// reported apart from [`claims`], never changing its verdicts.
#[must_use]
pub fn cerl_secondary(
    runs: &Runs,
    tasks: &[&str],
    (total, freq): (usize, usize),
    reading: Reading,
) -> Vec<ClaimResult> {
    if !runs.curves.keys().any(|k| k.variant == "cerl") {
        return Vec::new();
    }
    let stats = statistics(runs, total, freq, reading);
    vec![
        secondary::c1_cerl(&stats, tasks),
        secondary::c2_cerl(&stats, tasks, c2(&stats, tasks).verdict),
        secondary::c3_cerl(&stats, tasks),
    ]
}

/// The claims table in Markdown: a row per claim, both readings, then every comparison under
/// each reading.
#[must_use]
pub fn markdown(fair: &[ClaimResult], paper_reading: &[ClaimResult]) -> String {
    let mut text = String::from(
        "| claim | verdict (fair reading) | verdict (paper's reading) | note |\n| --- | --- | --- | --- |\n",
    );
    for (f, p) in fair.iter().zip(paper_reading) {
        let _ = writeln!(text, "| {} | {} | {} | {} |", f.id, f.verdict.word(), p.verdict.word(), f.note);
    }
    let _ = writeln!(
        text,
        "\nWith n = {SEEDS} a side, \"inconclusive\" is the expected outcome of a real but moderate difference, \
         not evidence of no difference."
    );
    let readings = [
        ("fair reading", fair, ""),
        (
            "paper's reading",
            paper_reading,
            " C2HRL's score exists only once every agent has a FITNESS, after the forced phase, so its `auc` \
             (which needs every evaluation from the first) is missing under this reading.",
        ),
    ];
    for (title, claims, remark) in readings {
        let _ = writeln!(
            text,
            "\n### Comparisons, {title}\n\nDifferences are x − y of the row's label. Paired rows (C2HRL against an \
             ablation, by seed) give the paired t-test, the sign-flip permutation p and the paired detectable \
             difference; their P(X > Y), like every other row's, compares all {pairs} pairs of runs, not seeds.{remark}\n\n\
             | claim | comparison | n | difference [95% CI] | p | p (Holm) | p (exact permutation) | P(X > Y) [95% CI] | \
             detectable: a priori | post hoc |\n| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
            pairs = SEEDS * SEEDS
        );
        for claim in claims {
            for c in &claim.comparisons {
                comparison_row(&mut text, claim.id, c);
            }
        }
    }
    text
}

/// Every run's protocol statistics under the fair reading, one row per task and method, the
/// seeds in order: what each comparison above is computed from (with 5 runs a side, a reader
/// should see them, not only their means).
#[must_use]
pub fn per_seed_markdown(
    runs: &Runs,
    tasks: &[&str],
    (total, freq): (usize, usize),
    methods: &[&str],
) -> String {
    let stats = statistics(runs, total, freq, Reading::Fair);
    let thirds = per_seed::thirds(total, freq).map(|x| x / 1_000);
    let mut text = format!(
        "| task | method | seeds | final | at({}k) | at({}k) | at({}k) | auc |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
        thirds[0], thirds[1], thirds[2]
    );
    let list = |values: Vec<f64>| values.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(", ");
    for task in tasks {
        for method in methods {
            let Some(by_seed) = stats.get(&((*task).to_owned(), (*method).to_owned())) else { continue };
            let seeds: Vec<String> = by_seed.keys().map(u64::to_string).collect();
            let column = |f: &dyn Fn(&per_seed::PerSeed) -> f64| list(by_seed.values().map(f).collect());
            let _ = writeln!(
                text,
                "| {task} | {} | {} | {} | {} | {} | {} | {} |",
                super::style::display_name(method),
                seeds.join(", "),
                column(&|s| s.final_return),
                column(&|s| s.at[0]),
                column(&|s| s.at[1]),
                column(&|s| s.at[2]),
                column(&|s| s.auc),
            );
        }
    }
    text
}

/// One comparison as a table row; a test decided by the exact permutation p alone (no spread,
/// so no t statistic) says so, and its interval is the difference itself.
fn comparison_row(text: &mut String, claim: &str, c: &Comparison) {
    let p = if c.exact_only { format!("{:.3} (exact: no spread)", c.p) } else { format!("{:.3}", c.p) };
    let n = if c.paired { format!("{} pairs", c.n.0) } else { format!("{} vs {}", c.n.0, c.n.1) };
    let _ = writeln!(
        text,
        "| {claim} | {} | {n} | {:.0} [{:.0}, {:.0}] | {p} | {:.3} | {:.3} | {:.2} [{:.2}, {:.2}] | {:.0} | {:.0} |",
        c.what,
        c.difference,
        c.interval.0,
        c.interval.1,
        c.p_adjusted,
        c.permutation_p,
        c.improvement.point,
        c.improvement.low,
        c.improvement.high,
        c.detectable,
        c.detectable_observed
    );
}
