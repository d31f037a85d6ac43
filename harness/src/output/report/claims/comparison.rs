//! One comparison of two methods on one task by the protocol's test, and its verdict.

use std::collections::BTreeMap;

use super::super::aggregate::{Interval, RESAMPLES, improvement_interval};
use super::super::inference::{
    detectable_difference, detectable_paired, paired, permutation_p, sign_flip_p, welch_of,
};
use super::super::paper;
use super::super::stats::{ALPHA, mean, quantile, std_ddof0};
use super::SEEDS;
use super::per_seed::{PerSeed, Statistics};
use algorithms::seeding::stream;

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
    /// A part the paper states at 1M steps, past this budget (C3's end, C4's Table 4 part).
    NotTestable,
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
            Self::NotTestable => "not testable at this budget",
        }
    }
}

/// One comparison of a claim: `x` against `y` on a statistic, expected positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub what: String,
    pub n: (usize, usize),
    /// Paired by seed (C2HRL against an ablation sharing its streams): `n` counts pairs.
    pub paired: bool,
    pub difference: f64,
    pub interval: (f64, f64),
    pub p: f64,
    /// The t statistic was undefined (no spread on either side, or in the paired
    /// differences), so `p` is the exact permutation p and the interval is the point.
    pub exact_only: bool,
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
    pub(super) fn significant(&self) -> bool {
        self.p_adjusted < ALPHA
    }
}

/// The values of `statistic` for (task, variant), by seed.
pub(super) fn values(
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

/// The paper's std of `variant` on `task` (Tables 2 and 4), for the a priori detectable
/// difference, as the sample std (ddof 1) the power computation takes: the tables' std is
/// read as ddof 0 over their 5 runs (spec D-27), so it is scaled by √(5/4).
pub(super) fn paper_std(task: &str, variant: &str) -> Option<f64> {
    let ddof0 = paper::mean_std(paper::TABLE2, task, variant)
        .or_else(|| paper::mean_std(paper::TABLE4, task, variant))
        .map(|(_, s)| s)?;
    let runs = paper::RUNS as f64;
    Some(ddof0 * (runs / (runs - 1.0)).sqrt())
}

/// Welch's comparison of `x` − `y` (or the paired one by seed), before the claim's Holm step.
pub(super) fn compare(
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
    let (t_test, permutation) = if by_seed {
        let test = paired(&a, &b).map(|t| (t.difference, t.interval(ALPHA), t.p));
        (test, sign_flip_p(&differences))
    } else {
        let test = welch_of(&a, &b).map(|t| (t.difference, t.interval(ALPHA), t.p));
        (test, permutation_p(&a, &b))
    };
    // Without spread (both sides constant, or paired runs that differ by one constant on
    // every seed, zero included, as ablations sharing C2HRL's streams can before their
    // choices part) the t statistic is undefined: the exact permutation test, computed as a
    // check otherwise, decides, and the interval is the observed difference alone.
    let exact_only = t_test.is_none();
    let (difference, interval, p) = t_test.unwrap_or_else(|| {
        let d = mean(&a) - mean(&b);
        (d, (d, d), permutation)
    });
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
        paired: by_seed,
        what,
        difference,
        interval,
        p,
        exact_only,
        p_adjusted: p,
        permutation_p: permutation,
        detectable,
        detectable_observed,
        improvement,
    })
}

/// The 95% bootstrap interval of std(x) / std(y) (ddof 0), each side's seeds resampled on its
/// own (10,000 resamples, a stream named after the comparison). A resample with no spread on
/// the second side (5 · 5⁻⁵ of them at 5 seeds) has an infinite ratio, which sorts last and
/// stays in; only 0/0 (no spread on either side) is left out. NaN without two runs a side.
pub(super) fn std_ratio_interval(x: &[f64], y: &[f64], name: &str) -> (f64, f64) {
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
        .filter(|r| !r.is_nan())
        .collect();
    if ratios.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    ratios.sort_by(f64::total_cmp);
    (quantile(&ratios, 0.025), quantile(&ratios, 0.975))
}

/// The sample std (ddof 1) of per-seed values.
pub(super) fn sample_std(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (values.len() as f64 - 1.0)).sqrt()
}

/// The pooled paper std of two rows.
pub(super) fn pooled(task: &str, x: &str, y: &str) -> Option<f64> {
    Some(f64::midpoint(paper_std(task, x)?.powi(2), paper_std(task, y)?.powi(2)).sqrt())
}
