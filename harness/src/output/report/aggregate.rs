//! Aggregate performance over tasks, as rliable computes it (Agarwal et al., "Deep
//! Reinforcement Learning at the Edge of the Statistical Precipice", NeurIPS 2021): the
//! interquartile mean, mean, median and optimality gap of normalised scores, score
//! distributions (performance profiles) and the probability of improvement, each with a 95%
//! percentile interval from a stratified bootstrap (strata = tasks; the runs of each task are
//! resampled with replacement, the tasks kept).
//!
//! Scores are given per task (a stratum), runs within it, so tasks may have different numbers
//! of runs; on a rectangular runs × tasks matrix every function here equals rliable's
//! (`tests/end_to_end/rliable.rs` checks that against values rliable computed).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::stats::{iqm, mean, quantile};

/// Bootstrap resamples of every aggregate interval (rliable's default is 50,000; 10,000 puts
/// the endpoints' Monte-Carlo error well under the width of any interval our few runs give).
pub const RESAMPLES: usize = 10_000;

/// The coverage of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// Where optimality gap clips: a normalised score of 1 is the reference (rliable's γ = 1).
pub const GAMMA: f64 = 1.0;

/// A point estimate with its 95% interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub point: f64,
    pub low: f64,
    pub high: f64,
}

/// The four aggregates of rliable's interval plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// The 25%-trimmed mean of all runs of all tasks.
    Iqm,
    /// The mean over tasks of each task's mean over runs.
    Mean,
    /// The median over tasks of each task's mean over runs.
    Median,
    /// γ minus the mean over all runs of min(score, γ): how far below the reference.
    OptimalityGap,
}

impl Metric {
    pub const ALL: [Self; 4] = [Self::Iqm, Self::Mean, Self::Median, Self::OptimalityGap];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Iqm => "IQM",
            Self::Mean => "mean",
            Self::Median => "median",
            Self::OptimalityGap => "optimality gap",
        }
    }

    /// The column name of this metric in CSV files.
    #[must_use]
    pub fn field(self) -> &'static str {
        match self {
            Self::Iqm => "iqm",
            Self::Mean => "mean",
            Self::Median => "median",
            Self::OptimalityGap => "optimality_gap",
        }
    }

    /// This aggregate of `strata` (tasks without runs ignored; NaN if there are none).
    #[must_use]
    pub fn of(self, strata: &[Vec<f64>]) -> f64 {
        let tasks: Vec<&Vec<f64>> = strata.iter().filter(|s| !s.is_empty()).collect();
        let task_means: Vec<f64> = tasks.iter().map(|s| mean(s)).collect();
        let pooled: Vec<f64> = tasks.iter().flat_map(|s| s.iter().copied()).collect();
        match self {
            Self::Iqm => iqm(&pooled),
            Self::Mean => mean(&task_means),
            Self::Median => median(&task_means),
            Self::OptimalityGap => GAMMA - mean(&pooled.iter().map(|s| s.min(GAMMA)).collect::<Vec<_>>()),
        }
    }
}

/// The median, averaging the two middle values of an even count (NumPy's `median`).
#[must_use]
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    quantile(&sorted, 0.5)
}

/// The score distribution at each threshold: the fraction of all runs of all tasks whose
/// score is strictly above τ (rliable's `run_score_deviation`).
#[must_use]
pub fn fraction_above(strata: &[Vec<f64>], taus: &[f64]) -> Vec<f64> {
    let runs: Vec<f64> = strata.iter().flatten().copied().collect();
    taus.iter().map(|&tau| runs.iter().filter(|&&s| s > tau).count() as f64 / runs.len() as f64).collect()
}

/// P(X > Y): over the tasks where both have runs, the mean of the Mann–Whitney U statistic
/// of X's runs against Y's divided by the number of pairs (a tie counts one half).
#[must_use]
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    let per_task: Vec<f64> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| !a.is_empty() && !b.is_empty())
        .map(|(a, b)| {
            let wins: f64 = a
                .iter()
                .flat_map(|&u| {
                    b.iter().map(move |&v| match u.total_cmp(&v) {
                        std::cmp::Ordering::Greater => 1.0,
                        std::cmp::Ordering::Equal => 0.5,
                        std::cmp::Ordering::Less => 0.0,
                    })
                })
                .sum();
            wins / (a.len() * b.len()) as f64
        })
        .collect();
    mean(&per_task)
}

/// Draws, in every stratum, as many items as it has, with replacement, into `into`.
fn resample<T: Copy>(strata: &[Vec<T>], into: &mut [Vec<T>], rng: &mut ChaCha8Rng) {
    for (stratum, drawn) in strata.iter().zip(into.iter_mut()) {
        drawn.clear();
        drawn.extend((0..stratum.len()).map(|_| stratum[rng.random_range(0..stratum.len())]));
    }
}

/// Percentile intervals of each component of a statistic's bootstrap replicates (NumPy's
/// linear-interpolation percentiles at 2.5% and 97.5%, as arch's `conf_int` takes them).
fn percentile_intervals(point: Vec<f64>, replicates: &[Vec<f64>]) -> Vec<Interval> {
    let alpha = (1.0 - CONFIDENCE) / 2.0;
    point
        .into_iter()
        .enumerate()
        .map(|(i, point)| {
            let mut values: Vec<f64> = replicates.iter().map(|r| r[i]).collect();
            values.sort_by(f64::total_cmp);
            Interval { point, low: quantile(&values, alpha), high: quantile(&values, 1.0 - alpha) }
        })
        .collect()
}

/// A vector-valued `statistic` of `strata` with a stratified-bootstrap interval for each of
/// its components, from `resamples` resamples drawn from `rng`. The items of a stratum may be
/// scores or whole runs (e.g. a run's curve), so that every component of one replicate is
/// computed from the same resampled runs.
pub fn stratified_bootstrap<T: Copy>(
    strata: &[Vec<T>],
    resamples: usize,
    rng: &mut ChaCha8Rng,
    statistic: impl Fn(&[Vec<T>]) -> Vec<f64>,
) -> Vec<Interval> {
    let mut drawn: Vec<Vec<T>> = strata.iter().map(|s| Vec::with_capacity(s.len())).collect();
    let replicates: Vec<Vec<f64>> = (0..resamples)
        .map(|_| {
            resample(strata, &mut drawn, rng);
            statistic(&drawn)
        })
        .collect();
    percentile_intervals(statistic(strata), &replicates)
}

/// [`probability_of_improvement`] of X over Y with its interval: X and Y resampled
/// independently, each within every task (rliable's `StratifiedIndependentBootstrap`).
#[must_use]
pub fn improvement_interval(
    x: &[Vec<f64>],
    y: &[Vec<f64>],
    resamples: usize,
    rng: &mut ChaCha8Rng,
) -> Interval {
    let mut drawn_x: Vec<Vec<f64>> = x.iter().map(|s| Vec::with_capacity(s.len())).collect();
    let mut drawn_y: Vec<Vec<f64>> = y.iter().map(|s| Vec::with_capacity(s.len())).collect();
    let replicates: Vec<Vec<f64>> = (0..resamples)
        .map(|_| {
            resample(x, &mut drawn_x, rng);
            resample(y, &mut drawn_y, rng);
            vec![probability_of_improvement(&drawn_x, &drawn_y)]
        })
        .collect();
    percentile_intervals(vec![probability_of_improvement(x, y)], &replicates)[0]
}

/// Every aggregate of [`Metric::ALL`] of `strata` with its interval, from one stream.
#[must_use]
pub fn aggregates(strata: &[Vec<f64>], resamples: usize, rng: &mut ChaCha8Rng) -> Vec<(Metric, Interval)> {
    Metric::ALL
        .into_iter()
        .map(|metric| (metric, stratified_bootstrap(strata, resamples, rng, |s| vec![metric.of(s)])[0]))
        .collect()
}

/// The sample-efficiency curve: at each grid point, the IQM over all runs of all tasks of the
/// normalised score there, with its interval (runs resampled whole, so that neighbouring
/// points move together, as rliable's per-frame IQM on a runs × tasks × frames array).
/// `curves[task][run][point]`; a run without a score at a point is left out there.
#[must_use]
pub fn iqm_curve(curves: &[Vec<Vec<Option<f64>>>], resamples: usize, rng: &mut ChaCha8Rng) -> Vec<Interval> {
    let points = curves.iter().flatten().map(Vec::len).max().unwrap_or(0);
    let strata: Vec<Vec<&[Option<f64>]>> =
        curves.iter().map(|task| task.iter().map(Vec::as_slice).collect()).collect();
    stratified_bootstrap(&strata, resamples, rng, |drawn| {
        (0..points)
            .map(|i| {
                let at: Vec<f64> =
                    drawn.iter().flatten().filter_map(|run| run.get(i).copied().flatten()).collect();
                if at.is_empty() { f64::NAN } else { iqm(&at) }
            })
            .collect()
    })
}

/// A 95% percentile interval of the IQM by stratified bootstrap: each resample draws, within
/// every stratum (a task), as many runs as it has, with replacement, and takes the IQM of all
/// drawn runs. `rng` is a fixed stream, so the interval is the same on every rerun.
#[must_use]
pub fn iqm_interval(strata: &[Vec<f64>], resamples: usize, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let interval = stratified_bootstrap(strata, resamples, rng, |drawn| vec![Metric::Iqm.of(drawn)])[0];
    (interval.low, interval.high)
}

#[cfg(test)]
mod tests {
    use super::*;
    use algorithms::seeding::stream;

    fn strata() -> Vec<Vec<f64>> {
        vec![vec![0.1, 0.3, 0.3, 0.8], vec![0.5, 0.5, 0.7, 0.2], vec![1.2]]
    }

    #[test]
    fn aggregates_match_hand_computed_values_on_ragged_tasks() {
        let s = strata();
        // Pooled, sorted: 0.1 0.2 0.3 0.3 0.5 0.5 0.7 0.8 1.2; ⌊9/4⌋ = 2 cut from each end.
        assert!((Metric::Iqm.of(&s) - (0.3 + 0.3 + 0.5 + 0.5 + 0.7) / 5.0).abs() < 1e-15);
        // Task means 0.375, 0.475, 1.2.
        assert!((Metric::Mean.of(&s) - (0.375 + 0.475 + 1.2) / 3.0).abs() < 1e-15);
        assert!((Metric::Median.of(&s) - 0.475).abs() < 1e-15);
        // min(·, 1) leaves 1.2 at 1: 1 − 4.4/9.
        assert!((Metric::OptimalityGap.of(&s) - (1.0 - 4.4 / 9.0)).abs() < 1e-15);
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
        assert_eq!(fraction_above(&s, &[0.3, 1.0, 2.0]), vec![5.0 / 9.0, 1.0 / 9.0, 0.0]);
    }

    #[test]
    fn probability_of_improvement_counts_ties_as_half_and_averages_tasks() {
        let x = vec![vec![1.0, 2.0], vec![5.0]];
        let y = vec![vec![2.0, 0.0], vec![]];
        // Task 0: pairs (1,2) 0, (1,0) 1, (2,2) ½, (2,0) 1 → 2.5/4; task 1 has no Y runs.
        assert_eq!(probability_of_improvement(&x, &y), 0.625);
        assert_eq!(probability_of_improvement(&x, &x), 0.5, "a method against itself");
        let i = improvement_interval(&x, &y, 1_000, &mut stream(0, "poi"));
        assert!(i.low <= i.point && i.point <= i.high);
        assert!(i.low >= 0.0 && i.high <= 1.0);
    }

    #[test]
    fn stratified_intervals_are_reproducible_keep_strata_and_bracket_the_point() {
        let s = strata();
        let a = aggregates(&s, 2_000, &mut stream(0, "report/aggregate"));
        let b = aggregates(&s, 2_000, &mut stream(0, "report/aggregate"));
        assert_eq!(a, b, "a fixed stream gives the same intervals");
        for (metric, i) in &a {
            assert!(i.low <= i.point && i.point <= i.high, "{metric:?}: {i:?}");
        }
        // A task with one run is the same in every resample: the median of the task means is
        // between the other two tasks' resampled means, never 1.2.
        let median = a.iter().find(|(m, _)| *m == Metric::Median).unwrap().1;
        assert!(median.high < 1.0, "{median:?}");
        // Constant strata have a zero-width interval.
        let flat = stratified_bootstrap(&[vec![2.0; 3], vec![4.0]], 100, &mut stream(0, "x"), |s| {
            vec![Metric::Mean.of(s)]
        });
        assert_eq!(flat[0], Interval { point: 3.0, low: 3.0, high: 3.0 });
    }

    #[test]
    fn the_iqm_curve_resamples_whole_runs() {
        // Two tasks, runs with two grid points each; the second point of one run is missing.
        let curves =
            vec![vec![vec![Some(0.0), Some(1.0)], vec![Some(0.0), Some(1.0)]], vec![vec![Some(0.5), None]]];
        let curve = iqm_curve(&curves, 500, &mut stream(0, "curve"));
        assert_eq!(curve.len(), 2);
        assert_eq!(curve[0].point, iqm(&[0.0, 0.0, 0.5]));
        assert_eq!(curve[1], Interval { point: 1.0, low: 1.0, high: 1.0 });
    }

    #[test]
    fn the_bootstrap_interval_is_reproducible_and_brackets_the_iqm() {
        let strata = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![10.0, 12.0, 14.0]];
        let a = iqm_interval(&strata, 2_000, &mut stream(0, "report/bootstrap"));
        let b = iqm_interval(&strata, 2_000, &mut stream(0, "report/bootstrap"));
        assert_eq!(a, b, "a fixed stream gives the same interval");
        let all: Vec<f64> = strata.concat();
        assert!(a.0 < iqm(&all) && iqm(&all) < a.1, "{a:?} around {}", iqm(&all));
        assert_eq!(iqm_interval(&[vec![7.0; 4]], 100, &mut stream(0, "x")), (7.0, 7.0));
    }
}
