//! The fidelity protocol `experiments/fidelity.toml`'s header fixed before its seeds 5–9 ran
//! and before any of these statistics was computed on either side:
//!
//! - per seed, on both sides, from the same function of a curve in environment steps:
//!   (primary) the mean of the evaluations in the last 10% of the budget (at 100k: steps 90k,
//!   95k and 100k); (secondary) the area under the curve, the trapezoid mean of the
//!   evaluations over the span both sides evaluate (from step 5,000, or from the reference's
//!   first evaluation where its warm-up is longer, to the budget);
//! - equivalence by two one-sided Welch tests (TOST) within ±15% of the reference's mean of
//!   the primary statistic, Holm-adjusted across the table's rows. The margin is a share of
//!   an estimated mean, so each one-sided test is of ours − (1 ± 0.15)·reference, whose
//!   standard error carries the reference's variance scaled by (1 ± 0.15)² ([`ratio_tost`]);
//!   the two-sided Welch test,
//!   Holm-adjusted the same way; the verdict *equivalent* where TOST rejects at 0.05,
//!   *different* where the difference test rejects at 0.05, *undecided* otherwise;
//! - the 90% and 95% intervals of the difference, and the smallest difference the design
//!   detects (two-sided 0.05, power 0.8, the pooled per-seed std).

use std::fmt;

use super::super::inference::{detectable_difference, holm};
use super::super::stats::{ALPHA, Summary, Welch, contrast, mean, welch};
use super::Statistics;

/// One seed's evaluations: (environment steps, mean return of the evaluation's episodes).
pub type Curve = Vec<(usize, f64)>;

/// The primary statistic's window: the last tenth of the budget.
pub const FINAL_SHARE: f64 = 0.1;
/// The equivalence margin, a share of the reference's mean of the primary statistic.
pub const MARGIN_SHARE: f64 = 0.15;
/// The power the detectable difference is computed for.
pub const POWER: f64 = 0.8;

/// The evaluation grid after step 0: every `freq` up to `budget`.
fn grid(budget: usize, freq: usize) -> impl Iterator<Item = usize> {
    (1..=budget / freq.max(1)).map(move |k| k * freq.max(1))
}

/// The grid steps of the primary statistic's window: every `freq` in [budget − budget/10,
/// budget].
#[must_use]
pub fn final_window(budget: usize, freq: usize) -> Vec<usize> {
    let start = budget - (budget as f64 * FINAL_SHARE).round() as usize;
    grid(budget, freq).filter(|&s| s >= start).collect()
}

/// The return of `curve` at `step`, if it evaluated there.
fn at(curve: &[(usize, f64)], step: usize) -> Option<f64> {
    curve.iter().find(|p| p.0 == step).map(|p| p.1)
}

/// `curve` read at each of `steps` (`None` where it did not evaluate).
#[must_use]
pub fn on_grid(curve: &[(usize, f64)], steps: &[usize]) -> Vec<Option<f64>> {
    steps.iter().map(|&s| at(curve, s)).collect()
}

/// The mean of `curve`'s evaluations at `steps`; `None` unless it has every one.
#[must_use]
pub fn mean_at(curve: &[(usize, f64)], steps: &[usize]) -> Option<f64> {
    let values: Option<Vec<f64>> = on_grid(curve, steps).into_iter().collect();
    values.filter(|v| !v.is_empty()).map(|v| mean(&v))
}

/// The trapezoid mean of `curve` over the grid `steps` (ascending, evenly spaced): the area
/// under the straight lines between its evaluations, divided by the span. `None` unless it
/// has every step, or with fewer than two.
#[must_use]
pub fn trapezoid_mean(curve: &[(usize, f64)], steps: &[usize]) -> Option<f64> {
    let values: Vec<f64> = on_grid(curve, steps).into_iter().collect::<Option<_>>()?;
    let (first, last) = (*steps.first()?, *steps.last()?);
    if values.len() < 2 || last == first {
        return None;
    }
    let area: f64 = steps
        .windows(2)
        .zip(values.windows(2))
        .map(|(s, v)| (s[1] - s[0]) as f64 * (v[0] + v[1]) / 2.0)
        .sum();
    Some(area / (last - first) as f64)
}

/// The area's span: the grid from the first step ≥ `freq` at which every reference seed has
/// an evaluation, to the budget.
#[must_use]
pub fn auc_span(reference: &[Curve], budget: usize, freq: usize) -> Vec<usize> {
    let start = grid(budget, freq).find(|&s| reference.iter().all(|c| at(c, s).is_some()));
    start.map_or_else(Vec::new, |start| grid(budget, freq).filter(|&s| s >= start).collect())
}

/// The old statistic, kept as a secondary column: over the evaluations after step `after`
/// and up to `budget` that every seed has, the largest mean over seeds, with the std there
/// (TD3's max average return); and the mean ± std of the evaluation at the budget.
#[must_use]
pub fn max_of_mean_curve(curves: &[Curve], after: usize, budget: usize) -> Option<Statistics> {
    let first = curves.first()?;
    let points: Vec<(usize, Vec<f64>)> = first
        .iter()
        .map(|p| p.0)
        .filter(|&s| s > after && s <= budget)
        .filter_map(|s| Some((s, curves.iter().map(|c| at(c, s)).collect::<Option<Vec<f64>>>()?)))
        .collect();
    let best =
        points.iter().map(|p| &p.1).reduce(|best, next| if mean(next) > mean(best) { next } else { best })?;
    let at_budget = points.iter().find(|p| p.0 == budget)?;
    Some(Statistics { max: Summary::of(best), at_budget: Summary::of(&at_budget.1) })
}

/// Both statistics of every seed of one side.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerSeed {
    /// The primary statistic, one per seed that has the whole window.
    pub final_window: Vec<f64>,
    /// The area under the curve, one per seed that has the whole span.
    pub auc: Vec<f64>,
}

impl PerSeed {
    #[must_use]
    pub fn of(curves: &[Curve], window: &[usize], span: &[usize]) -> Self {
        Self {
            final_window: curves.iter().filter_map(|c| mean_at(c, window)).collect(),
            auc: curves.iter().filter_map(|c| trapezoid_mean(c, span)).collect(),
        }
    }
}

/// The three verdicts of the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// TOST rejects (Holm-adjusted): the difference lies within the margin.
    Equivalent,
    /// The two-sided test rejects (Holm-adjusted) and TOST does not.
    Different,
    /// Neither rejects: the seeds cannot tell.
    Undecided,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Equivalent => "equivalent",
            Self::Different => "different",
            Self::Undecided => "undecided",
        })
    }
}

/// TOST of `a` within ±`share` of `b`'s mean, the margin taken as the estimate it is: "ours
/// is within ±share of the reference" is (1 − share)·μb < μa < (1 + share)·μb (for μb > 0),
/// and each bound is one Welch test of the linear contrast a − k·b, with standard error
/// √(s²a/na + k²·s²b/nb) and its Welch–Satterthwaite degrees of freedom (the test for a ratio
/// of means of Sasabuchi 1980 and Berger & Hsu 1996). The larger of the two p-values; NaN
/// where a side has fewer than 2 runs or no spread.
#[must_use]
pub fn ratio_tost(a: Summary, b: Summary, share: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if a.n < 2 || b.n < 2 {
        return f64::NAN;
    }
    let sign = b.mean.signum();
    // One-sided p of "μa − k·μb ≤ 0" (upper = false) or "≥ 0" (upper = true).
    let one_sided = |k: f64, upper: bool| -> f64 {
        let (standard_error, df) = contrast(a, b, k);
        if standard_error <= 0.0 {
            return f64::NAN;
        }
        let t = (a.mean - k * b.mean) / standard_error;
        StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |d| if upper { d.cdf(t) } else { d.sf(t) })
    };
    // For a negative reference mean the lower bound is (1 + share)·μb.
    let (low, high) = (1.0 - sign * share, 1.0 + sign * share);
    one_sided(low, false).max(one_sided(high, true))
}

/// The primary test of one row, before and after Holm's adjustment across the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equivalence {
    /// Welch's test of ours − the reference on the primary statistic.
    pub test: Welch,
    /// ±margin in returns: [`MARGIN_SHARE`] of the reference's mean.
    pub margin: f64,
    /// TOST's p-value, unadjusted and Holm-adjusted across the rows.
    pub p_tost: f64,
    pub p_tost_holm: f64,
    /// The two-sided test's p-value, Holm-adjusted across the rows.
    pub p_difference_holm: f64,
    /// The smallest |difference| the design detects with power [`POWER`] at [`ALPHA`]
    /// (two-sided, unadjusted, the pooled per-seed std: as the protocol declared it).
    pub detectable: f64,
    /// The smallest margin [`ratio_tost`] could establish at [`ALPHA`] (unadjusted) were the
    /// observed difference 0: t(1 − α) times the standard error of its binding bound,
    /// a − (1 + share)·b. A margin below it was out of reach.
    pub reach: f64,
}

impl Equivalence {
    /// The unadjusted test of one row: ours against the reference's sample.
    #[must_use]
    pub fn test(ours: &[f64], theirs: &[f64]) -> Option<Self> {
        let (a, b) = (Summary::of(ours), Summary::of(theirs));
        let test = welch(a, b)?;
        let margin = MARGIN_SHARE * b.mean.abs();
        let pooled = (((a.n - 1) as f64 * a.sample_variance() + (b.n - 1) as f64 * b.sample_variance())
            / (a.n + b.n - 2) as f64)
            .sqrt();
        Some(Self {
            test,
            margin,
            p_tost: ratio_tost(a, b, MARGIN_SHARE),
            p_tost_holm: f64::NAN,
            p_difference_holm: f64::NAN,
            detectable: detectable_difference(pooled, a.n, b.n, ALPHA, POWER),
            reach: reach(a, b),
        })
    }

    /// The protocol's verdict on the Holm-adjusted p-values.
    #[must_use]
    pub fn verdict(&self) -> Verdict {
        if self.p_tost_holm < ALPHA {
            Verdict::Equivalent
        } else if self.p_difference_holm < ALPHA {
            Verdict::Different
        } else {
            Verdict::Undecided
        }
    }
}

/// [`Equivalence::reach`]: the binding bound's t(1 − α)·SE, on its own Welch degrees of
/// freedom, the reference's variance scaled by (1 + share)².
fn reach(a: Summary, b: Summary) -> f64 {
    let (standard_error, df) = contrast(a, b, 1.0 + MARGIN_SHARE);
    t_quantile(1.0 - ALPHA, df) * standard_error
}

/// The `q` quantile of Student's t with `df` degrees of freedom (NaN where undefined).
fn t_quantile(q: f64, df: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |t| t.inverse_cdf(q))
}

/// Holm's adjustment of both families (TOST and the difference test) across the rows that
/// have a test.
pub fn adjust(tests: &mut [Option<Equivalence>]) {
    let family = |p: &dyn Fn(&Equivalence) -> f64| -> Vec<f64> {
        holm(&tests.iter().map(|t| t.as_ref().map_or(f64::NAN, p)).collect::<Vec<_>>())
    };
    let tost_holm = family(&|t| t.p_tost);
    let difference_holm = family(&|t| t.test.p);
    for ((test, tost), difference) in tests.iter_mut().zip(tost_holm).zip(difference_holm) {
        if let Some(test) = test {
            test.p_tost_holm = tost;
            test.p_difference_holm = difference;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear(top: f64, offset: usize) -> Curve {
        (0..=20).map(|k| (k * 5_000 + offset, top * k as f64 / 20.0)).collect()
    }

    #[test]
    fn the_window_is_the_last_tenth_of_the_budget() {
        assert_eq!(final_window(100_000, 5_000), [90_000, 95_000, 100_000]);
        assert_eq!(final_window(300_000, 5_000), (54..=60).map(|k| k * 5_000).collect::<Vec<_>>());
        let curve = linear(100.0, 0);
        assert_eq!(mean_at(&curve, &final_window(100_000, 5_000)), Some(95.0));
        assert_eq!(mean_at(&curve, &[90_000, 105_000]), None, "a missing evaluation is no statistic");
    }

    #[test]
    fn the_area_is_the_trapezoid_mean_over_the_span_both_sides_evaluate() {
        // A straight line from 0 to 100 has trapezoid mean 50 over [0, 100k], 52.5 over [5k, 100k].
        let curve = linear(100.0, 0);
        let grid: Vec<usize> = (0..=20).map(|k| k * 5_000).collect();
        assert!((trapezoid_mean(&curve, &grid).unwrap() - 50.0).abs() < 1e-12);
        assert!((trapezoid_mean(&curve, &grid[1..]).unwrap() - 52.5).abs() < 1e-12);
        // A reference whose count starts after 25,000 random steps has no evaluation before:
        // the span starts at its first.
        let late = vec![linear(100.0, 25_000)];
        assert_eq!(auc_span(&late, 100_000, 5_000).first(), Some(&25_000));
        assert_eq!(auc_span(&[linear(1.0, 0)], 100_000, 5_000).first(), Some(&5_000), "step 0 is not in it");
        assert!(trapezoid_mean(&curve, &[5_000]).is_none());
    }

    #[test]
    fn the_verdict_reads_the_holm_adjusted_tests_in_the_protocol_s_order() {
        let reference = [1000.0, 1010.0, 990.0, 1005.0, 995.0, 1000.0, 1002.0, 998.0, 1003.0, 997.0];
        let close = [1001.0, 1011.0, 991.0, 1004.0, 996.0];
        let far = [600.0, 610.0, 590.0, 605.0, 595.0];
        let noisy = [200.0, 1800.0, 1000.0, 400.0, 1600.0];
        let mut tests = vec![
            Equivalence::test(&close, &reference),
            Equivalence::test(&far, &reference),
            Equivalence::test(&noisy, &reference),
            Equivalence::test(&[1.0], &reference),
        ];
        assert!(tests[3].is_none(), "one run is no sample");
        adjust(&mut tests);
        let verdicts: Vec<Verdict> = tests.iter().flatten().map(Equivalence::verdict).collect();
        assert_eq!(verdicts, [Verdict::Equivalent, Verdict::Different, Verdict::Undecided]);
        let close = tests[0].unwrap();
        assert!((close.margin - 150.0).abs() < 1e-9);
        // Holm over three tests: the adjusted p is at least the raw one, and at most 3 times it.
        assert!(close.p_tost_holm >= close.p_tost && close.p_tost_holm <= 3.0 * close.p_tost + 1e-15);
        // The noisy sample's reach is wider than the margin: TOST could not have shown
        // equivalence even at a zero difference, which is what "undecided" says here.
        let noisy = tests[2].unwrap();
        assert!(noisy.reach > noisy.margin, "{noisy:?}");
        assert!(close.reach < close.margin);
    }

    #[test]
    fn the_ratio_tost_carries_the_reference_s_variance_scaled_by_the_bound() {
        // The margin is estimated: against the fixed-margin TOST on the same samples, the
        // upper bound's standard error grows with 1.15², so its p is larger (less liberal).
        let a = Summary { mean: 1100.0, std_ddof0: 100.0, n: 10 };
        let b = Summary { mean: 1000.0, std_ddof0: 300.0, n: 10 };
        let fixed = super::super::super::inference::tost(&welch(a, b).unwrap(), 150.0);
        let ratio = ratio_tost(a, b, 0.15);
        assert!(ratio > fixed && ratio < 1.0, "{ratio} against {fixed}");
        // The same test by SciPy (stats.t.cdf/sf on the two contrasts, Welch's df):
        // 0.342326879177869 here, 0.040168133037175 for 1050 ± 80 against 1000 ± 120.
        assert!((ratio - 0.342_326_879_177_869).abs() < 1e-9, "{ratio}");
        let closer = ratio_tost(
            Summary { mean: 1050.0, std_ddof0: 80.0, n: 10 },
            Summary { mean: 1000.0, std_ddof0: 120.0, n: 10 },
            0.15,
        );
        assert!((closer - 0.040_168_133_037_175).abs() < 1e-9, "{closer}");
        // A difference far inside the margin with tight samples is equivalent; one outside is not.
        let tight = Summary { mean: 1000.0, std_ddof0: 10.0, n: 10 };
        assert!(ratio_tost(Summary { mean: 1010.0, ..tight }, tight, 0.15) < 1e-6);
        assert!(ratio_tost(Summary { mean: 1300.0, ..tight }, tight, 0.15) > 0.99);
        // A negative reference mean swaps the bounds (−1000 ± 150).
        let negative = Summary { mean: -1000.0, ..tight };
        assert!(ratio_tost(Summary { mean: -1010.0, ..tight }, negative, 0.15) < 1e-6);
        assert!(ratio_tost(Summary { mean: 1.0, n: 1, std_ddof0: 0.0 }, tight, 0.15).is_nan());
    }

    #[test]
    fn the_statistics_of_a_side_skip_seeds_without_the_whole_window() {
        let mut short = linear(100.0, 0);
        short.truncate(19);
        let seeds = PerSeed::of(
            &[linear(100.0, 0), short],
            &final_window(100_000, 5_000),
            &auc_span(&[linear(1.0, 0)], 100_000, 5_000),
        );
        assert_eq!(seeds.final_window, [95.0]);
        assert_eq!(seeds.auc.len(), 1);
    }
}
