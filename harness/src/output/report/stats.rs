//! The statistics of the reports (ALGORITHM.md §8–§9): per-run max average return, the
//! final-evaluation mean, mean ± population std over seeds, and the interquartile mean with a
//! interval of the mean of a few runs, and Welch's t-test between two such samples. The
//! aggregates over tasks are in `aggregate`.

use algorithms::evaluation::EvalPoint;

/// Evaluations averaged by the final-performance statistic (the last 10, as the TD3 author
/// now recommends reporting).
pub const FINAL_EVALUATIONS: usize = 10;

/// §8: the maximum score over a run's evaluations, the untrained evaluation at step 0
/// excluded. `None` for a run that never evaluated after step 0.
#[must_use]
pub fn max_average_return(curve: &[EvalPoint]) -> Option<f64> {
    curve.iter().filter(|p| p.env_steps > 0).map(|p| p.mean_return).reduce(f64::max)
}

/// The mean of the last [`FINAL_EVALUATIONS`] scores of a run (fewer if it has fewer), the
/// untrained evaluation at step 0 excluded as in [`max_average_return`].
#[must_use]
pub fn final_return(curve: &[EvalPoint]) -> Option<f64> {
    let trained = curve.iter().rev().filter(|p| p.env_steps > 0);
    let tail: Vec<f64> = trained.take(FINAL_EVALUATIONS).map(|p| p.mean_return).collect();
    (!tail.is_empty()).then(|| mean(&tail))
}

/// The area under a run's curve per environment step: the mean over steps 0 … `total_steps`
/// of the latest score at or before each step (the step function of §8), i.e. the average
/// return over training. Rewards learning early, which max and final scores do not see.
/// `None` for a run without evaluations or a budget of 0.
#[must_use]
pub fn area_under_curve(curve: &[EvalPoint], total_steps: usize) -> Option<f64> {
    if curve.is_empty() || total_steps == 0 {
        return None;
    }
    let mut area = 0.0;
    for (k, point) in curve.iter().enumerate() {
        let start = point.env_steps.min(total_steps);
        let end = curve.get(k + 1).map_or(total_steps, |next| next.env_steps.min(total_steps));
        area += point.mean_return * end.saturating_sub(start) as f64;
    }
    Some(area / total_steps as f64)
}

/// Arithmetic mean (NaN for no values).
#[must_use]
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Population standard deviation (ddof 0, `metrics.std_ddof = 0`, D-27).
#[must_use]
pub fn std_ddof0(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / values.len() as f64).sqrt()
}

/// Interquartile mean: the mean of what is left after removing ⌊n/4⌋ values from each end of
/// the sorted values (`scipy.stats.trim_mean(x, 0.25)`, as rliable computes it).
#[must_use]
pub fn iqm(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    mean(&sorted[cut..sorted.len() - cut])
}

/// A sample as the tables print it: mean, population std (ddof 0, D-27) and n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mean: f64,
    pub std_ddof0: f64,
    pub n: usize,
}

impl Summary {
    #[must_use]
    pub fn of(values: &[f64]) -> Self {
        Self { mean: mean(values), std_ddof0: std_ddof0(values), n: values.len() }
    }

    /// The unbiased variance (ddof 1) the t-test needs, from the printed std.
    #[must_use]
    pub fn sample_variance(self) -> f64 {
        self.std_ddof0 * self.std_ddof0 * self.n as f64 / (self.n as f64 - 1.0)
    }
}

/// Welch's unequal-variance t-test of two samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// (mean a − mean b) / standard error.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// mean a − mean b.
    pub difference: f64,
    /// The difference's standard error, √(s²a/na + s²b/nb).
    pub standard_error: f64,
}

impl Welch {
    /// The two-sided `1 − alpha` confidence interval of the difference of means: the
    /// differences this test would not reject at `alpha`.
    #[must_use]
    pub fn interval(&self, alpha: f64) -> (f64, f64) {
        t_interval(self.difference, self.standard_error, self.df, alpha)
    }
}

/// The two-sided `1 − alpha` t-interval of an estimate with this standard error and degrees
/// of freedom (NaN bounds where the degrees of freedom are not positive).
#[must_use]
pub fn t_interval(estimate: f64, standard_error: f64, df: f64, alpha: f64) -> (f64, f64) {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let q = StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |t| t.inverse_cdf(1.0 - alpha / 2.0));
    (estimate - q * standard_error, estimate + q * standard_error)
}

/// The standard error of the contrast mean(a) − k·mean(b), √(s²a/na + k²·s²b/nb), and its
/// Welch–Satterthwaite degrees of freedom: Welch's test at k = 1, and each bound of a TOST
/// whose margin is a share of b's mean at k = 1 ± share.
#[must_use]
pub fn contrast(a: Summary, b: Summary, k: f64) -> (f64, f64) {
    let (va, vb) = (a.sample_variance() / a.n as f64, k * k * b.sample_variance() / b.n as f64);
    let df = (va + vb).powi(2) / (va * va / (a.n as f64 - 1.0) + vb * vb / (b.n as f64 - 1.0));
    ((va + vb).sqrt(), df)
}

/// Welch's t-test of `a` against `b` from their summaries alone (so that a published
/// mean ± std over n seeds can be one side). `None` when a side has fewer than 2 runs or both
/// have zero spread, where the test is undefined.
#[must_use]
pub fn welch(a: Summary, b: Summary) -> Option<Welch> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if a.n < 2 || b.n < 2 {
        return None;
    }
    let (standard_error, df) = contrast(a, b, 1.0);
    if standard_error <= 0.0 {
        return None;
    }
    let difference = a.mean - b.mean;
    let t = difference / standard_error;
    let p = 2.0 * StudentsT::new(0.0, 1.0, df).ok()?.sf(t.abs());
    Some(Welch { t, df, p, difference, standard_error })
}

/// The significance level of every test in the reports.
pub const ALPHA: f64 = 0.05;

/// The `q` quantile of sorted values, linearly interpolated (NumPy's default). Between two
/// equal neighbours it is their value, infinite ones included (where ∞ − ∞ would be NaN).
#[must_use]
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let (low, high) = (position.floor() as usize, position.ceil() as usize);
    if sorted[low] == sorted[high] {
        return sorted[low];
    }
    sorted[low] + (sorted[high] - sorted[low]) * (position - low as f64)
}

/// The step function "latest score at or before x" (§8) of a run, on `grid`. Grid points
/// before the first evaluation have no value.
#[must_use]
pub fn on_grid(curve: &[EvalPoint], grid: &[usize]) -> Vec<Option<f64>> {
    grid.iter()
        .map(|&x| curve.iter().take_while(|p| p.env_steps <= x).last().map(|p| p.mean_return))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(env_steps: usize, mean_return: f64) -> EvalPoint {
        EvalPoint { env_steps, mean_return, episode_returns: vec![mean_return], episode_lengths: vec![1000] }
    }

    #[test]
    fn the_max_average_return_excludes_the_untrained_evaluation() {
        let curve = [point(0, 900.0), point(1_000, 10.0), point(2_050, 30.0), point(3_000, 20.0)];
        assert_eq!(max_average_return(&curve), Some(30.0));
        assert_eq!(max_average_return(&curve[..1]), None);
        assert_eq!(final_return(&curve), Some(20.0), "the mean of 10, 30 and 20");
        assert_eq!(final_return(&curve[..1]), None);
        // Steps 0–1000 at 0, 1000–3000 at 10, 3000–4000 at 30 (the curve's points).
        let curve = [point(0, 0.0), point(1_000, 10.0), point(3_000, 30.0)];
        assert_eq!(area_under_curve(&curve, 4_000), Some((0.0 + 10.0 * 2_000.0 + 30.0 * 1_000.0) / 4_000.0));
        assert_eq!(area_under_curve(&curve, 0), None);
        assert_eq!(area_under_curve(&[], 4_000), None);
    }

    #[test]
    fn mean_std_and_iqm_match_hand_computed_values() {
        let runs = [3741.0, 3530.0, 2490.0, 5818.0, 4511.0];
        assert_eq!(mean(&runs), 20_090.0 / 5.0);
        // Σ(x − 4018)² = 76,729 + 238,144 + 2,334,784 + 3,240,000 + 243,049 = 6,132,706.
        assert!((std_ddof0(&runs) - (6_132_706.0_f64 / 5.0).sqrt()).abs() < 1e-9);
        // ⌊5/4⌋ = 1 cut from each end: mean of 3530, 3741, 4511.
        assert_eq!(iqm(&runs), (3530.0 + 3741.0 + 4511.0) / 3.0);
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 100.0]), 4.5, "two cut from each end");
        assert_eq!(iqm(&[1.0, 3.0]), 2.0, "nothing to cut from two runs");
        assert_eq!(quantile(&[0.0, 10.0, 20.0], 0.25), 5.0);
    }

    #[test]
    fn welchs_test_matches_scipy() {
        // scipy.stats.ttest_ind([1, 2, 3, 4, 5], [2, 4, 6, 8, 10, 12], equal_var=False):
        // t = -2.3763541031440183, p = 0.04928433820673053 (df 6.972); our inputs are the
        // ddof-0 summaries of those samples.
        let a = Summary::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Summary::of(&[2.0, 4.0, 6.0, 8.0, 10.0, 12.0]);
        let w = welch(a, b).unwrap();
        assert!((w.t - -2.376_354_103_144_018_3).abs() < 1e-12, "{w:?}");
        assert!((w.p - 0.049_284_338_206_730_53).abs() < 1e-9, "{w:?}");
        assert!(welch(a, Summary { n: 1, ..b }).is_none(), "one run has no variance");
        assert!(welch(Summary { std_ddof0: 0.0, ..a }, Summary { std_ddof0: 0.0, ..b }).is_none());
    }

    #[test]
    fn welchs_interval_holds_the_differences_the_test_does_not_reject() {
        let a = Summary::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Summary::of(&[2.0, 4.0, 6.0, 8.0, 10.0, 12.0]);
        let w = welch(a, b).unwrap();
        let (low, high) = w.interval(ALPHA);
        // Difference −4, standard error √(2.5/5 + 14/6), df 6.97: t₀.₉₇₅ lies just above
        // the table's 2.3646 for 7 degrees of freedom.
        assert_eq!(w.difference, -4.0);
        let q = (high - w.difference) / w.standard_error;
        assert!((w.difference - low - (high - w.difference)).abs() < 1e-12, "symmetric");
        assert!(q > 2.3646 && q < 2.367, "{q}");
        // Testing the difference against either end instead of 0 gives p = α exactly.
        for edge in [low, high] {
            let shifted = Summary { mean: b.mean + edge, ..b };
            let p = welch(a, shifted).unwrap().p;
            assert!((p - ALPHA).abs() < 1e-9, "{edge}: p = {p}");
        }
    }

    #[test]
    fn a_curve_on_a_grid_is_the_latest_score_at_or_before_each_point() {
        let curve = [point(0, 1.0), point(1_040, 2.0), point(2_000, 3.0)];
        assert_eq!(
            on_grid(&curve, &[0, 1_000, 2_000, 3_000]),
            vec![Some(1.0), Some(1.0), Some(3.0), Some(3.0)]
        );
        assert_eq!(on_grid(&curve[1..], &[0]), vec![None]);
    }
}
