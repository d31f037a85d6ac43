//! The fidelity table: each TD3 and SAC configuration of an experiment against published
//! per-seed curves cut at the experiment's budget (100k or 300k environment steps), with a
//! stated test and a verdict per configuration × task ([`references`] holds the references).

mod references;
mod tianshou;

use std::fmt::Write as _;

use references::anchor;
pub use references::{Learner, Reference};

use super::aggregate::Interval;
use super::runs::Runs;
use super::stats::{ALPHA, Summary, Welch, mean, std_ddof0, welch};
use super::table::{ColumnSpec, Entry, Table};
use super::tables::{Scope, best_mean_point, completeness, scores_on_grid};

/// The verdict of Welch's two-sided test at α on max ≤ budget (`—` where there is no test).
#[must_use]
pub fn verdict(test: Option<Welch>) -> &'static str {
    match test {
        None => "—",
        Some(w) if w.p >= ALPHA => "consistent",
        Some(w) if w.t < 0.0 => "below",
        Some(_) => "above",
    }
}

/// `mean ± std` of a sample; one run has no spread to show, and no runs no value.
fn sample_entry(sample: Option<Summary>) -> Entry {
    match sample {
        Some(s) if s.n == 1 => Entry {
            display: format!("{:.0} (one run)", s.mean),
            raw: vec![format!("{:?}", s.mean), String::new()],
            bold: false,
        },
        Some(s) if s.n > 1 => Entry::mean_std(Some((s.mean, s.std_ddof0))),
        _ => Entry::missing(2),
    }
}

/// The seeds' grid curves up to `budget` (step `freq`): the maximum over evaluations after
/// step 0 of their mean, with the std there; and the mean ± std of the evaluation at the budget.
fn our_statistics(runs: &Runs, task: &str, variant: &str, budget: usize, freq: usize) -> Option<Statistics> {
    let n = runs.of(task, variant).count();
    if n == 0 {
        return None;
    }
    let points = scores_on_grid(runs, task, variant, (budget, freq));
    let best = best_mean_point(&points)?;
    let last = points.last()?;
    let summary = |v: &[f64]| Summary { mean: mean(v), std_ddof0: std_ddof0(v), n };
    Some(Statistics { max: summary(best), at_budget: summary(last) })
}

/// A sample's two statistics: max ≤ budget and the evaluation at the budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Statistics {
    pub max: Summary,
    pub at_budget: Summary,
}

/// One configuration on one task against its reference: what the table and the figure show.
#[derive(Debug, Clone, PartialEq)]
pub struct FidelityRow {
    pub variant: String,
    pub learner: Learner,
    pub task: String,
    pub reference: Reference,
    /// `None` without a finished run.
    pub ours: Option<Statistics>,
    /// `None` where the reference has no number at this budget.
    pub theirs: Option<Statistics>,
    /// Welch's test of max ≤ budget, where both sides allow one.
    pub test: Option<Welch>,
}

impl FidelityRow {
    /// consistent, below, above, or `—` without a test.
    #[must_use]
    pub fn verdict(&self) -> &'static str {
        verdict(self.test)
    }

    /// Ours − theirs on max ≤ budget, with its 95% confidence interval.
    #[must_use]
    pub fn difference(&self) -> Option<Interval> {
        self.test.map(|w| {
            let (low, high) = w.interval(ALPHA);
            Interval { point: w.difference, low, high }
        })
    }
}

/// Every TD3 and SAC configuration of `scope` on each of its tasks, in the scope's order, with
/// the configuration `learner_of(variant, task)` says the variant's cells ran there.
#[must_use]
pub fn fidelity_rows(
    runs: &Runs,
    scope: &Scope,
    learner_of: &dyn Fn(&str, &str) -> Option<Learner>,
) -> Vec<FidelityRow> {
    let budget = scope.total_steps;
    let mut rows = Vec::new();
    for &variant in &scope.methods {
        for &task in &scope.tasks {
            let Some(learner) = learner_of(variant, task) else { continue };
            let reference = learner.reference();
            let ours = our_statistics(runs, task, variant, budget, scope.freq_steps);
            let theirs = anchor(reference, task, budget);
            let test = ours.zip(theirs).and_then(|(o, t)| welch(o.max, t.max));
            rows.push(FidelityRow {
                variant: variant.to_owned(),
                learner,
                task: task.to_owned(),
                reference,
                ours,
                theirs,
                test,
            });
        }
    }
    rows
}

/// A reference's own step after `budget` environment steps, as the caption prints it.
fn own_step_text(reference: Reference, budget: usize) -> String {
    reference.own_step(budget).map_or_else(|| "none".to_owned(), |step| step.to_string())
}

/// The reference's name, and its own step where its count differs from ours.
fn reference_label(reference: Reference, budget: usize) -> String {
    match reference.own_step(budget) {
        Some(step) if step != budget => format!("{}, its step {step}", reference.describe()),
        _ => reference.describe().to_owned(),
    }
}

/// The fidelity table of `scope`, with each row's learner from `learner_of`.
#[must_use]
pub fn fidelity_table(
    runs: &Runs,
    scope: &Scope,
    learner_of: &dyn Fn(&str, &str) -> Option<Learner>,
) -> Table {
    let budget = scope.total_steps;
    let mut caption = format!(
        "Fidelity at {budget} steps: each TD3 and SAC configuration against the published curves whose settings are closest \
         to its preset (10 seeds each). max ≤ {budget}: the largest mean over seeds of the evaluations up to {budget} steps \
         (step 0 excluded), ± the std over seeds at that evaluation, as the references define max average return; at {budget}: \
         the evaluation at the budget. Test: Welch's two-sided t-test on max ≤ {budget} from both sides' mean, std and n, \
         α = {ALPHA}, with the 95% confidence interval of the difference of the two means it implies; verdict consistent where \
         p ≥ α (the interval holds 0), else below or above. Settings vs reference: every configuration key whose value \
         differs from the reference's settings written in our keys (the TD3 paper's code is our td3 paper2018, Tianshou's TD3 \
         our td3 repo2023, Tianshou's SAC our sac spinup2020 with batch_size 256, update_after 10000 and update_every 1); for \
         SAC, when it updates in place of update_after and update_every, which sac spinup2018 does not read (it updates at \
         each episode's end). Steps are environment steps on both sides: Tianshou's count starts after its random \
         warm-up ({} steps for TD3, {} for SAC), so its curves are read at its own step {} (TD3) and {} (SAC), which \
         follow {budget} environment steps as ours do; the TD3 paper's code counts every step. {}.",
        Reference::TianshouTd3.uncounted_steps(),
        Reference::TianshouSac.uncounted_steps(),
        own_step_text(Reference::TianshouTd3, budget),
        own_step_text(Reference::TianshouSac, budget),
        scope.describe()
    );
    let rows = fidelity_rows(runs, scope, learner_of);
    if rows.iter().all(|row| row.theirs.is_none()) {
        let _ = write!(
            caption,
            " No reference has a number at {budget} steps on these tasks (the TD3 paper's at 100000 and 300000, \
             Tianshou's up to 300000 of its own steps), so there is no verdict."
        );
    }
    caption.push_str(&completeness(runs, |k| scope.expects(k), scope.cells()));
    let columns = vec![
        ColumnSpec::new("configuration", &["variant"]),
        ColumnSpec::new("preset", &["preset"]),
        ColumnSpec::new("task", &["task"]),
        ColumnSpec::new("n", &["n"]),
        ColumnSpec::new("ours max ≤", &["ours_max_mean", "ours_max_std"]),
        ColumnSpec::new("reference", &["reference"]),
        ColumnSpec::new("ref. max ≤", &["reference_max_mean", "reference_max_std"]),
        ColumnSpec::new("p (Welch)", &["p"]),
        ColumnSpec::new("ours − ref. [95% CI]", &["difference", "difference_low", "difference_high"]),
        ColumnSpec::new("verdict", &["verdict"]),
        ColumnSpec::new("ours at budget", &["ours_at_mean", "ours_at_std"]),
        ColumnSpec::new("ref. at budget", &["reference_at_mean", "reference_at_std"]),
        ColumnSpec::new("settings vs reference", &["settings"]),
    ];
    let rows = rows
        .into_iter()
        .map(|row| {
            let pair = |s: Option<Summary>| s.map(|s| (s.mean, s.std_ddof0));
            vec![
                Entry::text(&row.variant),
                Entry::text(row.learner.name()),
                Entry::text(&row.task),
                Entry::text(row.ours.map_or(0, |o| o.max.n).to_string()),
                sample_entry(row.ours.map(|o| o.max)),
                Entry::text(reference_label(row.reference, budget)),
                Entry::mean_std(pair(row.theirs.map(|t| t.max))),
                Entry::number(row.test.map(|w| w.p), 3),
                Entry::interval(row.difference().map(|i| (i.point, i.low, i.high))),
                Entry::text(row.verdict()),
                sample_entry(row.ours.map(|o| o.at_budget)),
                Entry::mean_std(pair(row.theirs.map(|t| t.at_budget))),
                Entry::text(row.learner.settings_against_reference(&row.task)),
            ]
        })
        .collect();
    Table { caption, columns, rows }
}

#[cfg(test)]
mod tests {
    use algorithms::agents::{Td3Config, Td3Preset};

    use super::*;

    fn summary(mean: f64, std_ddof0: f64, n: usize) -> Summary {
        Summary { mean, std_ddof0, n }
    }

    #[test]
    fn the_verdict_follows_welch_s_test_on_both_samples() {
        let reference = summary(827.0, 621.0, 10);
        assert_eq!(verdict(welch(summary(900.0, 500.0, 5), reference)), "consistent");
        assert_eq!(verdict(welch(summary(100.0, 20.0, 5), reference)), "below");
        assert_eq!(verdict(welch(summary(3000.0, 100.0, 5), reference)), "above");
        assert_eq!(verdict(welch(summary(3000.0, 100.0, 1), reference)), "—", "one run is no sample");
    }

    /// Five Hopper runs whose curves rise linearly to `top` at 100k steps (seed k adds 10·k).
    fn runs(variant: &str, top: f64) -> Runs {
        use algorithms::evaluation::EvalPoint;
        let mut runs = Runs::default();
        for seed in 0..5_u64 {
            let curve = (0..=20)
                .map(|i| {
                    let value = top * f64::from(i) / 20.0 + 10.0 * seed as f64;
                    EvalPoint {
                        env_steps: i as usize * 5_000,
                        mean_return: value,
                        episode_returns: vec![value],
                        episode_lengths: vec![1000],
                    }
                })
                .collect();
            runs.curves.insert(super::super::runs::RunKey::new("hopper", variant, seed), curve);
        }
        runs.cells = 5;
        runs
    }

    fn scope(variant: &str, total_steps: usize) -> Scope<'_> {
        Scope {
            tasks: vec!["hopper"],
            methods: vec![variant],
            method_of: [(variant, "td3")].into_iter().collect(),
            seeds: (0..5).collect(),
            profile: "paper",
            total_steps,
            freq_steps: 5_000,
            eval_episodes: 10,
            paper_profile: true,
            std_ddof: 0,
        }
    }

    #[test]
    fn a_row_holds_our_statistic_the_preset_s_reference_and_the_verdict() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let table = fidelity_table(&runs("td3-paper2018", 100.0), &scope("td3-paper2018", 100_000), &learner);
        let row: Vec<&str> = table.rows[0].iter().map(|e| e.display.as_str()).collect();
        // Our max ≤ 100k is the last evaluation: mean 100 + 20, std over seeds √200.
        assert_eq!(row[..5], ["td3-paper2018", "td3 paper2018", "hopper", "5", "120 ± 14"]);
        assert_eq!((row[5], row[6], row[9]), ("TD3 paper curves (gym v1)", "827 ± 621", "below"));
        // Welch's interval of 120 − 827 excludes 0, as "below" says.
        let difference = &table.rows[0][8].raw;
        let (low, high) = (difference[1].parse::<f64>().unwrap(), difference[2].parse::<f64>().unwrap());
        assert!(low < -707.0 && -707.0 < high && high < 0.0, "{difference:?}");
        let consistent =
            fidelity_table(&runs("td3-paper2018", 800.0), &scope("td3-paper2018", 100_000), &learner);
        assert_eq!(consistent.rows[0][9].display, "consistent");
        let elsewhere =
            fidelity_table(&runs("td3-paper2018", 800.0), &scope("td3-paper2018", 50_000), &learner);
        assert_eq!(elsewhere.rows[0][9].display, "—");
        assert!(
            elsewhere.caption.contains("No reference has a number at 50000 steps"),
            "{}",
            elsewhere.caption
        );
        // Tianshou's curves are read at the same environment steps as ours: after our 100,000,
        // its TD3 has counted 75,000 (its 25,000 random steps are not in its count).
        let repo = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Repo2019, task)));
        let tianshou = fidelity_table(&runs("td3-paper2018", 800.0), &scope("td3-paper2018", 100_000), &repo);
        let cells: Vec<&str> = tianshou.rows[0].iter().map(|e| e.display.as_str()).collect();
        assert_eq!((cells[5], cells[6]), ("Tianshou TD3 (gym v3), its step 75000", "461 ± 233"));
        assert!(
            tianshou.caption.contains("its own step 75000 (TD3) and 90000 (SAC)"),
            "{}",
            tianshou.caption
        );
        // A configuration with one run so far, and a task with none: no spread, no value.
        let mut one = runs("td3-paper2018", 800.0);
        one.curves.retain(|key, _| key.seed == 0);
        let mut two_tasks = scope("td3-paper2018", 100_000);
        two_tasks.tasks.push("walker2d");
        let partial = fidelity_table(&one, &two_tasks, &learner);
        let cells =
            |row: usize| -> Vec<String> { partial.rows[row].iter().map(|e| e.display.clone()).collect() };
        assert_eq!(
            (cells(0)[3].as_str(), cells(0)[4].as_str(), cells(0)[9].as_str()),
            ("1", "800 (one run)", "—")
        );
        assert_eq!((cells(1)[3].as_str(), cells(1)[4].as_str(), cells(1)[10].as_str()), ("0", "–", "–"));
        let none = fidelity_table(&runs("cerl", 800.0), &scope("cerl", 100_000), &|_, _| None);
        assert!(none.rows.is_empty(), "only TD3 and SAC configurations have references");
    }

    #[test]
    fn the_report_draws_the_rows_with_a_test_and_says_how_to_read_them() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let mut two_tasks = scope("td3-paper2018", 100_000);
        two_tasks.tasks.push("walker2d");
        let rows = fidelity_rows(&runs("td3-paper2018", 100.0), &two_tasks, &learner);
        assert_eq!(rows.len(), 2);
        assert!(rows[0].difference().is_some() && rows[1].difference().is_none(), "no walker2d runs");
        let dir = std::env::temp_dir().join(format!("c2hrl-fidelity-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut readme = String::new();
        let files = super::super::report_figures::fidelity(&rows, 100_000, &dir, &mut readme).unwrap();
        assert_eq!(files.len(), 2, "PNG and SVG");
        assert!(
            readme.contains("## Ours against the references") && readme.contains("fidelity-differences.png")
        );
        let svg = std::fs::read_to_string(dir.join("fidelity-differences.svg")).unwrap();
        assert!(svg.contains("hopper · td3-paper2018") && !svg.contains("walker2d"), "only rows with a test");
        let mut none = String::new();
        assert!(
            super::super::report_figures::fidelity(&rows[1..], 100_000, &dir, &mut none).unwrap().is_empty()
        );
        assert!(none.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
