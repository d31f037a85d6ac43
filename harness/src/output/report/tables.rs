//! Tables 1–4 of the paper computed from our runs, each beside the paper's own numbers
//! (spec/ALGORITHMS.md §9). Every caption says which cells are missing, if any.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use algorithms::seeding::stream;

use super::paper;
use super::runs::{RunKey, Runs};
use super::stats::{
    BOOTSTRAP_RESAMPLES, final_return, iqm, iqm_interval, max_average_return, mean, on_grid, std_ddof0,
};
use super::table::{ColumnSpec, Entry, Table};

/// Table 2's and Table 4's statistics of one (task, method).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub seeds: usize,
    /// Mean ± std (ddof 0) over seeds of the per-run max average return (§9).
    pub max_average: (f64, f64),
    /// Mean ± std over seeds of the mean of each run's last 10 evaluations.
    pub final_return: (f64, f64),
    /// IQM of the per-run max average returns, with its 95% bootstrap interval.
    pub iqm: (f64, f64, f64),
    /// D-26's alternative (`metrics.table2_mode = max_of_mean_curve`): the maximum of the
    /// mean over seeds of the grid curves, and the std over seeds at that grid point.
    pub max_of_mean_curve: (f64, f64),
}

/// D-26: the seeds' curves on the grid 0, freq, 2·freq, … ≤ total (step function, §8), their
/// mean at each point where every seed has a score, the maximum of that mean after step 0,
/// and the std over seeds there.
fn max_of_mean_curve(
    runs: &Runs,
    task: &str,
    method: &str,
    (total, freq): (usize, usize),
) -> Option<(f64, f64)> {
    let grid: Vec<usize> = (1..=total / freq.max(1)).map(|k| k * freq.max(1)).collect();
    let curves: Vec<Vec<Option<f64>>> = runs.of(task, method).map(|(_, c)| on_grid(c, &grid)).collect();
    (0..grid.len())
        .filter_map(|i| curves.iter().map(|c| c[i]).collect::<Option<Vec<f64>>>())
        .map(|values| (mean(&values), std_ddof0(&values)))
        .reduce(|best, next| if next.0 > best.0 { next } else { best })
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
    let (low, high) = iqm_interval(std::slice::from_ref(&maxima), BOOTSTRAP_RESAMPLES, &mut rng);
    Some(Comparison {
        seeds: maxima.len(),
        max_average: (mean(&maxima), std_ddof0(&maxima)),
        final_return: (mean(&finals), std_ddof0(&finals)),
        iqm: (iqm(&maxima), low, high),
        max_of_mean_curve: max_of_mean_curve(runs, task, method, grid).unwrap_or((f64::NAN, f64::NAN)),
    })
}

/// "INCOMPLETE: built from 3 of 4 cells; missing: …" when cells are missing, and "STALE: …"
/// for stale cells used anyway, else "".
fn completeness(runs: &Runs, keep: impl Fn(&RunKey) -> bool, expected: usize) -> String {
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
    pub methods: Vec<&'a str>,
    pub seeds: Vec<u64>,
    pub profile: &'a str,
    pub total_steps: usize,
    /// The evaluation grid's step (for the mean curve, §9 D-26).
    pub freq_steps: usize,
    pub eval_episodes: usize,
}

impl Scope<'_> {
    fn describe(&self) -> String {
        let seeds: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
        format!("profile {}, {} env steps per run, seeds {}", self.profile, self.total_steps, seeds.join(","))
    }

    fn expects(&self, key: &RunKey) -> bool {
        self.tasks.contains(&key.task.as_str())
            && self.methods.contains(&key.method.as_str())
            && self.seeds.contains(&key.seed)
    }

    fn cells(&self) -> usize {
        self.tasks.len() * self.methods.len() * self.seeds.len()
    }
}

/// Table 2 (or Table 4, with `paper::TABLE4`): per task × method, our statistic beside the
/// paper's; best mean per task in bold.
#[must_use]
pub fn comparison_table(
    runs: &Runs,
    scope: &Scope,
    title: &str,
    published: &[(&str, &str, f64, f64)],
) -> Table {
    let caption = format!(
        "{title}: max average return, mean ± std (ddof 0) over seeds of each run's best evaluation (§9), beside the paper's; \
         also the mean of the last 10 evaluations, the IQM with a 95% stratified-bootstrap interval ({BOOTSTRAP_RESAMPLES} \
         resamples), and the maximum of the seeds' mean curve with the std there (D-26). {}.{}",
        scope.describe(),
        completeness(runs, |k| scope.expects(k), scope.cells())
    );
    let columns = vec![
        ColumnSpec::new("task", &["task"]),
        ColumnSpec::new("method", &["method"]),
        ColumnSpec::new("seeds", &["seeds"]),
        ColumnSpec::new("max average return", &["max_average_mean", "max_average_std"]),
        ColumnSpec::new("paper", &["paper_mean", "paper_std"]),
        ColumnSpec::new("Δ vs paper", &["difference"]),
        ColumnSpec::new("final (last 10)", &["final_mean", "final_std"]),
        ColumnSpec::new("IQM [95% CI]", &["iqm", "iqm_low", "iqm_high"]),
        ColumnSpec::new("max of mean curve", &["max_of_mean_curve", "max_of_mean_curve_std"]),
    ];
    let mut rows = Vec::new();
    for task in &scope.tasks {
        let stats: Vec<(&str, Option<Comparison>)> = scope
            .methods
            .iter()
            .map(|m| (*m, comparison(runs, task, m, (scope.total_steps, scope.freq_steps))))
            .collect();
        let best = stats.iter().filter_map(|(_, s)| s.as_ref().map(|s| s.max_average.0)).reduce(f64::max);
        for (method, s) in stats {
            let ours = s.as_ref().map(|s| s.max_average);
            let theirs = paper::mean_std(published, task, method);
            rows.push(vec![
                Entry::text(*task),
                Entry::text(method),
                Entry::text(s.as_ref().map_or(0, |s| s.seeds).to_string()),
                Entry::mean_std(ours).bold(ours.is_some_and(|o| Some(o.0) == best)),
                Entry::mean_std(theirs),
                Entry::number(ours.zip(theirs).map(|(o, p)| o.0 - p.0), 0),
                Entry::mean_std(s.as_ref().map(|s| s.final_return)),
                Entry::interval(s.as_ref().map(|s| s.iqm)),
                Entry::mean_std(s.as_ref().map(|s| s.max_of_mean_curve).filter(|m| m.0.is_finite())),
            ]);
        }
    }
    Table { caption, columns, rows }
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
            let theirs = paper::table1(task, method);
            rows.push(vec![
                Entry::text(*task),
                Entry::text(method),
                Entry::number(value, 0).bold(value.is_some() && value == best),
                Entry::number(theirs, 0),
                Entry::number(value.zip(theirs).map(|(o, p)| o - p), 0),
            ]);
        }
    }
    Table { caption, columns, rows }
}

/// Table 3's three shares of one C2HRL run, per agent name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Distribution {
    /// Share of the run's environment steps (the paper's rate, D-25).
    pub steps: BTreeMap<String, f64>,
    /// Share of its iterations.
    pub iterations: BTreeMap<String, f64>,
    /// Share of the UCB choices after the forced phase (the iterations UCB chose).
    pub ucb_choices: BTreeMap<String, f64>,
}

/// The resource distribution of one run's iteration log (§9, Table 3).
#[must_use]
pub fn distribution(log: &[super::runs::Iteration]) -> Distribution {
    let share = |selected: &dyn Fn(&super::runs::Iteration) -> bool,
                 weight: &dyn Fn(&super::runs::Iteration) -> f64| {
        let mut totals: BTreeMap<String, f64> = BTreeMap::new();
        for it in log.iter().filter(|i| selected(i)) {
            *totals.entry(it.agent_name.clone()).or_default() += weight(it);
        }
        let all: f64 = totals.values().sum();
        totals.into_iter().map(|(k, v)| (k, if all > 0.0 { v / all } else { 0.0 })).collect()
    };
    Distribution {
        steps: share(&|_| true, &|i| i.steps as f64),
        iterations: share(&|_| true, &|_| 1.0),
        ucb_choices: share(&|i| !i.forced, &|_| 1.0),
    }
}

/// One agent's part of a C2HRL run, in pool order: its share of the environment steps
/// (Table 3's statistic, D-25) and how many iterations it ran.
#[derive(Debug, Clone, PartialEq)]
pub struct StepShare {
    pub agent_name: String,
    pub share: f64,
    pub iterations: usize,
}

/// Each agent's [`StepShare`] of one run's iteration log, in the order of the pool.
#[must_use]
pub fn step_shares(log: &[algorithms::methods::c2hrl::IterationRecord]) -> Vec<StepShare> {
    let iterations: Vec<super::runs::Iteration> = log.iter().map(super::runs::Iteration::from).collect();
    let shares = distribution(&iterations).steps;
    let mut agents: Vec<(usize, &str)> = log.iter().map(|r| (r.agent, r.agent_name.as_str())).collect();
    agents.sort_unstable();
    agents.dedup();
    agents
        .into_iter()
        .map(|(index, name)| StepShare {
            agent_name: name.to_owned(),
            share: shares.get(name).copied().unwrap_or_default(),
            iterations: log.iter().filter(|r| r.agent == index).count(),
        })
        .collect()
}

/// The agents of C2HRL's pool as Table 3 orders them.
pub const POOL: [&str; 3] = ["ea", "sac", "td3"];

/// Table 3: C2HRL's resource distribution rate per task × seed × agent, beside the paper's.
#[must_use]
pub fn table3(runs: &Runs, scope: &Scope) -> Table {
    let caption = format!(
        "Table 3: resource distribution rate of C2HRL (share of environment steps run by each agent, forced phase \
         included, D-25), beside the paper's; the dominant agent in bold; also the shares of iterations and of UCB \
         choices after the forced phase (EA/SAC/TD3). {}.{}",
        scope.describe(),
        completeness(
            runs,
            |k| k.method == "c2hrl" && scope.expects(k),
            scope.tasks.len() * scope.seeds.len()
        )
    );
    let mut columns = vec![ColumnSpec::new("task", &["task"]), ColumnSpec::new("seed", &["seed"])];
    for agent in POOL {
        let upper = agent.to_uppercase();
        columns.push(ColumnSpec::new(&upper, &[&format!("{agent}_rate")]));
        columns.push(ColumnSpec::new(&format!("{upper} (paper)"), &[&format!("{agent}_paper")]));
    }
    columns.push(ColumnSpec::new("iterations", &["ea_iterations", "sac_iterations", "td3_iterations"]));
    columns.push(ColumnSpec::new("UCB choices", &["ea_ucb", "sac_ucb", "td3_ucb"]));
    let mut rows = Vec::new();
    // The paper's task order, then seeds.
    let logs = scope.tasks.iter().flat_map(|task| {
        runs.selections
            .iter()
            .filter(move |(key, _)| key.is(task, "c2hrl"))
            .map(|(key, log)| (&key.task, key.seed, log))
    });
    for (task, seed, log) in logs {
        let d = distribution(log);
        let rate = |a: &str| d.steps.get(a).copied().unwrap_or(0.0);
        let top = POOL.iter().map(|a| rate(a)).fold(0.0, f64::max);
        let mut row = vec![Entry::text(task.as_str()), Entry::text(seed.to_string())];
        for agent in POOL {
            row.push(Entry::number(Some(rate(agent)), 2).bold(rate(agent) == top));
            row.push(Entry::number(paper::table3(task, agent, seed), 2));
        }
        for shares in [&d.iterations, &d.ucb_choices] {
            if shares.is_empty() {
                // No UCB choice yet: the budget ended inside the forced phase.
                row.push(Entry::missing(POOL.len()));
                continue;
            }
            let values: Vec<f64> = POOL.iter().map(|a| shares.get(*a).copied().unwrap_or(0.0)).collect();
            let shown: Vec<String> = values.iter().map(|v| format!("{v:.2}")).collect();
            row.push(Entry {
                display: shown.join("/"),
                raw: values.iter().map(|v| format!("{v:?}")).collect(),
                bold: false,
            });
        }
        rows.push(row);
    }
    Table { caption, columns, rows }
}

#[cfg(test)]
mod tests {
    use super::super::runs::Iteration;
    use super::*;

    fn it(agent: &str, forced: bool, steps: u64) -> Iteration {
        Iteration { agent_name: agent.into(), forced, steps, total_steps: 0 }
    }

    #[test]
    fn table3s_rate_counts_environment_steps_forced_phase_included() {
        let log =
            [it("td3", true, 1_000), it("sac", true, 1_000), it("ea", true, 1_000), it("td3", false, 7_000)];
        let d = distribution(&log);
        assert_eq!(d.steps["td3"], 0.8);
        assert_eq!(d.steps["ea"], 0.1);
        assert_eq!(d.iterations["td3"], 0.5);
        assert_eq!(d.ucb_choices["td3"], 1.0);
        assert!(!d.ucb_choices.contains_key("ea"));
    }
}
