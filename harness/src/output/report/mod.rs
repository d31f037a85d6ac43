//! `c2hrl report`: Tables 1–4 beside the paper's numbers, training curves and C2HRL's
//! selection timelines, rendered from an experiment's gathered results into a folder:
//! `README.md` (what was run, how complete it is, every table, every figure), and each table
//! as `tableN.md`, `tableN.csv` and `tableN.tex`, each figure as PNG.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::experiment::{Experiment, MethodConfig, TableId};
use crate::files::write_atomically;
use crate::output::error::OutputError;
use crate::output::gather::gather_with;
use crate::run::video::VideoError;

pub mod aggregate;
pub mod aggregate_tables;
pub mod claims;
pub mod fidelity;
pub mod figures;
pub mod inference;
pub mod normalise;
pub mod paper;
pub mod report_figures;
pub mod runs;
pub mod stats;
pub mod style;
pub mod table;
pub mod table3;
pub mod tables;

use normalise::Normaliser;
use runs::Runs;
use table::Table;
use tables::Scope;

/// What a report holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    pub dir: PathBuf,
    pub tables: Vec<TableId>,
    pub figures: Vec<PathBuf>,
    pub complete_cells: usize,
    pub cells: usize,
}

/// The methods, tasks and seeds of the experiment that a table covers, in the paper's order.
fn scope(experiment: &Experiment, id: TableId) -> Scope<'_> {
    let (tasks, methods): (&[&str], &[&str]) = match id {
        TableId::Table1 => (&["swimmer", "humanoid", "walker2d"], &["td3", "sac", "ea"]),
        TableId::Table2 => (
            &["humanoid", "ant", "walker2d", "hopper", "halfcheetah", "swimmer"],
            &["c2hrl", "cerl", "sac", "td3"],
        ),
        TableId::Table3 => (&["humanoid", "ant", "walker2d", "hopper", "halfcheetah", "swimmer"], &["c2hrl"]),
        TableId::Table4 => (&["walker2d", "hopper"], &["c2hrl", "c2hrl-hm", "c2hrl-gc"]),
        TableId::Fidelity => {
            (&["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "swimmer"], &["td3", "sac"])
        }
        TableId::Claims => {
            (&["hopper", "walker2d"], &["c2hrl", "c2hrl-hm", "c2hrl-gc", "td3", "sac", "cerl"])
        }
    };
    let run_tasks = experiment.tasks();
    let has_task = |t: &&str| run_tasks.iter().any(|r| r.name() == *t);
    // Each method's variants in the file's order, methods in the paper's order; a variant's
    // paper number is its method's.
    let mut rows = Vec::new();
    for method in methods {
        for v in experiment.variants.iter().filter(|v| v.method.to_string() == *method) {
            rows.push((v.name.as_str(), *method));
        }
    }
    let mut seeds = experiment.seeds();
    seeds.sort_unstable();
    if id == TableId::Table1 {
        seeds.retain(|&s| s == 0);
    }
    Scope {
        tasks: tasks.iter().copied().filter(has_task).collect(),
        methods: rows.iter().map(|(v, _)| *v).collect(),
        method_of: rows.into_iter().collect(),
        seeds,
        profile: &experiment.profile,
        total_steps: experiment.total_steps,
        freq_steps: experiment.eval.freq_steps,
        eval_episodes: experiment.eval.episodes,
        at_papers_budget: at_papers_budget(experiment),
        std_ddof: experiment.std_ddof,
    }
}

/// Whether the experiment's runs are the paper's (profile `paper`, unscaled, 1M steps), so
/// that a gap to the paper's published numbers tests the reproduction. A paper-profile run
/// stopped earlier (the claims experiment's 300k) has every setting but not the budget.
fn at_papers_budget(experiment: &Experiment) -> bool {
    experiment.profile == crate::experiment::PAPER_PROFILE
        && experiment.scale >= 1.0
        && experiment.total_steps == paper::BUDGET_STEPS
}

/// Why a run's tables leave out `Δ vs paper`, when they do: a reduced profile, or the
/// paper's settings stopped before the paper's budget.
fn budget_note(experiment: &Experiment) -> Option<String> {
    if experiment.scale < 1.0 {
        Some(format!(
            "**A reduced run.** Profile `{}` gives every method {}× the paper's budget (every step-based \
             parameter scaled alike), so its returns are far below the paper's at 1M steps, and the tables \
             leave out `Δ vs paper`: only the `paper` profile tests a reproduction.",
            experiment.profile, experiment.scale
        ))
    } else if at_papers_budget(experiment) {
        None
    } else {
        Some(format!(
            "**A shorter budget.** Every setting is the paper's, but the runs stop at {} environment steps \
             where the paper's ran to {}, so the tables leave out `Δ vs paper`: the gap to a number \
             published at another budget is not a test.",
            experiment.total_steps,
            paper::BUDGET_STEPS
        ))
    }
}

/// `report.confirmatory_seeds` among the seeds this profile runs (none under a profile
/// that runs none of them, so that no column claims seeds that did not run).
fn confirmatory_seeds(experiment: &Experiment) -> Vec<u64> {
    let run = experiment.seeds();
    experiment.confirmatory_seeds.iter().copied().filter(|s| run.contains(s)).collect()
}

/// The fidelity table's rows (none without one) and each row's reference curves, once per
/// task and reference, to draw on that task's figure.
fn fidelity_parts(
    experiment: &Experiment,
    runs: &Runs,
) -> (Vec<fidelity::FidelityRow>, Vec<report_figures::ReferenceCurves>) {
    if !experiment.tables.contains(&TableId::Fidelity) {
        return (Vec::new(), Vec::new());
    }
    let scope = scope(experiment, TableId::Fidelity);
    let rows = fidelity::fidelity_rows(
        runs,
        &scope,
        &|variant, task| learner_of(experiment, variant, task),
        &confirmatory_seeds(experiment),
    );
    let mut references: Vec<report_figures::ReferenceCurves> = Vec::new();
    for row in &rows {
        let label = row.reference.short().to_owned();
        if !references.iter().any(|r| r.0 == row.task && r.1 == label) {
            references.push((row.task.clone(), label, row.reference_curves.clone()));
        }
    }
    (rows, references)
}

/// Table `id` of the experiment; the fidelity table from the report's `fidelity_rows`.
fn build(
    runs: &Runs,
    experiment: &Experiment,
    id: TableId,
    fidelity_rows: &[fidelity::FidelityRow],
) -> Result<Table, OutputError> {
    let scope = scope(experiment, id);
    if scope.tasks.is_empty() || scope.methods.is_empty() || scope.seeds.is_empty() {
        return Err(OutputError::EmptyTable { path: experiment.path.clone(), table: id.to_string() });
    }
    Ok(match id {
        TableId::Table1 => tables::table1(runs, &scope),
        TableId::Table2 => tables::comparison_table(runs, &scope, "Table 2", paper::TABLE2),
        TableId::Table3 => table3::table3(runs, &scope),
        TableId::Table4 => tables::comparison_table(runs, &scope, "Table 4 (ablations)", paper::TABLE4),
        TableId::Fidelity => {
            fidelity::fidelity_table(fidelity_rows, runs, &scope, &confirmatory_seeds(experiment))
        }
        TableId::Claims => return Err(OutputError::NotATable { table: id.to_string() }),
    })
}

/// The TD3 or SAC configuration a variant's cells run on `task`, as they resolved it (per task:
/// td3 paper2018's warm-up is 1,000 steps on Hopper and Walker2d, 10,000 elsewhere).
fn learner_of(experiment: &Experiment, variant: &str, task: &str) -> Option<fidelity::Learner> {
    let cell = experiment.cells.iter().find(|c| c.variant.as_str() == variant && c.task.name() == task)?;
    match &experiment.resolved(cell).config {
        MethodConfig::Td3(td3) => Some(fidelity::Learner::Td3(td3.clone())),
        MethodConfig::Sac(sac) => Some(fidelity::Learner::Sac(sac.clone())),
        _ => None,
    }
}

/// `2026-12-13 14:42 UTC` for a Unix time (the proleptic Gregorian calendar, from Howard
/// Hinnant's days-to-civil algorithm).
#[must_use]
pub fn utc(unix: u64) -> String {
    let days = (unix / 86_400) as i64 + 719_468;
    let era = days.div_euclid(146_097);
    let doe = days - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let seconds = unix % 86_400;
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02} UTC", seconds / 3_600, (seconds % 3_600) / 60)
}

/// `3 h 05 min`, `12 min`, `40 s`.
#[must_use]
pub fn human_duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min", s / 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

/// When the cells ran and how long they took, from the cells frame.
fn provenance(cells: &polars::prelude::DataFrame) -> String {
    let column = |name: &str| -> Vec<u64> {
        cells
            .column(name)
            .and_then(|c| Ok(c.u64()?.iter().flatten().filter(|&t| t > 0).collect()))
            .unwrap_or_default()
    };
    let (starts, ends) = (column("started_unix"), column("updated_unix"));
    let busy: f64 =
        cells.column("elapsed_seconds").and_then(|c| Ok(c.f64()?.iter().flatten().sum())).unwrap_or(0.0);
    match (starts.iter().min(), ends.iter().max()) {
        (Some(&first), Some(&last)) => format!(
            "Cells ran from {} to {} ({} of wall time; {} of cell time in all).",
            utc(first),
            utc(last),
            human_duration(last.saturating_sub(first) as f64),
            human_duration(busy)
        ),
        _ => "No cell has run yet.".into(),
    }
}

/// Which task definitions the numbers come from: Gymnasium v4 unless a cell's options say
/// otherwise (Gym v2 under mujoco-py ≥ 2.0, contact forces, the v3 impact cost).
fn task_versions(experiment: &Experiment) -> String {
    let mut other: Vec<String> = Vec::new();
    for cell in &experiment.cells {
        let env = experiment.resolved(cell).env;
        if env.is_default() {
            continue;
        }
        let mut options = Vec::new();
        if env.compat == crate::world::tasks::Compat::V2MujocoPy2 {
            options.push(
                "Gym v2 under mujoco-py ≥ 2.0 (contact forces observed as zeros, no contact or impact cost)",
            );
        }
        if env.use_contact_forces {
            options.push("with contact forces observed and their cost paid");
        }
        if env.impact_cost {
            options.push("with v2/v3's impact cost");
        }
        let line = format!("{} {}: {}", cell.task, cell.variant, options.join(", "));
        if !other.contains(&line) {
            other.push(line);
        }
    }
    if other.is_empty() {
        "Tasks: Gymnasium v4, as specified, in every cell.".to_owned()
    } else {
        format!("Tasks: Gymnasium v4, except {}.", other.join("; "))
    }
}

/// A table as `<stem>.md`, `<stem>.csv` and `<stem>.tex` (labelled `label`) in `dir`.
fn write_table(dir: &Path, stem: &str, table: &Table, label: &str) -> Result<(), OutputError> {
    let path = dir.join(stem);
    write(&path.with_extension("md"), &table.markdown())?;
    write(&path.with_extension("csv"), &table.csv()?)?;
    write(&path.with_extension("tex"), &table.latex(label))
}

fn write(path: &Path, text: &str) -> Result<(), OutputError> {
    write_atomically(path, text.as_bytes())
        .map_err(|source| OutputError::Write { path: path.to_owned(), source })
}

/// Every table of the report into `dir` and `readme`; returns the comparison tables (2 and
/// 4) and the normalisation their aggregates used.
fn tables_section(
    experiment: &Experiment,
    runs: &Runs,
    fidelity_rows: &[fidelity::FidelityRow],
    dir: &Path,
    readme: &mut String,
) -> Result<(Vec<TableId>, Option<Normaliser>), OutputError> {
    let comparisons: Vec<TableId> = experiment
        .tables
        .iter()
        .copied()
        .filter(|t| matches!(t, TableId::Table2 | TableId::Table4))
        .collect();
    let tasks: Vec<&str> = experiment.tasks().iter().map(|t| t.name()).collect();
    let normaliser = if comparisons.is_empty() {
        None
    } else {
        Some(Normaliser::measure(experiment.normalise_to, &tasks)?)
    };
    let label = |stem: &str| format!("tab:{}-{stem}", experiment.results_name);
    for &id in &experiment.tables {
        if id == TableId::Claims {
            claims_section(runs, experiment, dir, readme)?;
            continue;
        }
        let table = build(runs, experiment, id, fidelity_rows)?;
        let stem = id.to_string();
        write_table(dir, &stem, &table, &label(&stem))?;
        let _ = writeln!(readme, "## {}\n\n{}", id.title(), table.markdown());
        if id == TableId::Table3 {
            let stem = format!("{id}-runs");
            let detail = table3::table3_runs(runs, &scope(experiment, id));
            write_table(dir, &stem, &detail, &label(&stem))?;
            let _ = writeln!(readme, "### {} per run\n\n{}", id.title(), detail.markdown());
        }
        if let (Some(normaliser), true) = (&normaliser, comparisons.contains(&id)) {
            let (scope, title) = (scope(experiment, id), id.title());
            let aggregates = aggregate_tables::aggregate_table(runs, &scope, normaliser, &title);
            let stem = format!("{id}-aggregates");
            write_table(dir, &stem, &aggregates, &label(&stem))?;
            let _ = writeln!(readme, "### {title} over all tasks\n\n{}", aggregates.markdown());
            let improvement = aggregate_tables::improvement_table(runs, &scope, normaliser, &title);
            if !improvement.rows.is_empty() {
                let stem = format!("{id}-improvement");
                write_table(dir, &stem, &improvement, &label(&stem))?;
                let _ =
                    writeln!(readme, "### {title}: probability of improvement\n\n{}", improvement.markdown());
            }
            let scores = aggregate_tables::scores_csv(runs, &scope, normaliser)?;
            write(&dir.join(format!("{id}-scores.csv")), &scores)?;
            let _ = writeln!(
                readme,
                "Every run's scores, raw and normalised: [{id}-scores.csv]({id}-scores.csv).\n"
            );
        }
    }
    Ok((comparisons, normaliser))
}

/// The claims C1–C6 under both readings of C2HRL's curve, into `claims.md` and `readme`.
fn claims_section(
    runs: &Runs,
    experiment: &Experiment,
    dir: &Path,
    readme: &mut String,
) -> Result<(), OutputError> {
    let scope = scope(experiment, TableId::Claims);
    let grid = (experiment.total_steps, experiment.eval.freq_steps);
    let fair = claims::claims(runs, &scope.tasks, grid, claims::Reading::Fair);
    let paper_reading = claims::claims(runs, &scope.tasks, grid, claims::Reading::Paper);
    // The primary analysis's cells (CERL's run last and have a section of their own below).
    let primary_methods = scope.methods.iter().filter(|m| **m != "cerl").count();
    let missing = tables::completeness(
        runs,
        |k| scope.expects(k) && k.variant != "cerl",
        scope.tasks.len() * primary_methods * scope.seeds.len(),
    );
    let mut text = format!(
        "Each claim decided by the test `{}`'s header fixed before the results were opened; a claim counts as \
         supported only under the fair reading (every method's curve measured by one rule). The baselines of \
         C1–C3 are TD3 and SAC; CERL, also in the paper's Table 2, is the secondary analysis below.{missing}\n\n{}",
        experiment.path.display(),
        claims::markdown(&fair, &paper_reading)
    );
    let primary: Vec<&str> = scope.methods.iter().copied().filter(|m| *m != "cerl").collect();
    let _ = write!(
        text,
        "\n### Every run's statistics, fair reading\n\nPer seed, in seed order: `final` (the mean of the last 10 \
         evaluations), `at(x)` (the mean of the evaluations at x − {}, x − {} and x) and `auc` (the mean of the \
         evaluations at {}, {}, ..., {}).\n\n{}",
        2 * grid.1,
        grid.1,
        grid.1,
        2 * grid.1,
        grid.0,
        claims::per_seed_markdown(runs, &scope.tasks, grid, &primary)
    );
    if scope.methods.contains(&"cerl") {
        // CERL's cells run last and may be missing: the section says which, and how to price them.
        let cerl_missing = tables::completeness(
            runs,
            |k| scope.expects(k) && k.variant == "cerl",
            scope.tasks.len() * scope.seeds.len(),
        );
        let _ = write!(
            text,
            "\n### Secondary analysis: CERL\n\nC1–C3 against CERL, by the same rules, as the header fixed them before \
             any CERL cell ran; reported apart, never changing a verdict above.{cerl_missing}\n\n"
        );
        let cerl_fair = claims::cerl_secondary(runs, &scope.tasks, grid, claims::Reading::Fair);
        if cerl_fair.is_empty() {
            let _ = writeln!(
                text,
                "No CERL cell is complete yet. CERL's learners take four gradient updates per environment step, \
                 so its cells are most of this experiment's compute: `c2hrl estimate {} --out <results>` prices \
                 the work left on the machine at hand.",
                experiment.path.display()
            );
        } else {
            let cerl_paper = claims::cerl_secondary(runs, &scope.tasks, grid, claims::Reading::Paper);
            text.push_str(&claims::markdown(&cerl_fair, &cerl_paper));
        }
    }
    write(&dir.join("claims.md"), &text)?;
    let _ = writeln!(readme, "## {}\n\n{text}", TableId::Claims.title());
    Ok(())
}

/// Renders the report of `experiment` (results under `out`) into `dir`, from its complete
/// cells, and with `allow_stale` also from cells that ran with another configuration (every
/// caption then names them).
pub fn render(
    experiment: &Experiment,
    out: &Path,
    dir: &Path,
    allow_stale: bool,
) -> Result<ReportSummary, OutputError> {
    let gathered =
        gather_with(experiment, out, allow_stale).map_err(OutputError::frame("gathering the results"))?;
    let runs = Runs::from_gathered(&gathered).map_err(OutputError::frame("reading the gathered results"))?;
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateDir { path: dir.to_owned(), source })?;
    let complete = runs.cells - runs.incomplete.len() - runs.stale.len();
    let mut readme = format!("# {}: report\n\n", experiment.name);
    if !runs.stale.is_empty() {
        let stale: Vec<String> = runs.stale.iter().map(ToString::to_string).collect();
        let _ = writeln!(
            readme,
            "**Includes {} stale cells** (`--allow-stale`): they ran with another configuration than the \
             experiment's current one (`c2hrl status` shows the first difference): {}.\n",
            stale.len(),
            stale.join(", ")
        );
    }
    let _ = writeln!(
        readme,
        "Experiment `{}`, {}.\n\n**{complete} of {} cells complete.**{}\n",
        experiment.path.display(),
        experiment.scaling_summary(),
        runs.cells,
        if complete < runs.cells {
            " Tables built from incomplete cells say so in their captions; missing cells are listed there."
        } else {
            ""
        }
    );
    if let Some(note) = budget_note(experiment) {
        let _ = writeln!(readme, "{note}\n");
    }
    let _ = writeln!(readme, "{}\n", task_versions(experiment));
    let (path, profile) = (experiment.path.display(), &experiment.profile);
    let _ = writeln!(
        readme,
        "Made by `c2hrl run {path} --profile {profile}` and `c2hrl report {path} --profile {profile}`. {}\n",
        provenance(&gathered.cells)
    );
    let mut commits: Vec<String> = gathered
        .cells
        .column("git_commit")
        .and_then(|c| Ok(c.str()?.iter().flatten().map(str::to_owned).collect()))
        .unwrap_or_default();
    commits.sort();
    commits.dedup();
    if !commits.is_empty() {
        let _ = writeln!(
            readme,
            "Computed by c2hrl at commit(s) {}; rendered by the build of commit {}{}.\n",
            commits.join(", "),
            env!("C2HRL_GIT_COMMIT"),
            if env!("C2HRL_GIT_DIRTY") == "true" { " (with uncommitted changes)" } else { "" }
        );
    }
    let (fidelity_rows, references) = fidelity_parts(experiment, &runs);
    let (comparisons, normaliser) = tables_section(experiment, &runs, &fidelity_rows, dir, &mut readme)?;
    let mut figures = report_figures::per_task(experiment, &runs, &references, dir, &mut readme)?;
    figures.extend(report_figures::sensitivity(experiment, &runs, dir, &mut readme)?);
    if !fidelity_rows.is_empty() {
        figures.extend(report_figures::fidelity(&fidelity_rows, experiment.total_steps, dir, &mut readme)?);
    }
    if experiment.tables.contains(&TableId::Claims) {
        figures.extend(report_figures::claims(experiment, &runs, dir, &mut readme)?);
    }
    if let Some(normaliser) = &normaliser {
        for &id in &comparisons {
            let (scope, title) = (scope(experiment, id), id.title());
            figures.extend(report_figures::aggregates(
                &id.to_string(),
                &title,
                &runs,
                &scope,
                normaliser,
                &mut readme,
                dir,
            )?);
        }
    }
    if experiment.videos {
        videos(experiment, out, dir, &runs, &mut readme, &mut figures);
    }
    write(&dir.join("README.md"), &readme)?;
    Ok(ReportSummary {
        dir: dir.to_owned(),
        tables: experiment.tables.clone(),
        figures,
        complete_cells: complete,
        cells: runs.cells,
    })
}

/// The report's videos section: a GIF per task and method (or why there is none).
fn videos(
    experiment: &Experiment,
    out: &Path,
    dir: &Path,
    runs: &Runs,
    readme: &mut String,
    files: &mut Vec<PathBuf>,
) {
    let _ = writeln!(readme, "## Videos\n");
    for task in experiment.tasks() {
        for method in experiment.methods() {
            let (task, method) = (task.name(), method.to_string());
            match video(experiment, out, dir, runs, task, &method) {
                Some(Ok((seed, path))) => {
                    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    let _ = writeln!(
                        readme,
                        "{method} on {task}, seed {seed} (its best max average return), first evaluation \
                         episode:\n\n![{task} {method}]({name})\n"
                    );
                    files.push(path);
                }
                Some(Err(e)) => {
                    let _ = writeln!(readme, "{method} on {task}: no video ({e}).\n");
                }
                None => {}
            }
        }
    }
}

/// A 5-second GIF of `method` on `task`, from the saved policy of its seed with the best max
/// average return, into `dir`: its seed and file (`None` if it has no complete run).
fn video(
    experiment: &Experiment,
    out: &Path,
    dir: &Path,
    runs: &Runs,
    task: &str,
    method: &str,
) -> Option<Result<(u64, PathBuf), VideoError>> {
    let (seed, _) = runs
        .of(task, method)
        .filter_map(|(seed, curve)| Some((seed, stats::max_average_return(curve)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let cell = experiment
        .cells
        .iter()
        .find(|c| c.task.name() == task && c.method.to_string() == method && c.seed == seed)?;
    let policy = crate::run::results::cell_dir(out, &experiment.results_name, cell)
        .join(crate::run::results::policy_file::POLICY_FILE);
    let path = dir.join(format!("video-{task}-{method}.gif"));
    let request =
        crate::run::video::RenderRequest { seconds: 5.0, width: 320, height: 240, ..Default::default() };
    Some(crate::run::video::render(&policy, &path, &request).map(|_| (seed, path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped experiments whose point is a comparison at equal settings keep them equal
    /// (a preset's defaults may change; this says when the experiment must follow), and the
    /// fidelity run's own configurations say how theirs differ.
    #[test]
    fn the_shipped_fidelity_experiments_state_their_settings_against_the_references() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        // Each variant on each of its tasks, resolved as its cells run there.
        let settings = |file: &str| -> Vec<(String, String)> {
            let experiment = Experiment::load(&dir.join(file), "paper").unwrap();
            let mut settings = Vec::new();
            for variant in experiment.variant_names() {
                for task in experiment.tasks() {
                    let learner = learner_of(&experiment, variant.as_str(), task.name()).unwrap();
                    settings
                        .push((format!("{variant} {task}"), learner.settings_against_reference(task.name())));
                }
            }
            settings
        };
        for (cell, text) in settings("fidelity-matched.toml") {
            assert!(text.starts_with("same settings"), "{cell}: {text}");
        }
        let fidelity = settings("fidelity.toml");
        assert_eq!(fidelity.len(), 4 * 3, "four configurations on three tasks");
        // td3 paper2018 is the TD3 paper's code on every task, its per-task warm-up included.
        assert!(fidelity[..3].iter().all(|(_, text)| text.starts_with("same settings")), "{fidelity:?}");
        assert!(fidelity[3..].iter().all(|(_, text)| text.starts_with("differs: ")), "{fidelity:?}");
    }

    /// Only the paper's settings at the paper's budget are held against its numbers: the
    /// claims experiment (the paper profile stopped at 300k) and a scaled profile are not.
    #[test]
    fn only_runs_of_the_papers_budget_are_tested_against_its_numbers() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let budget = |file: &str, profile: &str| {
            at_papers_budget(&Experiment::load(&dir.join(file), profile).unwrap())
        };
        assert!(budget("table2.toml", "paper"));
        assert!(!budget("table2.toml", "quick"));
        assert!(!budget("claims.toml", "paper"), "300,000 steps are not the paper's 1,000,000");
    }

    #[test]
    fn unix_times_print_as_utc_dates() {
        assert_eq!(super::utc(0), "1970-01-01 00:00 UTC");
        assert_eq!(super::utc(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(super::utc(1_797_172_566), "2026-12-13 14:36 UTC");
    }
}
