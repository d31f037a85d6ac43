//! The fidelity table: each TD3 and SAC configuration of an experiment against published
//! per-seed curves cut at the experiment's budget (100k or 300k environment steps), by the
//! protocol `experiments/fidelity.toml`'s header fixed in advance ([`protocol`]): per-seed
//! statistics computed identically on both sides, an equivalence test against a declared
//! margin with Holm's correction across the rows, and one of three verdicts.

use std::fmt::Write as _;

mod protocol;
mod reference_runs;
mod references;

pub use protocol::{Curve, Equivalence, MARGIN_SHARE, PerSeed, Verdict, on_grid as curve_on_grid};
pub use references::{Learner, Reference};

use super::aggregate::Interval;
use super::runs::Runs;
use super::stats::{ALPHA, Summary, Welch, welch};
use super::table::{ColumnSpec, Entry, Table};
use super::tables::{Scope, completeness};

/// A sample's old statistics: max ≤ budget and the evaluation at the budget.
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
    /// The reference's per-seed curves on the row's task, in environment steps (drawn on the
    /// task's figure).
    pub reference_curves: Vec<Curve>,
    /// Both sides' per-seed statistics (empty without runs or a reference there).
    pub ours: PerSeed,
    pub theirs: PerSeed,
    /// The primary test, Holm-adjusted across the table; `None` where a side has < 2 seeds.
    pub equivalence: Option<Equivalence>,
    /// The same test on the confirmatory seeds alone (`report.confirmatory_seeds`), its own
    /// Holm family; `None` without them.
    pub confirmatory: Option<Equivalence>,
    /// Our confirmatory seeds with a primary statistic.
    pub confirmatory_n: usize,
    /// Welch's test of the area under the curve (secondary, unadjusted).
    pub auc_test: Option<Welch>,
    /// The old statistic (secondary): max of the mean curve ≤ budget, and Welch's test of it.
    pub ours_old: Option<Statistics>,
    pub theirs_old: Option<Statistics>,
    pub old_test: Option<Welch>,
}

impl FidelityRow {
    /// The protocol's verdict, or `—` without a test.
    #[must_use]
    pub fn verdict(&self) -> String {
        self.equivalence.map_or_else(|| "—".to_owned(), |e| e.verdict().to_string())
    }

    /// Ours − theirs on the primary statistic, with its two-sided `1 − alpha` interval.
    #[must_use]
    pub fn difference(&self, alpha: f64) -> Option<Interval> {
        self.equivalence.map(|e| {
            let (low, high) = e.test.interval(alpha);
            Interval { point: e.test.difference, low, high }
        })
    }

    /// The reference's mean of the primary statistic.
    #[must_use]
    pub fn reference_mean(&self) -> Option<f64> {
        (!self.theirs.final_window.is_empty()).then(|| Summary::of(&self.theirs.final_window).mean)
    }
}

/// Our seeds' curves of `variant` on `task` among `seeds` (all, if `None`), as (environment
/// steps, return) pairs.
fn our_curves(runs: &Runs, task: &str, variant: &str, seeds: Option<&[u64]>) -> Vec<Curve> {
    runs.of(task, variant)
        .filter(|(seed, _)| seeds.is_none_or(|s| s.contains(seed)))
        .map(|(_, c)| c.iter().map(|p| (p.env_steps, p.mean_return)).collect())
        .collect()
}

/// Every TD3 and SAC configuration of `scope` on each of its tasks, in the scope's order, with
/// the configuration `learner_of(variant, task)` says the variant's cells ran there, and the
/// primary tests Holm-adjusted across them; with `confirmatory` seeds, the same tests on
/// those alone, a family of their own.
#[must_use]
pub fn fidelity_rows(
    runs: &Runs,
    scope: &Scope,
    learner_of: &dyn Fn(&str, &str) -> Option<Learner>,
    confirmatory: &[u64],
) -> Vec<FidelityRow> {
    let (budget, freq) = (scope.total_steps, scope.freq_steps);
    let window = protocol::final_window(budget, freq);
    let mut rows = Vec::new();
    for &variant in &scope.methods {
        for &task in &scope.tasks {
            let Some(learner) = learner_of(variant, task) else { continue };
            let reference = learner.reference();
            let (ours, theirs) =
                (our_curves(runs, task, variant, None), reference_runs::curves(reference, task));
            let span = protocol::auc_span(&theirs, budget, freq);
            let (ours_seeds, theirs_seeds) =
                (PerSeed::of(&ours, &window, &span), PerSeed::of(&theirs, &window, &span));
            // The old statistic over the same steps on both sides: after the reference's warm-up.
            let after = reference.uncounted_steps();
            let (ours_old, theirs_old) = (
                protocol::max_of_mean_curve(&ours, after, budget),
                protocol::max_of_mean_curve(&theirs, after, budget),
            );
            let confirmed = (!confirmatory.is_empty()).then(|| {
                PerSeed::of(&our_curves(runs, task, variant, Some(confirmatory)), &window, &span).final_window
            });
            let confirmatory_n = confirmed.as_ref().map_or(0, Vec::len);
            rows.push(FidelityRow {
                confirmatory: confirmed.and_then(|c| Equivalence::test(&c, &theirs_seeds.final_window)),
                confirmatory_n,
                variant: variant.to_owned(),
                learner,
                task: task.to_owned(),
                reference,
                reference_curves: theirs,
                equivalence: Equivalence::test(&ours_seeds.final_window, &theirs_seeds.final_window),
                auc_test: welch(Summary::of(&ours_seeds.auc), Summary::of(&theirs_seeds.auc)),
                old_test: ours_old.zip(theirs_old).and_then(|(o, t)| welch(o.max, t.max)),
                ours: ours_seeds,
                theirs: theirs_seeds,
                ours_old,
                theirs_old,
            });
        }
    }
    let mut tests: Vec<Option<Equivalence>> = rows.iter().map(|r| r.equivalence).collect();
    protocol::adjust(&mut tests);
    let mut confirmatory_tests: Vec<Option<Equivalence>> = rows.iter().map(|r| r.confirmatory).collect();
    protocol::adjust(&mut confirmatory_tests);
    for ((row, test), confirmed) in rows.iter_mut().zip(tests).zip(confirmatory_tests) {
        row.equivalence = test;
        row.confirmatory = confirmed;
    }
    rows
}

/// The reference's name, and its own steps where its count differs from ours.
fn reference_label(reference: Reference, budget: usize) -> String {
    match reference.own_step(budget) {
        Some(step) if step != budget => format!("{}, its step {step}", reference.describe()),
        _ => reference.describe().to_owned(),
    }
}

/// `mean ± std` of a per-seed sample; one seed as its value, none as missing.
fn sample_entry(values: &[f64]) -> Entry {
    let s = Summary::of(values);
    match s.n {
        0 => Entry::missing(2),
        1 => Entry {
            display: format!("{:.0}", s.mean),
            raw: vec![format!("{:?}", s.mean), String::new()],
            bold: false,
        },
        _ => Entry::mean_std(Some((s.mean, s.std_ddof0))),
    }
}

/// The seeds on each side, `ours / reference`.
fn seeds_entry(row: &FidelityRow) -> Entry {
    let (ours, theirs) = (row.ours.final_window.len(), row.theirs.final_window.len());
    Entry {
        display: format!("{ours} / {theirs}"),
        raw: vec![ours.to_string(), theirs.to_string()],
        bold: false,
    }
}

/// The confirmatory verdict, with its seeds: `undecided (n 5)`, or `–` without a test.
fn confirmatory_entry(row: &FidelityRow) -> Entry {
    match row.confirmatory {
        Some(e) => Entry {
            display: format!("{} (n {})", e.verdict(), row.confirmatory_n),
            raw: vec![
                e.verdict().to_string(),
                row.confirmatory_n.to_string(),
                format!("{:?}", e.p_tost_holm),
                format!("{:?}", e.p_difference_holm),
            ],
            bold: false,
        },
        None => Entry::missing(4),
    }
}

/// The old statistic's `mean ± std`.
fn old_entry(statistics: Option<Statistics>) -> Entry {
    Entry::mean_std(statistics.filter(|s| s.max.n > 1).map(|s| (s.max.mean, s.max.std_ddof0)))
}

/// How the table is computed and read, for the report beside it: the protocol in words.
fn method_notes(budget: usize, freq: usize) -> String {
    let window = protocol::final_window(budget, freq);
    let steps: Vec<String> = window.iter().map(ToString::to_string).collect();
    format!(
        "How to read it. The protocol was fixed before the statistics were computed (`experiments/fidelity.toml`'s \
         header). Per seed, on both sides, at the same environment steps: the primary statistic is the mean of the \
         evaluations in the last {share:.0}% of the budget (steps {steps}); the secondary one is the area under the \
         curve, the trapezoid mean of the evaluations from step {freq} (or from the reference's first evaluation, where \
         its warm-up is longer) to {budget}. Tianshou's step count starts after its random warm-up ({td3} steps for TD3, \
         {sac} for SAC), so its curves are read at its own step minus those; the TD3 paper's code counts every step, as \
         ours does (the TD3 paper's code evaluated at the first episode end after each 5,000 steps, so its \
         evaluations come up to one episode later than their step says). Test: the two one-sided Welch tests of \
         equivalence (TOST) within ±{margin:.0}% of the reference's mean, the margin taken as the estimate it is (each \
         bound tests ours − (1 ± {share_margin})·reference), and the two-sided Welch test, each Holm-adjusted across the \
         table's rows. Verdict: *equivalent* where TOST rejects at {ALPHA} after Holm, else *different* where the \
         two-sided test rejects at {ALPHA} after Holm, else *undecided*: the seeds can rule out neither. The 90% and \
         95% intervals are unadjusted and descriptive: with several rows, a 90% interval inside the margin or a 95% \
         interval clear of 0 can still be *undecided*. \"detectable\" is the smallest difference the two-sided test \
         detects with power {power:.0}% at {ALPHA} unadjusted (pooled per-seed std), as the protocol declared it; \
         \"TOST reach\" is the smallest margin TOST could establish were the difference 0 (t(0.95) times its standard \
         error): where it exceeds the margin, *equivalent* was out of reach. The tests assume roughly normal per-seed \
         means, which bimodal tasks (some seeds stuck) strain at n = 10. The secondary columns are unadjusted: the area's \
         Welch p, and the old statistic, the maximum of the mean curve up to {budget} (over the same steps on both \
         sides: step 0 and the reference's warm-up excluded) ± the std over seeds there (TD3's max average return, which picks its step by looking at the curve). Settings vs reference: \
         every configuration key whose value differs from the reference's settings written in our keys (the TD3 \
         paper's code is our td3 paper2018, Tianshou's TD3 our td3 repo2023, Tianshou's SAC our sac spinup2020 with \
         batch_size 256, update_after 10000 and update_every 1).",
        share = 100.0 * protocol::FINAL_SHARE,
        steps = steps.join(", "),
        td3 = Reference::TianshouTd3.uncounted_steps(),
        sac = Reference::TianshouSac.uncounted_steps(),
        margin = 100.0 * protocol::MARGIN_SHARE,
        share_margin = protocol::MARGIN_SHARE,
        power = 100.0 * protocol::POWER,
    )
}

/// The table's columns; the confirmatory verdict's only with `confirmatory` seeds.
fn columns(confirmatory: &[u64]) -> Vec<ColumnSpec> {
    let mut columns = vec![
        ColumnSpec::new("configuration", &["variant"]),
        ColumnSpec::new("task", &["task"]),
        ColumnSpec::new("n", &["ours_n", "reference_n"]),
        ColumnSpec::new("ours, last 10%", &["ours_mean", "ours_std"]),
        ColumnSpec::new("ref., last 10%", &["reference_mean", "reference_std"]),
        ColumnSpec::new("ours − ref. [90% CI]", &["difference", "difference_low90", "difference_high90"]),
        ColumnSpec::new("95% CI", &["difference_low95", "difference_high95"]),
        ColumnSpec::new("margin ±", &["margin"]),
        ColumnSpec::new("detectable", &["detectable"]),
        ColumnSpec::new("TOST reach", &["tost_reach"]),
        ColumnSpec::new("p TOST (Holm)", &["p_tost_holm"]),
        ColumnSpec::new("p diff. (Holm)", &["p_difference_holm"]),
        ColumnSpec::new("verdict", &["verdict"]),
    ];
    if !confirmatory.is_empty() {
        let seeds: Vec<String> = confirmatory.iter().map(ToString::to_string).collect();
        columns.push(ColumnSpec::new(
            &format!("verdict, seeds {}", seeds.join(",")),
            &[
                "confirmatory_verdict",
                "confirmatory_n",
                "confirmatory_p_tost_holm",
                "confirmatory_p_difference_holm",
            ],
        ));
    }
    columns.extend([
        ColumnSpec::new("ours AUC", &["ours_auc_mean", "ours_auc_std"]),
        ColumnSpec::new("ref. AUC", &["reference_auc_mean", "reference_auc_std"]),
        ColumnSpec::new("p AUC", &["p_auc"]),
        ColumnSpec::new("ours max ≤", &["ours_max_mean", "ours_max_std"]),
        ColumnSpec::new("ref. max ≤", &["reference_max_mean", "reference_max_std"]),
        ColumnSpec::new("p max", &["p_max"]),
        ColumnSpec::new("reference", &["reference"]),
        ColumnSpec::new("settings vs reference", &["settings"]),
    ]);
    columns
}

/// One row's entries, in [`columns`]' order.
fn row_entries(row: &FidelityRow, budget: usize, confirmatory: bool) -> Vec<Entry> {
    let e = row.equivalence;
    let interval = |alpha| row.difference(alpha).map(|i| (i.point, i.low, i.high));
    let ci95 = interval(ALPHA).map_or_else(
        || Entry::missing(2),
        |(_, low, high)| Entry {
            display: format!("[{low:.0}, {high:.0}]"),
            raw: vec![format!("{low:?}"), format!("{high:?}")],
            bold: false,
        },
    );
    let mut entries = vec![
        Entry::name(&row.variant),
        Entry::text(&row.task),
        seeds_entry(row),
        sample_entry(&row.ours.final_window),
        sample_entry(&row.theirs.final_window),
        Entry::interval(interval(2.0 * ALPHA)),
        ci95,
        Entry::number(e.map(|e| e.margin), 0),
        Entry::number(e.map(|e| e.detectable), 0),
        Entry::number(e.map(|e| e.reach), 0),
        Entry::number(e.map(|e| e.p_tost_holm), 3),
        Entry::number(e.map(|e| e.p_difference_holm), 3),
        Entry::text(row.verdict()),
    ];
    if confirmatory {
        entries.push(confirmatory_entry(row));
    }
    entries.extend([
        sample_entry(&row.ours.auc),
        sample_entry(&row.theirs.auc),
        Entry::number(row.auc_test.map(|w| w.p), 3),
        old_entry(row.ours_old),
        old_entry(row.theirs_old),
        Entry::number(row.old_test.map(|w| w.p), 3),
        Entry::text(reference_label(row.reference, budget)),
        Entry::text(row.learner.settings_against_reference(&row.task)),
    ]);
    entries
}

/// The fidelity table of `scope` from its [`fidelity_rows`] (computed once per report, for this
/// table and the figures) and, with the `confirmatory` seeds those rows were computed with,
/// their verdict beside the all-seeds one.
#[must_use]
pub fn fidelity_table(rows: &[FidelityRow], runs: &Runs, scope: &Scope, confirmatory: &[u64]) -> Table {
    let budget = scope.total_steps;
    let mut caption = format!(
        "Fidelity at {budget} steps: each configuration's mean return over the last {:.0}% of the budget against its \
         published reference, per seed; equivalence within ±{:.0}% of the reference (TOST, Holm-adjusted).",
        100.0 * protocol::FINAL_SHARE,
        100.0 * protocol::MARGIN_SHARE,
    );
    if rows.iter().all(|row| row.theirs.final_window.is_empty()) {
        let _ = write!(
            caption,
            " No reference evaluated at {budget} steps on these tasks, so there is no verdict."
        );
    }
    caption.push_str(&completeness(runs, |k| scope.expects(k), scope.cells()));
    let columns = columns(confirmatory);
    let rows: Vec<Vec<Entry>> =
        rows.iter().map(|row| row_entries(row, budget, !confirmatory.is_empty())).collect();
    let mut notes = method_notes(budget, scope.freq_steps);
    if !confirmatory.is_empty() {
        let _ = write!(
            notes,
            " The confirmatory verdict applies the same tests to our seeds {} alone, against all the reference's, Holm-adjusted \
             across the rows as a family of its own: the protocol was written after the other seeds had been read, so only \
             these could not have shaped it.",
            confirmatory.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
        );
    }
    Table { caption, notes, columns, rows }
}

#[cfg(test)]
mod tests {
    use algorithms::agents::{Td3Config, Td3Preset};

    use super::super::figures::curves::{MethodCurves, TaskCurves, grid};
    use super::*;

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
            at_papers_budget: true,
            std_ddof: 0,
        }
    }

    /// The table of the rows `learner_of` gives, as a report makes it.
    fn table_of(
        runs: &Runs,
        scope: &Scope,
        learner_of: &dyn Fn(&str, &str) -> Option<Learner>,
        confirmatory: &[u64],
    ) -> Table {
        fidelity_table(&fidelity_rows(runs, scope, learner_of, confirmatory), runs, scope, confirmatory)
    }

    fn display(table: &Table, row: usize) -> Vec<&str> {
        table.rows[row].iter().map(|e| e.display.as_str()).collect()
    }

    #[test]
    fn a_row_holds_both_sides_per_seed_statistics_the_tests_and_the_verdict() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let table = table_of(&runs("td3-paper2018", 100.0), &scope("td3-paper2018", 100_000), &learner, &[]);
        let row = display(&table, 0);
        // Our last 10%: steps 90k, 95k, 100k of a line to 100, mean 95, + 10·seed: 115 ± 14.
        assert_eq!(row[..4], ["td3-paper2018", "hopper", "5 / 10", "115 ± 14"]);
        // The TD3 paper's Hopper seeds at 90k-100k, from its per-seed curves.
        let reference: f64 = table.rows[0][4].raw[0].parse().unwrap();
        assert!((600.0..800.0).contains(&reference), "{reference}");
        assert_eq!(row[12], "different", "115 against about 700 over 10 seeds");
        let margin: f64 = table.rows[0][7].raw[0].parse().unwrap();
        assert!((margin - 0.15 * reference).abs() < 1e-9);
        // A single row: Holm leaves its p as it is, and the 90% interval lies inside the 95%.
        let (low90, high90): (f64, f64) =
            (table.rows[0][5].raw[1].parse().unwrap(), table.rows[0][5].raw[2].parse().unwrap());
        let (low95, high95): (f64, f64) =
            (table.rows[0][6].raw[0].parse().unwrap(), table.rows[0][6].raw[1].parse().unwrap());
        assert!(low95 < low90 && high90 < high95 && high95 < 0.0);
        // The old statistic stays as a secondary column: our max of the mean curve is 120 ± 14.
        assert_eq!(row[16], "120 ± 14");
        assert!(table.notes.contains("steps 90000, 95000, 100000") && table.caption.len() < 300);
        // Tianshou's curves are read at the same environment steps as ours: after our 100,000,
        // its TD3 has counted 75,000 (its 25,000 random steps are not in its count).
        let repo = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Repo2019, task)));
        let tianshou = table_of(&runs("td3-paper2018", 300.0), &scope("td3-paper2018", 100_000), &repo, &[]);
        assert_eq!(display(&tianshou, 0)[19], "Tianshou TD3 (gym v3), its step 75000");
        let elsewhere =
            table_of(&runs("td3-paper2018", 800.0), &scope("td3-paper2018", 500_000), &learner, &[]);
        assert_eq!(display(&elsewhere, 0)[12], "—");
        assert!(
            elsewhere.caption.contains("No reference evaluated at 500000 steps"),
            "{}",
            elsewhere.caption
        );
        // A configuration with one run so far, and a task with none: no spread, no value.
        let mut one = runs("td3-paper2018", 800.0);
        one.curves.retain(|key, _| key.seed == 0);
        let mut two_tasks = scope("td3-paper2018", 100_000);
        two_tasks.tasks.push("walker2d");
        let partial = table_of(&one, &two_tasks, &learner, &[]);
        assert_eq!(
            (display(&partial, 0)[2], display(&partial, 0)[3], display(&partial, 0)[12]),
            ("1 / 10", "760", "—")
        );
        assert_eq!(
            (display(&partial, 1)[2], display(&partial, 1)[3], display(&partial, 1)[5]),
            ("0 / 10", "–", "–")
        );
        let none = table_of(&runs("cerl", 800.0), &scope("cerl", 100_000), &|_, _| None, &[]);
        assert!(none.rows.is_empty(), "only TD3 and SAC configurations have references");
    }

    #[test]
    fn confirmatory_seeds_get_their_own_verdict_beside_the_all_seeds_one() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let plain = table_of(&runs("td3-paper2018", 100.0), &scope("td3-paper2018", 100_000), &learner, &[]);
        assert!(
            plain.columns.iter().all(|c| !c.heading.starts_with("verdict, seeds")),
            "none declared, no column"
        );
        let confirmed =
            table_of(&runs("td3-paper2018", 100.0), &scope("td3-paper2018", 100_000), &learner, &[3, 4]);
        let k = confirmed.columns.iter().position(|c| c.heading == "verdict, seeds 3,4").unwrap();
        assert_eq!(
            confirmed.rows[0][k].display, "different (n 2)",
            "seeds 3 and 4 alone, against the reference's 10"
        );
        assert_eq!(confirmed.rows[0].len(), confirmed.columns.len());
        assert!(confirmed.notes.contains("our seeds 3, 4 alone"));
        let rows =
            fidelity_rows(&runs("td3-paper2018", 100.0), &scope("td3-paper2018", 100_000), &learner, &[3, 4]);
        let (all, two) = (rows[0].equivalence.unwrap(), rows[0].confirmatory.unwrap());
        // Seeds 3 and 4 average 95 + 35 over the window, the five 95 + 20: the same reference.
        assert!((two.test.difference - all.test.difference - 15.0).abs() < 1e-9, "{two:?} {all:?}");
    }

    #[test]
    fn holm_adjusts_the_primary_tests_across_the_rows() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let mut two_tasks = scope("td3-paper2018", 100_000);
        two_tasks.tasks.push("walker2d");
        let mut both = runs("td3-paper2018", 100.0);
        for (key, curve) in runs("td3-paper2018", 100.0).curves {
            both.curves.insert(super::super::runs::RunKey::new("walker2d", &key.variant, key.seed), curve);
        }
        let rows = fidelity_rows(&both, &two_tasks, &learner, &[]);
        let tests: Vec<Equivalence> = rows.iter().map(|r| r.equivalence.unwrap()).collect();
        let raw: Vec<f64> = tests.iter().map(|t| t.test.p).collect();
        let expected = super::super::inference::holm(&raw);
        assert_eq!(tests.iter().map(|t| t.p_difference_holm).collect::<Vec<_>>(), expected);
        assert!(tests.iter().all(|t| t.p_tost_holm >= t.p_tost));
    }

    #[test]
    fn the_report_draws_the_rows_with_a_test_and_says_how_to_read_them() {
        let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
        let mut two_tasks = scope("td3-paper2018", 100_000);
        two_tasks.tasks.push("walker2d");
        let rows = fidelity_rows(&runs("td3-paper2018", 100.0), &two_tasks, &learner, &[]);
        assert_eq!(rows.len(), 2);
        assert!(rows[0].difference(0.05).is_some() && rows[1].difference(0.05).is_none(), "no walker2d runs");
        // C2HRL_KEEP_FIGURES=<folder> keeps the figures, to look at.
        let kept = std::env::var_os("C2HRL_KEEP_FIGURES");
        let dir = kept.as_ref().map_or_else(
            || std::env::temp_dir().join(format!("c2hrl-fidelity-report-{}", std::process::id())),
            std::path::PathBuf::from,
        );
        std::fs::create_dir_all(&dir).unwrap();
        let mut readme = String::new();
        let files = super::super::report_figures::fidelity(&rows, 100_000, &dir, &mut readme).unwrap();
        assert_eq!(files.len(), 2, "PNG and SVG");
        assert!(
            readme.contains("## Ours against the references") && readme.contains("fidelity-differences.png")
        );
        let svg = std::fs::read_to_string(dir.join("fidelity-differences.svg")).unwrap();
        assert!(svg.contains("hopper · td3-paper2018") && !svg.contains("walker2d"), "only rows with a test");
        assert!(svg.contains("n 5 vs 10 · different"), "each row's seeds and verdict beside it");
        let mut none = String::new();
        assert!(
            super::super::report_figures::fidelity(&rows[1..], 100_000, &dir, &mut none).unwrap().is_empty()
        );
        assert!(none.is_empty());
        // Our curves with the reference's seeds, dashed, on the figure of their task.
        let grid = grid(100_000, 5_000);
        let mut curves = TaskCurves::of(
            &runs("td3-paper2018", 100.0),
            "hopper",
            &["td3-paper2018"],
            grid.clone(),
            100_000.0,
        )
        .unwrap();
        let seeds: Vec<Vec<Option<f64>>> = reference_runs::curves(Reference::Td3Paper, "hopper")
            .iter()
            .map(|c| protocol::on_grid(c, &grid))
            .collect();
        let reference = MethodCurves::of(Reference::Td3Paper.short(), seeds, &grid, "hopper").unwrap();
        curves.methods.push(MethodCurves { reference: true, ..reference });
        let [_, svg] = super::super::figures::render(&dir.join("fidelity-curves-hopper"), &curves).unwrap();
        let svg = std::fs::read_to_string(svg).unwrap();
        assert!(svg.contains("TD3 paper (n=10)"), "the reference in the legend");
        if kept.is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
