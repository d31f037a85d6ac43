//! The tests the pre-registered protocols decide with (`experiments/claims.toml`'s and
//! `experiments/fidelity.toml`'s headers): Holm's step-down adjustment, the paired t-test,
//! exact permutation tests as a check, the two one-sided tests of equivalence (TOST), and the
//! smallest difference a two-sample design could detect. Welch's test itself is in `stats`.

use statrs::distribution::{ContinuousCDF, StudentsT};

use super::stats::{Summary, Welch, mean, t_interval, welch};

/// Holm's step-down adjustment of `p` (Holm 1979): the k-th smallest p-value times (m − k + 1),
/// made monotone and capped at 1, in the input's order. It controls the family-wise error of
/// the m tests at any alpha.
#[must_use]
pub fn holm(p: &[f64]) -> Vec<f64> {
    // A test that could not be computed (NaN) is no member of the family, and stays NaN.
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    let m = order.len();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adjusted = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (k, &i) in order.iter().enumerate() {
        running = running.max((m - k) as f64 * p[i]).min(1.0);
        adjusted[i] = running;
    }
    adjusted
}

/// The paired t-test of per-seed differences `a[i] − b[i]`: for runs that share their random
/// streams by seed (C2HRL and its ablations), where the pairs are not independent samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// The mean difference, its standard error, t and the degrees of freedom (n − 1).
    pub difference: f64,
    pub standard_error: f64,
    pub t: f64,
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

impl Paired {
    /// The two-sided `1 − alpha` confidence interval of the mean difference.
    #[must_use]
    pub fn interval(&self, alpha: f64) -> (f64, f64) {
        t_interval(self.difference, self.standard_error, self.df, alpha)
    }
}

/// The paired t-test of `a` against `b` (same length, paired by position). `None` with fewer
/// than 2 pairs, unequal lengths, or no spread in the differences.
#[must_use]
pub fn paired(a: &[f64], b: &[f64]) -> Option<Paired> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let differences: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = differences.len() as f64;
    let difference = mean(&differences);
    let variance = differences.iter().map(|d| (d - difference).powi(2)).sum::<f64>() / (n - 1.0);
    if variance <= 0.0 {
        return None;
    }
    let standard_error = (variance / n).sqrt();
    let t = difference / standard_error;
    let df = n - 1.0;
    let p = 2.0 * StudentsT::new(0.0, 1.0, df).ok()?.sf(t.abs());
    Some(Paired { difference, standard_error, t, df, p })
}

/// Welch's test of two samples of per-seed values.
#[must_use]
pub fn welch_of(a: &[f64], b: &[f64]) -> Option<Welch> {
    welch(Summary::of(a), Summary::of(b))
}

/// The exact two-sided permutation p-value of the difference of means of `a` and `b`: the
/// share of all C(n_a + n_b, n_a) relabellings whose |difference| is at least the observed
/// one (252 for 5 and 5, so the smallest p is 2/252). Computed exactly, so it needs no
/// random stream; a small tolerance counts ties of rounding as ties.
#[must_use]
pub fn permutation_p(a: &[f64], b: &[f64]) -> f64 {
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let (n, k) = (pooled.len(), a.len());
    let total: f64 = pooled.iter().sum();
    let observed = (mean(a) - mean(b)).abs();
    let (mut extreme, mut all) = (0_u64, 0_u64);
    for_each_subset(n, k, &mut |chosen: &[usize]| {
        let sum_a: f64 = chosen.iter().map(|&i| pooled[i]).sum();
        let difference = sum_a / k as f64 - (total - sum_a) / (n - k) as f64;
        all += 1;
        if difference.abs() >= observed - 1e-9 * observed.max(1.0) {
            extreme += 1;
        }
    });
    extreme as f64 / all as f64
}

/// The exact two-sided sign-flip p-value of the mean of paired `differences` (2^n flips: 32
/// for 5 pairs, so the smallest p is 2/32).
#[must_use]
pub fn sign_flip_p(differences: &[f64]) -> f64 {
    let n = differences.len();
    let observed = mean(differences).abs();
    let flips = 1_u64 << n;
    let extreme = (0..flips)
        .filter(|mask| {
            let sum: f64 =
                differences.iter().enumerate().map(|(i, d)| if mask & (1 << i) == 0 { *d } else { -d }).sum();
            (sum / n as f64).abs() >= observed - 1e-9 * observed.max(1.0)
        })
        .count();
    extreme as f64 / flips as f64
}

/// Calls `visit` with every k-subset of 0..n, in lexicographic order.
fn for_each_subset(n: usize, k: usize, visit: &mut dyn FnMut(&[usize])) {
    fn step(start: usize, n: usize, k: usize, chosen: &mut Vec<usize>, visit: &mut dyn FnMut(&[usize])) {
        if chosen.len() == k {
            visit(chosen);
            return;
        }
        for i in start..n {
            chosen.push(i);
            step(i + 1, n, k, chosen, visit);
            chosen.pop();
        }
    }
    step(0, n, k, &mut Vec::with_capacity(k), visit);
}

/// The two one-sided tests of equivalence (Schuirmann 1987) within `±margin`, on Welch's
/// statistic: the larger of the p-values of "difference ≤ −margin" and "difference ≥
/// margin". Below alpha, the difference is within the margin at level alpha (and the
/// `1 − 2·alpha` interval lies inside it). The reports test equivalence within a share of
/// the reference's estimated mean instead (`fidelity::protocol::ratio_tost`); this
/// fixed-margin test is what that one is checked against.
#[cfg(test)]
#[must_use]
pub(crate) fn tost(test: &Welch, margin: f64) -> f64 {
    let Ok(t) = StudentsT::new(0.0, 1.0, test.df) else { return f64::NAN };
    let below = t.sf((test.difference + margin) / test.standard_error);
    let above = t.cdf((test.difference - margin) / test.standard_error);
    below.max(above)
}

/// The smallest difference of means a two-sided t-test at `alpha` detects with power
/// `power`, for samples of `n_a` and `n_b` with a common std `sigma`:
/// `(t(1 − alpha/2) + t(power)) · sigma · sqrt(1/n_a + 1/n_b)` on n_a + n_b − 2 degrees of
/// freedom (the usual approximation; at 5 and 5 its exact power, by the noncentral t, is
/// 0.799 for a target of 0.8).
#[must_use]
pub fn detectable_difference(sigma: f64, n_a: usize, n_b: usize, alpha: f64, power: f64) -> f64 {
    let df = (n_a + n_b).saturating_sub(2) as f64;
    let Ok(t) = StudentsT::new(0.0, 1.0, df) else { return f64::NAN };
    (t.inverse_cdf(1.0 - alpha / 2.0) + t.inverse_cdf(power))
        * sigma
        * (1.0 / n_a as f64 + 1.0 / n_b as f64).sqrt()
}

/// The smallest mean difference a two-sided paired t-test at `alpha` detects with power
/// `power` over `n` pairs whose differences have std `sigma_difference`:
/// `(t(1 − alpha/2) + t(power)) · sigma_difference / sqrt(n)` on n − 1 degrees of freedom.
#[must_use]
pub fn detectable_paired(sigma_difference: f64, n: usize, alpha: f64, power: f64) -> f64 {
    let Ok(t) = StudentsT::new(0.0, 1.0, n.saturating_sub(1) as f64) else { return f64::NAN };
    (t.inverse_cdf(1.0 - alpha / 2.0) + t.inverse_cdf(power)) * sigma_difference / (n as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: [f64; 5] = [3120.5, 2890.1, 3410.7, 1980.2, 3300.0];
    const B: [f64; 5] = [2510.3, 2700.9, 1200.4, 2990.8, 2405.6];

    fn close(a: f64, b: f64, tolerance: f64) -> bool {
        (a - b).abs() <= tolerance * b.abs().max(1e-12)
    }

    /// The expected values are SciPy 1.17's (`ttest_rel`, `ttest_ind(equal_var=False)`,
    /// `permutation_test` with every permutation), computed outside this code.
    #[test]
    fn the_tests_agree_with_scipy() {
        let pair = paired(&A, &B).unwrap();
        assert!(close(pair.t, 1.109_569_676_482_366_6, 1e-12), "{pair:?}");
        assert!(close(pair.p, 0.329_395_411_403_537_73, 1e-9), "{pair:?}");
        let (low, high) = pair.interval(0.05);
        assert!(close(low, -869.364_791_633_206_6, 1e-9) && close(high, 2_026.764_791_633_206_2, 1e-9));
        let w = welch_of(&A, &B).unwrap();
        assert!(close(w.t, 1.448_812_721_405_482_5, 1e-12) && close(w.p, 0.186_624_534_218_807_15, 1e-9));
        assert!(close(permutation_p(&A, &B), 0.206_349_206_349_206_34, 1e-12));
        let differences: Vec<f64> = A.iter().zip(&B).map(|(a, b)| a - b).collect();
        assert!(close(sign_flip_p(&differences), 0.375, 1e-12));
        assert!(close(tost(&w, 800.0), 0.297_588_398_419_004_3, 1e-9));
        assert!(close(detectable_difference(100.0, 5, 5, 0.05, 0.8), 202.062_816_508_090_55, 1e-9));
        let sigma_difference = 100.0 * std::f64::consts::SQRT_2;
        assert!(close(detectable_paired(sigma_difference, 5, 0.05, 0.8), 235.109_631_849_028_52, 1e-9));
    }

    #[test]
    fn holm_multiplies_the_k_th_smallest_by_m_minus_k_plus_one_and_keeps_the_order() {
        assert_eq!(holm(&[0.01, 0.04, 0.03, 0.2]), vec![0.04, 0.09, 0.09, 0.2]);
        assert_eq!(holm(&[0.5, 0.9]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
        let with_nan = holm(&[0.01, f64::NAN, 0.04]);
        assert!(with_nan[1].is_nan() && with_nan[0] == 0.02 && with_nan[2] == 0.04, "{with_nan:?}");
    }

    #[test]
    fn undefined_tests_are_none_not_a_panic() {
        assert!(paired(&[1.0], &[2.0]).is_none());
        assert!(paired(&[1.0, 2.0], &[0.0, 1.0]).is_none(), "no spread in the differences");
        assert!(paired(&[1.0, 2.0], &[1.0]).is_none());
    }
}
