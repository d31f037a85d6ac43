//! CERL's secondary analysis of C1–C3 (its terms in the header of `experiments/claims.toml`,
//! written before any CERL cell ran): by the primary's rules (per-seed `final` and `at(x)`,
//! Welch's test, Holm within each claim), reported apart, never changing a primary verdict.

use super::comparison::{Comparison, Verdict, compare, pooled, values};
use super::decisions::{above_in_every_comparison, behind_in_every_comparison};
use super::per_seed::Statistics;
use super::{ClaimResult, adjust};

const CERL: &str = "cerl";

/// C1-CERL: C2HRL > CERL on `final` on each task; supported if every one is significant at
/// 0.05 (intersection-union), reversed if CERL is significantly above on either (Holm).
pub(super) fn c1_cerl(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let mut comparisons: Vec<Comparison> = tasks
        .iter()
        .filter_map(|t| {
            let what = format!("{t}: C2HRL − CERL (final)");
            let sigma = pooled(t, "c2hrl", CERL);
            compare(what, &final_of(t, "c2hrl"), &final_of(t, CERL), false, sigma, tasks.len())
        })
        .collect();
    let verdict = above_in_every_comparison(&mut comparisons, tasks.len());
    let note = "each at 0.05 (intersection-union); reversed uses Holm over the tasks".into();
    ClaimResult { id: "C1-CERL", verdict, comparisons, note }
}

/// C2-CERL: with CERL among the baselines, contradicted if CERL is significantly above both
/// TD3 and SAC on both tasks (Holm over the four); otherwise the primary C2's verdict
/// (`primary`) stands, marked as not contradicted by CERL.
pub(super) fn c2_cerl(stats: &Statistics, tasks: &[&str], primary: Verdict) -> ClaimResult {
    let final_of = |t: &str, v: &str| values(stats, t, v, |s| s.final_return);
    let m = tasks.len() * 2;
    let mut comparisons: Vec<Comparison> = tasks
        .iter()
        .flat_map(|t| ["td3", "sac"].map(|b| (*t, b)))
        .filter_map(|(t, b)| {
            let what = format!("{t}: CERL − {b} (final)");
            compare(what, &final_of(t, CERL), &final_of(t, b), false, pooled(t, CERL, b), m)
        })
        .collect();
    adjust(&mut comparisons);
    let (verdict, note) = if comparisons.len() < m {
        (Verdict::Missing, "Holm over the four".to_owned())
    } else if comparisons.iter().all(|c| c.significant() && c.difference > 0.0) {
        (Verdict::Contradicted, "CERL is best on every task (Holm over the four)".to_owned())
    } else {
        (primary, "the primary C2's verdict, not contradicted by CERL (Holm over the four)".to_owned())
    };
    ClaimResult { id: "C2-CERL", verdict, comparisons, note }
}

/// C3-CERL: C2HRL slower early than CERL, C2HRL < CERL on at(100k) on each task (Holm over
/// the tasks); at(200k) and at(300k) reported.
pub(super) fn c3_cerl(stats: &Statistics, tasks: &[&str]) -> ClaimResult {
    let at_of = |t: &str, v: &str, k: usize| values(stats, t, v, move |s| s.at[k]);
    let mut comparisons: Vec<Comparison> = tasks
        .iter()
        .filter_map(|t| {
            let what = format!("{t}: C2HRL − CERL (at 100k)");
            let (x, y) = (at_of(t, "c2hrl", 0), at_of(t, CERL, 0));
            compare(what, &x, &y, false, pooled(t, "c2hrl", CERL), tasks.len())
        })
        .collect();
    let verdict = behind_in_every_comparison(&mut comparisons, tasks.len());
    comparisons.extend(
        tasks.iter().flat_map(|t| [(1, "200k"), (2, "300k")].map(|(k, x)| (*t, k, x))).filter_map(
            |(t, k, x)| {
                let what = format!("{t}: C2HRL − CERL (at {x}, descriptive)");
                compare(what, &at_of(t, "c2hrl", k), &at_of(t, CERL, k), false, pooled(t, "c2hrl", CERL), 1)
            },
        ),
    );
    ClaimResult { id: "C3-CERL (slower early)", verdict, comparisons, note: "Holm over the tasks".into() }
}
