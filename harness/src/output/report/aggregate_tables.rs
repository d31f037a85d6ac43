//! The tables over all tasks at once (rliable's protocol, see `aggregate`): per method, the
//! IQM, mean, median and optimality gap of normalised scores with stratified-bootstrap
//! intervals; the probability that C2HRL improves on each baseline and each ablation on
//! C2HRL; and every run's scores as one tidy CSV.

use algorithms::seeding::stream;

use super::aggregate::{self, Interval, Metric, RESAMPLES};
use super::normalise::Normaliser;
use super::runs::Runs;
use super::stats::{area_under_curve, final_return, max_average_return};
use super::table::{ColumnSpec, Entry, Table};
use super::tables::{MIN_RUNS_FOR_IQM as MIN_RUNS, Scope, completeness};

/// Which per-run score is aggregated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScoreKind {
    /// The paper's statistic: the best evaluation of a run (§9; biased upward by the max).
    MaxAverage,
    /// The mean of a run's last 10 evaluations (what rliable's users report).
    Final,
}

impl ScoreKind {
    pub const ALL: [Self; 2] = [Self::MaxAverage, Self::Final];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::MaxAverage => "max average return",
            Self::Final => "final (last 10)",
        }
    }

    #[must_use]
    pub fn field(self) -> &'static str {
        match self {
            Self::MaxAverage => "max_average",
            Self::Final => "final",
        }
    }

    fn of(self, curve: &[algorithms::evaluation::EvalPoint]) -> Option<f64> {
        match self {
            Self::MaxAverage => max_average_return(curve),
            Self::Final => final_return(curve),
        }
    }
}

/// `method`'s normalised `kind` scores per task of `scope` (a stratum per task, in order).
#[must_use]
pub fn normalised_strata(
    runs: &Runs,
    scope: &Scope,
    normaliser: &Normaliser,
    method: &str,
    kind: ScoreKind,
) -> Vec<Vec<f64>> {
    scope
        .tasks
        .iter()
        .map(|task| runs.of(task, method).filter_map(|(_, c)| normaliser.score(task, kind.of(c)?)).collect())
        .collect()
}

fn entry(i: Interval) -> Entry {
    Entry::decimals_interval(Some((i.point, i.low, i.high)), 2)
}

/// The aggregate table: per score kind and method, every [`Metric`] with its interval.
#[must_use]
pub fn aggregate_table(runs: &Runs, scope: &Scope, normaliser: &Normaliser, title: &str) -> Table {
    let caption = format!(
        "Aggregates over tasks of {title}: IQM, mean, median and optimality gap of normalised scores, with 95% \
         stratified-bootstrap intervals. {}.{}",
        scope.describe(),
        completeness(runs, |k| scope.expects(k), scope.cells())
    );
    let notes = format!(
        "How to read it (Agarwal et al. 2021): IQM is the 25% trimmed mean of all runs; mean and median are over \
         tasks of the per-task mean; the optimality gap is 1 minus the mean of min(score, 1), lower is better. Each \
         interval resamples the runs within each task ({RESAMPLES} resamples). {} With fewer than {MIN_RUNS} runs on \
         a task the intervals understate the uncertainty (a bootstrap redraws only the runs there are).",
        normaliser.describe(),
    );
    let mut columns = vec![
        ColumnSpec::new("score", &["score"]),
        ColumnSpec::new("method", &["method"]),
        ColumnSpec::new("runs", &["runs"]),
    ];
    for metric in Metric::ALL {
        let f = metric.field();
        columns.push(ColumnSpec::new(
            &format!("{} [95% CI]", metric.name()),
            &[f, &format!("{f}_low"), &format!("{f}_high")],
        ));
    }
    let mut rows = Vec::new();
    for kind in ScoreKind::ALL {
        for method in &scope.methods {
            let strata = normalised_strata(runs, scope, normaliser, method, kind);
            let n: usize = strata.iter().map(Vec::len).sum();
            if n == 0 {
                continue;
            }
            let mut rng = stream(0, &format!("report/aggregate/{method}/{}", kind.field()));
            let mut row = vec![Entry::text(kind.name()), Entry::name(method), Entry::text(n.to_string())];
            row.extend(
                aggregate::aggregates(&strata, RESAMPLES, &mut rng).into_iter().map(|(_, i)| entry(i)),
            );
            rows.push(row);
        }
    }
    Table { caption, notes, columns, rows }
}

/// The pairs whose probability of improvement a report gives: C2HRL over each baseline, and
/// each ablation over C2HRL (in `methods`' order).
#[must_use]
pub fn improvement_pairs<'a>(methods: &[&'a str]) -> Vec<(&'a str, &'a str)> {
    let Some(&c2hrl) = methods.iter().find(|m| **m == "c2hrl") else { return Vec::new() };
    methods
        .iter()
        .filter(|m| **m != c2hrl)
        .map(|&m| if m.starts_with("c2hrl-") { (m, c2hrl) } else { (c2hrl, m) })
        .collect()
}

/// The probability-of-improvement table: P(X > Y) of each pair, per score kind.
#[must_use]
pub fn improvement_table(runs: &Runs, scope: &Scope, normaliser: &Normaliser, title: &str) -> Table {
    let caption = format!(
        "Probability of improvement in {title}: P(X > Y) of each pair of methods over tasks, with 95% intervals. {}.{}",
        scope.describe(),
        completeness(runs, |k| scope.expects(k), scope.cells())
    );
    let notes = format!(
        "How to read it (Agarwal et al. 2021): P(X > Y) is the chance that a run of X on a task scores above a run \
         of Y (the Mann–Whitney U statistic over all pairs of runs, a tie counting one half), averaged over tasks; \
         its interval resamples X's and Y's runs independently within each task ({RESAMPLES} resamples). 0.5 is no \
         difference. Bold where the interval excludes 0.5 and both sides have at least {MIN_RUNS} runs on every \
         task; with fewer, a bootstrap can only redraw the few runs there are and its interval understates the \
         uncertainty, so read it as descriptive. Normalising (increasing per task) does not change P."
    );
    let columns = vec![
        ColumnSpec::new("score", &["score"]),
        ColumnSpec::new("X", &["x"]),
        ColumnSpec::new("Y", &["y"]),
        ColumnSpec::new("P(X > Y) [95% CI]", &["probability", "probability_low", "probability_high"]),
        ColumnSpec::new("excludes 0.5", &["excludes_half"]),
        ColumnSpec::new("fewest runs on a task", &["min_runs"]),
    ];
    let mut rows = Vec::new();
    for kind in ScoreKind::ALL {
        for (x, y) in improvement_pairs(&scope.methods) {
            let (sx, sy) = (
                normalised_strata(runs, scope, normaliser, x, kind),
                normalised_strata(runs, scope, normaliser, y, kind),
            );
            if sx.iter().zip(&sy).all(|(a, b)| a.is_empty() || b.is_empty()) {
                continue;
            }
            let mut rng = stream(0, &format!("report/improvement/{x}/{y}/{}", kind.field()));
            let i = aggregate::improvement_interval(&sx, &sy, RESAMPLES, &mut rng);
            let excludes = i.low > 0.5 || i.high < 0.5;
            let fewest = sx.iter().chain(&sy).map(Vec::len).filter(|&n| n > 0).min().unwrap_or(0);
            rows.push(vec![
                Entry::text(kind.name()),
                Entry::name(x),
                Entry::name(y),
                entry(i).bold(excludes && fewest >= MIN_RUNS),
                Entry::text(if excludes { "yes" } else { "no" }),
                Entry::text(fewest.to_string()),
            ]);
        }
    }
    Table { caption, notes, columns, rows }
}

/// Every complete run of `scope` as one CSV row: its keys, scores, and normalised scores
/// with the anchors they come from.
pub fn scores_csv(runs: &Runs, scope: &Scope, normaliser: &Normaliser) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record([
        "task",
        "method",
        "seed",
        "max_average_return",
        "final_return",
        "area_under_curve",
        "random_return",
        "reference_return",
        "reference_method",
        "normalised_max_average",
        "normalised_final",
    ])?;
    let number = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:?}"));
    for task in &scope.tasks {
        let anchors = normaliser.anchors.get(*task);
        for method in &scope.methods {
            for (seed, curve) in runs.of(task, method).filter(|(s, _)| scope.seeds.contains(s)) {
                let (max, last) = (max_average_return(curve), final_return(curve));
                writer.write_record([
                    (*task).to_owned(),
                    (*method).to_owned(),
                    seed.to_string(),
                    number(max),
                    number(last),
                    number(area_under_curve(curve, scope.total_steps)),
                    number(anchors.map(|a| a.random)),
                    number(anchors.map(|a| a.reference)),
                    anchors.map_or_else(String::new, |a| a.reference_method.to_owned()),
                    number(max.and_then(|v| normaliser.score(task, v))),
                    number(last.and_then(|v| normaliser.score(task, v))),
                ])?;
            }
        }
    }
    let bytes = writer.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
    String::from_utf8(bytes).map_err(|e| csv::Error::from(std::io::Error::other(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c2hrl_is_compared_with_each_baseline_and_each_ablation_with_c2hrl() {
        assert_eq!(
            improvement_pairs(&["c2hrl", "cerl", "sac", "td3"]),
            vec![("c2hrl", "cerl"), ("c2hrl", "sac"), ("c2hrl", "td3")]
        );
        assert_eq!(
            improvement_pairs(&["c2hrl", "c2hrl-hm", "c2hrl-gc"]),
            vec![("c2hrl-hm", "c2hrl"), ("c2hrl-gc", "c2hrl")]
        );
        assert!(improvement_pairs(&["td3", "sac"]).is_empty());
    }
}
