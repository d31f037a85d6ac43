//! Tables 1–4 of the paper computed from our runs, each beside the paper's own numbers
//! (ALGORITHM.md §9). Every caption says which cells are missing, if any.

use std::fmt::Write as _;

use algorithms::seeding::stream;

use super::aggregate::{RESAMPLES, iqm_interval};
use super::paper;
use super::runs::{RunKey, Runs};
use super::stats::{ALPHA, Summary, final_return, iqm, max_average_return, mean, on_grid, std_ddof0, welch};
use super::table::{ColumnSpec, Entry, Table};

/// Table 2's and Table 4's statistics of one (task, method).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub seeds: usize,
    /// Mean ± std (ddof 0) over seeds of the per-run max average return (§9).
    pub max_average: (f64, f64),
    /// The same as a sample, for Welch's test.
    pub summary: Summary,
    /// Mean ± std over seeds of the mean of each run's last 10 evaluations.
    pub final_return: (f64, f64),
    /// IQM of the per-run max average returns, with its 95% bootstrap interval.
    pub iqm: (f64, f64, f64),
    /// D-26's alternative (`metrics.table2_mode = max_of_mean_curve`): the maximum of the
    /// mean over seeds of the grid curves, and the std over seeds at that grid point.
    pub max_of_mean_curve: (f64, f64),
}

/// D-26: the seeds' curves on the grid freq, 2·freq, … ≤ total (step function, §8): the
/// seeds' scores at each point where every seed has one, in step order.
pub(super) fn scores_on_grid(
    runs: &Runs,
    task: &str,
    variant: &str,
    (total, freq): (usize, usize),
) -> Vec<Vec<f64>> {
    let grid: Vec<usize> = (1..=total / freq.max(1)).map(|k| k * freq.max(1)).collect();
    let curves: Vec<Vec<Option<f64>>> = runs.of(task, variant).map(|(_, c)| on_grid(c, &grid)).collect();
    (0..grid.len()).filter_map(|i| curves.iter().map(|c| c[i]).collect::<Option<Vec<f64>>>()).collect()
}

/// The grid point of [`scores_on_grid`] whose mean over seeds is largest (the first of
/// equal ones): D-26's max of the mean curve, after step 0.
pub(super) fn best_mean_point(points: &[Vec<f64>]) -> Option<&[f64]> {
    points.iter().map(Vec::as_slice).reduce(|best, next| if mean(next) > mean(best) { next } else { best })
}

/// D-26's maximum of the mean curve and the std over seeds there.
fn max_of_mean_curve(runs: &Runs, task: &str, method: &str, grid: (usize, usize)) -> Option<(f64, f64)> {
    best_mean_point(&scores_on_grid(runs, task, method, grid)).map(|values| (mean(values), std_ddof0(values)))
}

/// The statistics of `method` on `task` (grid `(total_steps, freq_steps)`), if it has runs.
#[must_use]
pub fn comparison(runs: &Runs, task: &str, method: &str, grid: (usize, usize)) -> Option<Comparison> {
    let maxima: Vec<f64> = runs.of(task, method).filter_map(|(_, c)| max_average_return(c)).collect();
    let finals: Vec<f64> = runs.of(task, method).filter_map(|(_, c)| final_return(c)).collect();
    if maxima.is_empty() {
        return None;
    }
    // One stratum: the runs of this task. The stream is named after the cell, so an interval
    // does not depend on which other cells the report holds.
    let mut rng = stream(0, &format!("report/bootstrap/{task}/{method}"));
    let (low, high) = iqm_interval(std::slice::from_ref(&maxima), RESAMPLES, &mut rng);
    Some(Comparison {
        seeds: maxima.len(),
        max_average: (mean(&maxima), std_ddof0(&maxima)),
        summary: Summary::of(&maxima),
        final_return: (mean(&finals), std_ddof0(&finals)),
        iqm: (iqm(&maxima), low, high),
        max_of_mean_curve: max_of_mean_curve(runs, task, method, grid).unwrap_or((f64::NAN, f64::NAN)),
    })
}

/// "INCOMPLETE: built from 3 of 4 cells; missing: …" when cells are missing, and "STALE: …"
/// for stale cells used anyway, else "".
pub(super) fn completeness(runs: &Runs, keep: impl Fn(&RunKey) -> bool, expected: usize) -> String {
    let missing = runs.incomplete_where(&keep);
    let stale: Vec<String> = runs.stale.iter().filter(|k| keep(k)).map(ToString::to_string).collect();
    let mut text = String::new();
    if !missing.is_empty() {
        text = format!(
            " INCOMPLETE: built from {} of {expected} cells; missing: {}.",
            expected.saturating_sub(missing.len()),
            missing.join(", ")
        );
    }
    if !stale.is_empty() {
        let _ = write!(
            text,
            " STALE: includes {} cells that ran with another configuration (--allow-stale): {}.",
            stale.len(),
            stale.join(", ")
        );
    }
    text
}

/// What a table was computed from, for its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Scope<'a> {
    pub tasks: Vec<&'a str>,
    /// The rows: variants (a plain method's is its own name), grouped by method.
    pub methods: Vec<&'a str>,
    /// Each row's method, whose published number it stands beside.
    pub method_of: std::collections::BTreeMap<&'a str, &'a str>,
    pub seeds: Vec<u64>,
    pub profile: &'a str,
    pub total_steps: usize,
    /// The evaluation grid's step (for the mean curve, §9 D-26).
    pub freq_steps: usize,
    pub eval_episodes: usize,
    /// Whether the runs have the paper's settings and budget (profile `paper`, scale 1, and
    /// `paper::BUDGET_STEPS` steps), where a difference to the paper's numbers is a test of
    /// the reproduction; a shorter run of the same settings is not.
    pub at_papers_budget: bool,
    /// `metrics.std_ddof` of every printed std over runs (0: population, 1: sample).
    pub std_ddof: usize,
}

impl Scope<'_> {
    /// The heading of the paper's column: at another budget it says which budget the
    /// paper's numbers are from.
    fn papers_heading(&self) -> String {
        if self.at_papers_budget {
            "paper".to_owned()
        } else {
            format!("paper ({}M steps)", paper::BUDGET_STEPS / 1_000_000)
        }
    }

    pub(super) fn describe(&self) -> String {
        let seeds: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
        format!("profile {}, {} env steps per run, seeds {}", self.profile, self.total_steps, seeds.join(","))
    }

    /// The method of the row `variant` (the name itself where the scope does not know it).
    #[must_use]
    pub fn method_of<'b>(&'b self, variant: &'b str) -> &'b str {
        self.method_of.get(variant).copied().unwrap_or(variant)
    }

    pub(super) fn expects(&self, key: &RunKey) -> bool {
        self.tasks.contains(&key.task.as_str())
            && self.methods.contains(&key.variant.as_str())
            && self.seeds.contains(&key.seed)
    }

    /// A (mean, population std) over `n` runs as the tables print it: with the std at
    /// `std_ddof` (√(n / (n − 1)) larger for the sample std; undefined for one run).
    #[must_use]
    pub fn shown(&self, (mean, std_ddof0): (f64, f64), n: usize) -> (f64, f64) {
        match self.std_ddof {
            0 => (mean, std_ddof0),
            ddof if n > ddof => (mean, std_ddof0 * (n as f64 / (n - ddof) as f64).sqrt()),
            _ => (mean, f64::NAN),
        }
    }

    pub(super) fn cells(&self) -> usize {
        self.tasks.len() * self.methods.len() * self.seeds.len()
    }
}

/// Runs per cell below which a per-cell IQM and its interval are left out: with fewer, the
/// IQM trims nothing (⌊n/4⌋ = 0) and a bootstrap of 2–4 values is not an interval estimate.
pub const MIN_RUNS_FOR_IQM: usize = 5;

/// Whether the leader of a task (largest mean) is ahead of every other method there by
/// Welch's two-sided t-test at α = 0.05 on the per-run statistic; `false` if any side has
/// fewer than 2 runs.
fn leads_significantly(leader: Summary, others: &[Summary]) -> bool {
    !others.is_empty() && others.iter().all(|&o| welch(leader, o).is_some_and(|w| w.t > 0.0 && w.p < ALPHA))
}

/// Table 2 (or Table 4, with `paper::TABLE4`): per task × method, our statistic beside the
/// paper's. A leader is bold only when Welch's test separates it from every other method.
#[must_use]
pub fn comparison_table(
    runs: &Runs,
    scope: &Scope,
    title: &str,
    published: &[(&str, &str, f64, f64)],
) -> Table {
    let grid = (scope.total_steps, scope.freq_steps);
    let all: Vec<Vec<(&str, Option<Comparison>)>> = scope
        .tasks
        .iter()
        .map(|task| scope.methods.iter().map(|m| (*m, comparison(runs, task, m, grid))).collect())
        .collect();
    let show_iqm = all.iter().flatten().all(|(_, c)| c.as_ref().is_none_or(|c| c.seeds >= MIN_RUNS_FOR_IQM));
    let mut caption = format!(
        "{title}: max average return, mean ± std over n runs, beside the paper's (5 runs). {}.",
        scope.describe()
    );
    caption.push_str(&completeness(runs, |k| scope.expects(k), scope.cells()));
    let mut notes = format!(
        "How to read it. Max average return is each run's best evaluation (the paper's statistic: a run's highest \
         evaluation, the untrained one at step 0 excluded), mean ± std (ddof {}) over the runs; also the mean ± std of \
         each run's last 10 evaluations, and the maximum of the runs' mean curve with the std there (the other reading \
         of the paper's number). Bold: the task's largest mean, only where Welch's two-sided t-test puts it above every \
         other method's at α = {ALPHA} (n ≥ 2 on both sides).",
        scope.std_ddof,
    );
    if show_iqm {
        let _ = write!(notes, " IQM with a 95% bootstrap interval over the runs ({RESAMPLES} resamples).");
    } else {
        let _ = write!(
            notes,
            " No per-cell IQM: with fewer than {MIN_RUNS_FOR_IQM} runs it trims nothing and its bootstrap interval is \
             no estimate (the aggregate table pools all tasks instead)."
        );
    }
    if scope.at_papers_budget {
        notes.push_str(
            " Δ vs paper: our mean minus the paper's, with the p-value of Welch's t-test from both sides' mean, std \
             and n.",
        );
    } else {
        notes.push_str(" No Δ vs paper: these runs' budget is not the paper's, so the gap is not a test.");
    }
    let mut columns = vec![
        ColumnSpec::new("task", &["task"]),
        ColumnSpec::new("method", &["method"]),
        ColumnSpec::new("n", &["n"]),
        ColumnSpec::new("max average return", &["max_average_mean", "max_average_std"]),
        ColumnSpec::new(&scope.papers_heading(), &["paper_mean", "paper_std"]),
    ];
    if scope.at_papers_budget {
        columns.push(ColumnSpec::new("Δ vs paper", &["difference"]));
        columns.push(ColumnSpec::new("p (Welch)", &["difference_p"]));
    }
    columns.push(ColumnSpec::new("final (last 10)", &["final_mean", "final_std"]));
    if show_iqm {
        columns.push(ColumnSpec::new("IQM [95% CI]", &["iqm", "iqm_low", "iqm_high"]));
    }
    columns.push(ColumnSpec::new("max of mean curve", &["max_of_mean_curve", "max_of_mean_curve_std"]));
    let mut rows = Vec::new();
    for (task, stats) in scope.tasks.iter().zip(&all) {
        let summaries: Vec<Option<Summary>> =
            stats.iter().map(|(_, s)| s.as_ref().map(|s| s.summary)).collect();
        let leader = summaries
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (i, s)))
            .max_by(|a, b| a.1.mean.total_cmp(&b.1.mean));
        let bold = leader.filter(|&(i, l)| {
            let others: Vec<Summary> =
                summaries.iter().enumerate().filter(|(j, _)| *j != i).filter_map(|(_, s)| *s).collect();
            leads_significantly(l, &others)
        });
        for (i, (method, s)) in stats.iter().enumerate() {
            let ours = s.as_ref().map(|s| s.max_average);
            let shown = |pair: Option<(f64, f64)>| pair.zip(s.as_ref()).map(|(p, s)| scope.shown(p, s.seeds));
            let theirs = paper::mean_std(published, task, scope.method_of(method));
            let mut row = vec![
                Entry::text(*task),
                Entry::name(method),
                Entry::text(s.as_ref().map_or(0, |s| s.seeds).to_string()),
                Entry::mean_std(shown(ours)).bold(bold.is_some_and(|(b, _)| b == i)),
                Entry::mean_std(theirs),
            ];
            if scope.at_papers_budget {
                let test = s.as_ref().zip(theirs).and_then(|(s, (mean, std_ddof0))| {
                    welch(s.summary, Summary { mean, std_ddof0, n: paper::RUNS })
                });
                row.push(Entry::number(ours.zip(theirs).map(|(o, p)| o.0 - p.0), 0));
                row.push(Entry::number(test.map(|w| w.p), 3));
            }
            row.push(Entry::mean_std(shown(s.as_ref().map(|s| s.final_return))));
            if show_iqm {
                row.push(Entry::interval(s.as_ref().map(|s| s.iqm)));
            }
            row.push(Entry::mean_std(shown(
                s.as_ref().map(|s| s.max_of_mean_curve).filter(|m| m.0.is_finite()),
            )));
            rows.push(row);
        }
    }
    Table { caption, notes, columns, rows }
}

/// Table 1: one run (seed 0) of each method; best per task in bold.
#[must_use]
pub fn table1(runs: &Runs, scope: &Scope) -> Table {
    let caption = format!(
        "Table 1: max average return of one run (seed 0) over {} evaluation episodes, beside the paper's. {}.{}",
        scope.eval_episodes,
        scope.describe(),
        completeness(runs, |k| k.seed == 0 && scope.expects(k), scope.tasks.len() * scope.methods.len())
    );
    let columns = vec![
        ColumnSpec::new("task", &["task"]),
        ColumnSpec::new("method", &["method"]),
        ColumnSpec::new("max average return", &["max_average"]),
        ColumnSpec::new("paper", &["paper"]),
        ColumnSpec::new("Δ vs paper", &["difference"]),
    ];
    let mut rows = Vec::new();
    for task in &scope.tasks {
        let ours: Vec<(&str, Option<f64>)> = scope
            .methods
            .iter()
            .map(|m| (*m, runs.of(task, m).find(|(s, _)| *s == 0).and_then(|(_, c)| max_average_return(c))))
            .collect();
        let best = ours.iter().filter_map(|(_, v)| *v).reduce(f64::max);
        for (method, value) in ours {
            let theirs = paper::table1(task, scope.method_of(method));
            rows.push(vec![
                Entry::text(*task),
                Entry::name(method),
                Entry::number(value, 0).bold(value.is_some() && value == best),
                Entry::number(theirs, 0),
                Entry::number(value.zip(theirs).map(|(o, p)| o - p), 0),
            ]);
        }
    }
    Table { caption, notes: String::new(), columns, rows }
}
