//! Which figures a report draws, from what, and where the README shows them: training curves
//! per task and as a panel, selection timelines of every C2HRL variant, and for Tables 2 and 4
//! the aggregate figures over tasks. Every figure is a PNG and an SVG.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use algorithms::seeding::stream;

use super::aggregate::{self, Interval, RESAMPLES};
use super::aggregate_tables::{ScoreKind, improvement_pairs, normalised_strata};
use super::claims;
use super::fidelity::{Curve, curve_on_grid};
use super::fidelity::{FidelityRow, MARGIN_SHARE};
use super::figures::aggregates::{Bands, Improvements, IntervalEstimates};
use super::figures::curves::{MethodCurves, Panel, TaskCurves, grid};
use super::figures::difference::DifferenceCurve;
use super::figures::fidelity::{DifferenceRow, Differences};
use super::figures::selection::Timeline;
use super::figures::sensitivity::{Sensitivity, Series};
use super::figures::{Figure, render};
use super::normalise::Normaliser;
use super::runs::Runs;
use super::stats::{ALPHA, max_average_return, on_grid};
use super::tables::Scope;
use crate::experiment::variants::short;
use crate::experiment::{Experiment, VariantSpec};
use crate::output::error::OutputError;

/// Thresholds of a performance profile.
const PROFILE_POINTS: usize = 101;

/// Renders `figure` as `<dir>/<stem>.{png,svg}`, shows it in `readme` under `alt`.
fn add(
    dir: &Path,
    stem: &str,
    alt: &str,
    figure: &impl Figure,
    readme: &mut String,
    files: &mut Vec<PathBuf>,
) -> Result<(), OutputError> {
    files.extend(render(&dir.join(stem), figure)?);
    let _ = writeln!(readme, "![{alt}]({stem}.png) ([SVG]({stem}.svg))\n");
    Ok(())
}

/// A published reference's seeds on a task, drawn with our curves: (task, label, curves).
pub type ReferenceCurves = (String, String, Vec<Curve>);

/// The curves and timelines of every task, with `references`' curves on their task's figure.
pub fn per_task(
    experiment: &Experiment,
    runs: &Runs,
    references: &[ReferenceCurves],
    dir: &Path,
    readme: &mut String,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = Vec::new();
    let methods: Vec<String> = experiment.variant_names().iter().map(ToString::to_string).collect();
    let methods: Vec<&str> = methods.iter().map(String::as_str).collect();
    // Timelines for the configurations of C2HRL and its ablations, whatever their names.
    let c2hrl_family: Vec<&str> = experiment
        .variants
        .iter()
        .filter(|v| v.method.c2hrl_variant().is_some())
        .map(|v| v.name.as_str())
        .collect();
    let total = experiment.total_steps as f64;
    let mut curves = Vec::new();
    let mut timelines = Vec::new();
    for task in experiment.tasks() {
        let task = task.name();
        let timeline = Timeline::of(runs, task, &c2hrl_family, total);
        // Curves and timelines share the x-axis; an iteration may end past the budget (D-3).
        let x_end = timeline.as_ref().map_or(total, |t| t.last_step().max(total));
        let timeline = timeline.map(|t| Timeline { x_end, ..t });
        let grid = grid(experiment.total_steps, experiment.eval.freq_steps);
        if let Some(mut c) = TaskCurves::of(runs, task, &methods, grid.clone(), x_end) {
            for (_, label, seeds) in references.iter().filter(|r| r.0 == task) {
                let seeds_on_grid: Vec<Vec<Option<f64>>> =
                    seeds.iter().map(|seed| curve_on_grid(seed, &grid)).collect();
                c.methods.extend(
                    MethodCurves::of(label, seeds_on_grid, &grid, task)
                        .map(|m| MethodCurves { reference: true, ..m }),
                );
            }
            curves.push(c);
        }
        timelines.extend(timeline);
    }
    let _ = writeln!(
        readme,
        "## Training curves\n\nEvaluation return over environment steps: the mean over runs, a 95% bootstrap interval \
         of the mean shaded ({RESAMPLES} resamples of whole runs), and each run as a thin line when there are fewer \
         than 5 (with so few, the band is close to the runs' envelope, not a 95% interval to rely on).{}\n",
        if references.is_empty() {
            ""
        } else {
            " Dashed: the published references, the mean of their seeds with the same band, at the same environment \
             steps as ours (Tianshou's count starts after its random warm-up)."
        }
    );
    if curves.len() > 1 {
        add(dir, "curves-panel", "all tasks", &Panel { tasks: curves.clone() }, readme, &mut files)?;
    }
    for c in &curves {
        add(dir, &format!("curves-{}", c.task), &c.task, c, readme, &mut files)?;
    }
    if !timelines.is_empty() {
        let _ = writeln!(
            readme,
            "## C2HRL's selections\n\nThe agent each iteration of each C2HRL-variant run ran.\n"
        );
        for t in &timelines {
            add(dir, &format!("selection-{}", t.task), &t.task, t, readme, &mut files)?;
        }
    }
    Ok(files)
}

/// The fidelity table's primary differences as one figure (none if no row has a test yet).
pub fn fidelity(
    rows: &[FidelityRow],
    budget: usize,
    dir: &Path,
    readme: &mut String,
) -> Result<Vec<PathBuf>, OutputError> {
    let rows: Vec<DifferenceRow> = rows
        .iter()
        .filter_map(|row| {
            let reference_mean = row.reference_mean()?;
            let label = format!("{} · {}", row.task, row.variant);
            let note = format!(
                "n {} vs {} · {}",
                row.ours.final_window.len(),
                row.theirs.final_window.len(),
                row.verdict()
            );
            let intervals = (row.difference(2.0 * ALPHA)?, row.difference(ALPHA)?);
            DifferenceRow::new(label, row.variant.clone(), intervals, reference_mean, note)
        })
        .collect();
    if rows.is_empty() {
        return Ok(Vec::new());
    }
    let margin = 100.0 * MARGIN_SHARE;
    let _ = writeln!(
        readme,
        "## Ours against the references\n\nEach configuration's mean return over the last 10% of the budget minus its \
         reference's, in percent of the reference's mean (so that tasks share one axis): the 90% interval thick, the 95% \
         interval thin, the estimate a black tick, the ±{margin:.0}% equivalence margin shaded. The intervals are \
         unadjusted; the verdict beside each row is the table's, Holm-adjusted across the rows, so a 90% interval inside \
         the margin or a 95% interval clear of 0 may still read *undecided*.\n"
    );
    let figure = Differences {
        title: format!(
            "Ours − reference at {}, last 10% of the budget",
            super::figures::steps_label(budget as f64)
        ),
        x_desc: "ours − reference, % of the reference's mean (bar 90% CI, line 95% CI, tick estimate)"
            .to_owned(),
        margin_percent: margin,
        rows,
    };
    let mut files = Vec::new();
    add(dir, "fidelity-differences", "ours against the references", &figure, readme, &mut files)?;
    Ok(files)
}

/// A sensitivity figure per swept key of the experiment's `[sweep]` (none without one): per
/// task, the mean of the runs' max average returns at each value of the key, with a 95%
/// bootstrap interval over runs, one line per setting of the other swept keys.
pub fn sensitivity(
    experiment: &Experiment,
    runs: &Runs,
    dir: &Path,
    readme: &mut String,
) -> Result<Vec<PathBuf>, OutputError> {
    let points: Vec<&VariantSpec> = experiment.variants.iter().filter(|v| !v.swept.is_empty()).collect();
    let Some(first) = points.first() else { return Ok(Vec::new()) };
    let keys: Vec<String> = first.swept.iter().map(|(k, _)| k.clone()).collect();
    let mut files = Vec::new();
    let _ = writeln!(
        readme,
        "## Sensitivity\n\nEach swept key against the score: per task, the mean over runs of each run's max \
         average return, with a 95% bootstrap interval over runs ({RESAMPLES} resamples).\n"
    );
    for (k, key) in keys.iter().enumerate() {
        // Each configuration as (its value of `key`, its setting of the other keys).
        let labelled: Vec<(String, String, &VariantSpec)> =
            points.iter().map(|v| (short(&v.swept[k].1), setting_of_others(v, k), *v)).collect();
        let mut values: Vec<String> = Vec::new();
        let mut lines: Vec<String> = Vec::new();
        for (value, line, _) in &labelled {
            if !values.contains(value) {
                values.push(value.clone());
            }
            if !lines.contains(line) {
                lines.push(line.clone());
            }
        }
        let tasks = experiment
            .tasks()
            .iter()
            .map(|task| {
                let task = task.name();
                let series = lines
                    .iter()
                    .map(|line| Series {
                        label: line.clone(),
                        points: values
                            .iter()
                            .map(|value| {
                                let (_, _, v) = labelled.iter().find(|(x, l, _)| x == value && l == line)?;
                                mean_interval_of_maxima(runs, task, v.name.as_str())
                            })
                            .collect(),
                    })
                    .collect();
                (task.to_owned(), series)
            })
            .collect();
        let figure = Sensitivity { key: key.clone(), values, tasks };
        let stem = format!("sensitivity-{}", key.rsplit('.').next().unwrap_or(key));
        add(dir, &stem, &format!("sensitivity to {key}"), &figure, readme, &mut files)?;
    }
    Ok(files)
}

/// A sweep point's values of every swept key but the `k`-th, as `mu=0.1,c=0.5` (the method
/// when it sweeps one key only): the label of its line in `k`'s figure.
fn setting_of_others(v: &VariantSpec, k: usize) -> String {
    let others: Vec<String> = v
        .swept
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != k)
        .map(|(_, (key, value))| format!("{}={}", key.rsplit('.').next().unwrap_or(key), short(value)))
        .collect();
    if others.is_empty() { v.method.to_string() } else { others.join(",") }
}

/// The mean over `variant`'s runs on `task` of their max average returns, with its 95%
/// bootstrap interval, on a stream named after the cell; `None` without runs.
fn mean_interval_of_maxima(runs: &Runs, task: &str, variant: &str) -> Option<Interval> {
    let maxima: Vec<f64> = runs.of(task, variant).filter_map(|(_, c)| max_average_return(c)).collect();
    if maxima.is_empty() {
        return None;
    }
    let mut rng = stream(0, &format!("report/sensitivity/{task}/{variant}"));
    let interval =
        aggregate::stratified_bootstrap(&[maxima], RESAMPLES, &mut rng, |s| vec![super::stats::mean(&s[0])]);
    interval.first().copied()
}

/// The aggregate figures of a comparison table (Table 2 or 4) over `scope`'s tasks.
pub fn aggregates(
    stem: &str,
    title: &str,
    runs: &Runs,
    scope: &Scope,
    normaliser: &Normaliser,
    readme: &mut String,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = Vec::new();
    let _ = writeln!(
        readme,
        "### {title}: figures over all tasks\n\nNormalised scores (0 = uniform random policy, 1 = {} in the paper's \
         Table 2), 95% stratified-bootstrap intervals; n is each method's runs over all tasks. An interval drawn as a \
         dot has zero width: every resample gave the same value (with so few runs, or all of them past the reference), \
         which is no certainty.{}\n",
        normaliser.to.describe(),
        // The median over tasks of the per-task means is their mean when there are two.
        if scope.tasks.len() == 2 {
            " With two tasks the median is the mean of the two, so it adds nothing."
        } else {
            ""
        }
    );
    for kind in ScoreKind::ALL {
        score_figures((stem, title, kind), runs, scope, normaliser, (dir, readme, &mut files))?;
    }
    sample_efficiency(stem, runs, scope, normaliser, (dir, readme, &mut files))?;
    Ok(files)
}

/// The interval estimates, performance profile and probability of improvement of one score.
fn score_figures(
    (stem, title, kind): (&str, &str, ScoreKind),
    runs: &Runs,
    scope: &Scope,
    normaliser: &Normaliser,
    (dir, readme, files): (&Path, &mut String, &mut Vec<PathBuf>),
) -> Result<(), OutputError> {
    let strata: Vec<(String, Vec<Vec<f64>>)> = scope
        .methods
        .iter()
        .map(|m| ((*m).to_owned(), normalised_strata(runs, scope, normaliser, m, kind)))
        .filter(|(_, s)| s.iter().any(|t| !t.is_empty()))
        .collect();
    if strata.is_empty() {
        return Ok(());
    }
    // Each method's runs over all tasks, which every figure below states as its n.
    let run_counts: Vec<usize> = strata.iter().map(|(_, s)| s.iter().map(Vec::len).sum()).collect();
    let estimates = IntervalEstimates {
        title: format!("{title}, {} (normalised), 95% CIs", kind.name()),
        runs: run_counts.clone(),
        methods: strata
            .iter()
            .map(|(m, s)| {
                let mut rng = stream(0, &format!("report/aggregate/{m}/{}", kind.field()));
                (m.clone(), aggregate::aggregates(s, RESAMPLES, &mut rng))
            })
            .collect(),
    };
    add(dir, &format!("{stem}-aggregates-{}", kind.field()), "aggregates", &estimates, readme, files)?;
    let all = strata.iter().flat_map(|(_, s)| s.iter().flatten().copied());
    let (lo, hi) = all.fold((0.0_f64, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let taus: Vec<f64> =
        (0..PROFILE_POINTS).map(|k| lo + (hi * 1.05 - lo) * k as f64 / (PROFILE_POINTS - 1) as f64).collect();
    let profile = Bands {
        title: format!("Performance profile, {}", kind.name()),
        x_desc: "normalised score τ".into(),
        y_desc: "fraction of runs > τ".into(),
        steps: false,
        methods: strata
            .iter()
            .map(|(m, s)| {
                let mut rng = stream(0, &format!("report/profile/{m}/{}", kind.field()));
                (
                    m.clone(),
                    aggregate::stratified_bootstrap(s, RESAMPLES, &mut rng, |d| {
                        aggregate::fraction_above(d, &taus)
                    }),
                )
            })
            .collect(),
        x: taus.clone(),
        runs: run_counts.clone(),
    };
    add(dir, &format!("{stem}-profile-{}", kind.field()), "performance profile", &profile, readme, files)?;
    let pairs: Vec<(String, String, Interval)> = improvement_pairs(&scope.methods)
        .into_iter()
        .filter_map(|(x, y)| {
            let sx = &strata.iter().find(|(m, _)| m == x)?.1;
            let sy = &strata.iter().find(|(m, _)| m == y)?.1;
            let mut rng = stream(0, &format!("report/improvement/{x}/{y}/{}", kind.field()));
            Some((x.to_owned(), y.to_owned(), aggregate::improvement_interval(sx, sy, RESAMPLES, &mut rng)))
        })
        .collect();
    if !pairs.is_empty() {
        let (fewest, most) =
            (run_counts.iter().min().copied().unwrap_or(0), run_counts.iter().max().copied().unwrap_or(0));
        let n = if fewest == most { format!("n={most}") } else { format!("n={fewest}–{most}") };
        let figure = Improvements { title: format!("P(X > Y), {} ({n} runs a method)", kind.name()), pairs };
        add(
            dir,
            &format!("{stem}-improvement-{}", kind.field()),
            "probability of improvement",
            &figure,
            readme,
            files,
        )?;
    }
    Ok(())
}

/// The sample-efficiency curve: IQM of normalised evaluation scores over environment steps.
fn sample_efficiency(
    stem: &str,
    runs: &Runs,
    scope: &Scope,
    normaliser: &Normaliser,
    (dir, readme, files): (&Path, &mut String, &mut Vec<PathBuf>),
) -> Result<(), OutputError> {
    let steps = grid(scope.total_steps, scope.freq_steps);
    let methods: Vec<((String, Vec<Interval>), usize)> = scope
        .methods
        .iter()
        .filter_map(|m| {
            let curves: Vec<Vec<Vec<Option<f64>>>> = scope
                .tasks
                .iter()
                .map(|task| {
                    runs.of(task, m)
                        .map(|(_, c)| {
                            on_grid(c, &steps)
                                .into_iter()
                                .map(|v| v.and_then(|v| normaliser.score(task, v)))
                                .collect()
                        })
                        .collect()
                })
                .collect();
            if curves.iter().all(Vec::is_empty) {
                return None;
            }
            let mut rng = stream(0, &format!("report/sample-efficiency/{m}"));
            let n = curves.iter().map(Vec::len).sum::<usize>();
            Some((((*m).to_owned(), aggregate::iqm_curve(&curves, RESAMPLES, &mut rng)), n))
        })
        .collect();
    let (methods, runs): (Vec<(String, Vec<Interval>)>, Vec<usize>) = methods.into_iter().unzip();
    if !methods.is_empty() {
        let figure = Bands {
            title: "Sample efficiency".into(),
            x_desc: "environment steps".into(),
            y_desc: "IQM normalised score".into(),
            steps: true,
            x: steps.iter().map(|&s| s as f64).collect(),
            methods,
            runs,
        };
        add(dir, &format!("{stem}-sample-efficiency"), "sample efficiency", &figure, readme, files)?;
    }
    Ok(())
}

/// The claims' figures, per task up to the budget: the paper's Figure 3 (C2HRL against the
/// baselines), its Figure 4 (C2HRL against its ablations), and C2HRL − the paper's best
/// baseline on that task (C3's evidence for "better at the end", reported, not tested).
pub fn claims(
    experiment: &Experiment,
    runs: &Runs,
    dir: &Path,
    readme: &mut String,
) -> Result<Vec<PathBuf>, OutputError> {
    let names: Vec<String> = experiment.variant_names().iter().map(ToString::to_string).collect();
    let present = |wanted: &[&'static str]| -> Vec<&'static str> {
        wanted.iter().copied().filter(|w| names.iter().any(|n| n == w)).collect()
    };
    if !names.iter().any(|n| n == "c2hrl") {
        return Ok(Vec::new());
    }
    let figure3 = present(&["c2hrl", "td3", "sac", "cerl"]);
    let figure4 = present(&["c2hrl", "c2hrl-hm", "c2hrl-gc"]);
    let grid = grid(experiment.total_steps, experiment.eval.freq_steps);
    let x_end = experiment.total_steps as f64;
    let mut files = Vec::new();
    let _ = writeln!(
        readme,
        "## The claims' figures\n\nPer task, up to the budget and under the fair reading (every curve measured by one \
         rule): C2HRL against the baselines (the paper's Figure 3), C2HRL against its ablations (its Figure 4), and \
         C2HRL − the paper's best baseline on that task (Table 2: SAC on Hopper, TD3 on Walker2d) with Welch's \
         95% t-interval at each step (pointwise, the interval the claims table gives each comparison; a step \
         needs 2 runs of each): C3's evidence for \"better at the end\", reported and not tested. The curve's \
         points are single evaluations, not the claims' `final` or `at(x)` (means of several). The first two \
         figures shade a 95% percentile bootstrap interval of each mean curve (10000 resamples of whole runs), \
         which with 5 runs is narrower than a t-interval: read it as descriptive. Every interval is pointwise, \
         with no correction across steps, and neighbouring points are not independent (C2HRL's deployed \
         policy changes once an iteration, so two evaluations in a row often evaluate the same policy).\n"
    );
    for task in experiment.tasks() {
        let task = task.name();
        for (stem, methods, what) in
            [("figure3", &figure3, "against the baselines"), ("figure4", &figure4, "against its ablations")]
        {
            if let Some(c) = TaskCurves::of(runs, task, methods, grid.clone(), x_end) {
                add(
                    dir,
                    &format!("claims-{stem}-{task}"),
                    &format!("{task}: C2HRL {what}"),
                    &c,
                    readme,
                    &mut files,
                )?;
            }
        }
        let best = claims::PAPER_BEST_BASELINE.iter().find(|(t, _)| *t == task).map(|(_, b)| *b);
        if let Some(d) = best.and_then(|b| DifferenceCurve::of(runs, task, ("c2hrl", b), &grid, x_end)) {
            add(
                dir,
                &format!("claims-difference-{task}"),
                &format!("{task}: C2HRL − {}", d.subtrahend),
                &d,
                readme,
                &mut files,
            )?;
        }
    }
    Ok(files)
}
