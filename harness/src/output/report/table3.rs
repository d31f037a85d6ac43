//! Table 3 of the paper (ALGORITHM.md §9): how C2HRL distributed its environment steps
//! over the agents of its pool, as distributions over runs beside the paper's, and per run.

use std::collections::BTreeMap;

use super::paper;
use super::runs::{Iteration, Runs};
use super::stats::{mean, std_ddof0};
use super::table::{ColumnSpec, Entry, Table};
use super::tables::{Scope, completeness};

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
pub fn distribution(log: &[Iteration]) -> Distribution {
    let share = |selected: &dyn Fn(&Iteration) -> bool, weight: &dyn Fn(&Iteration) -> f64| {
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
    let iterations: Vec<Iteration> = log.iter().map(Iteration::from).collect();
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

/// The agent(s) with the largest step share of a run (every one of them, on a tie).
fn dominant(rates: &[f64]) -> Vec<usize> {
    let top = rates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (0..rates.len()).filter(|&i| rates[i] == top).collect()
}

/// The runs of each C2HRL configuration of `scope` on each of its tasks, in the paper's task
/// order, then configuration order, then seed order.
fn logs<'a>(
    runs: &'a Runs,
    scope: &'a Scope,
) -> impl Iterator<Item = (&'a str, &'a str, u64, &'a [Iteration])> + 'a {
    scope.tasks.iter().flat_map(move |task| {
        scope.methods.iter().flat_map(move |variant| {
            runs.selections
                .iter()
                .filter(move |(key, _)| key.is(task, variant))
                .map(move |(key, log)| (*task, *variant, key.seed, log.as_slice()))
        })
    })
}

fn caption_scope(runs: &Runs, scope: &Scope) -> String {
    format!("{}.{}", scope.describe(), completeness(runs, |k| scope.expects(k), scope.cells()))
}

/// Table 3 as distributions: per task and agent, how many of C2HRL's runs the agent dominated
/// (ran the largest share of environment steps) and its mean ± std step share, ours beside
/// the paper's five seeds. Seed labels mean nothing across implementations, so no run of
/// ours is set against a run of the paper's.
#[must_use]
pub fn table3(runs: &Runs, scope: &Scope) -> Table {
    let caption = format!(
        "Table 3: C2HRL's resource distribution rate, each agent's share of a run's environment steps, ours beside \
         the paper's 5 runs. {}",
        caption_scope(runs, scope)
    );
    let notes = format!(
        "How to read it. The share counts every step, the forced phase included, as the paper's rate does. Per task: \
         the runs each agent dominated (largest share; a tie counts for each) and its mean ± std (ddof {}) share, over \
         our n runs and the paper's 5. Per-run shares, also of iterations and of UCB choices, are in table3-runs.",
        scope.std_ddof,
    );
    // A configuration column only where the experiment runs several C2HRL configurations.
    let several = scope.methods.len() > 1;
    let mut columns = vec![ColumnSpec::new("task", &["task"])];
    if several {
        columns.push(ColumnSpec::new("configuration", &["variant"]));
    }
    columns.extend([
        ColumnSpec::new("agent", &["agent"]),
        ColumnSpec::new("runs dominated", &["dominated", "n"]),
        ColumnSpec::new("paper", &["paper_dominated", "paper_n"]),
        ColumnSpec::new("step share", &["share_mean", "share_std"]),
        ColumnSpec::new("paper", &["paper_share_mean", "paper_share_std"]),
    ]);
    let mut rows = Vec::new();
    for (task, variant) in scope.tasks.iter().flat_map(|t| scope.methods.iter().map(move |v| (t, v))) {
        let ours: Vec<Vec<f64>> = logs(runs, scope)
            .filter(|(t, v, _, _)| t == task && v == variant)
            .map(|(_, _, _, log)| {
                let d = distribution(log);
                POOL.iter().map(|a| d.steps.get(*a).copied().unwrap_or(0.0)).collect()
            })
            .collect();
        let theirs: Vec<Vec<f64>> = (0..paper::RUNS as u64)
            .filter_map(|seed| {
                POOL.iter().map(|a| paper::table3(task, a, seed)).collect::<Option<Vec<f64>>>()
            })
            .collect();
        if ours.is_empty() {
            continue;
        }
        let count = |shares: &[Vec<f64>], agent: usize| {
            shares.iter().filter(|r| dominant(r).contains(&agent)).count()
        };
        let column =
            |shares: &[Vec<f64>], agent: usize| shares.iter().map(|r| r[agent]).collect::<Vec<f64>>();
        for (i, agent) in POOL.iter().enumerate() {
            let of = |n: usize, total: usize| Entry {
                display: format!("{n} of {total}"),
                raw: vec![n.to_string(), total.to_string()],
                bold: false,
            };
            let share = |shares: &[Vec<f64>]| {
                let values = column(shares, i);
                let pair = (!values.is_empty())
                    .then(|| scope.shown((mean(&values), std_ddof0(&values)), values.len()));
                Entry::decimals_mean_std(pair, 2)
            };
            let mut row = vec![Entry::text(*task)];
            if several {
                row.push(Entry::name(variant));
            }
            row.extend([
                Entry::text(agent.to_uppercase()),
                of(count(&ours, i), ours.len()),
                if theirs.is_empty() { Entry::missing(2) } else { of(count(&theirs, i), theirs.len()) },
                share(&ours),
                if theirs.is_empty() { Entry::missing(2) } else { share(&theirs) },
            ]);
            rows.push(row);
        }
    }
    Table { caption, notes, columns, rows }
}

/// Table 3's detail: every C2HRL run's shares of environment steps (Table 3's rate), of
/// iterations and of UCB choices after the forced phase, per agent in separate columns.
#[must_use]
pub fn table3_runs(runs: &Runs, scope: &Scope) -> Table {
    let caption = format!(
        "C2HRL's resource distribution per run: each agent's share of steps, iterations and UCB choices. {}",
        caption_scope(runs, scope)
    );
    let notes = "How to read it. Each agent's share of the run's environment steps (Table 3's rate), of its \
                 iterations, and of the UCB choices after the forced phase (– when the budget ended inside it)."
        .to_owned();
    let several = scope.methods.len() > 1;
    let mut columns = vec![ColumnSpec::new("task", &["task"])];
    if several {
        columns.push(ColumnSpec::new("configuration", &["variant"]));
    }
    columns.push(ColumnSpec::new("seed", &["seed"]));
    for (what, field) in [("steps", "steps"), ("iterations", "iterations"), ("UCB choices", "ucb")] {
        for agent in POOL {
            columns.push(ColumnSpec::new(
                &format!("{what} {}", agent.to_uppercase()),
                &[&format!("{field}_{agent}")],
            ));
        }
    }
    let mut rows = Vec::new();
    for (task, variant, seed, log) in logs(runs, scope) {
        let d = distribution(log);
        let mut row = vec![Entry::text(task)];
        if several {
            row.push(Entry::name(variant));
        }
        row.push(Entry::text(seed.to_string()));
        for shares in [&d.steps, &d.iterations, &d.ucb_choices] {
            for agent in POOL {
                let value =
                    if shares.is_empty() { None } else { Some(shares.get(agent).copied().unwrap_or(0.0)) };
                row.push(Entry::number(value, 2));
            }
        }
        rows.push(row);
    }
    Table { caption, notes, columns, rows }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn it(agent: &str, forced: bool, steps: u64) -> Iteration {
        Iteration { agent_name: agent.into(), forced, steps, total_steps: 0, fitness: 0.0 }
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
