//! The report's tables and figures from a small fixed set of runs: rendered text against
//! committed snapshots (tests/snapshots/, rewrite with `UPDATE_SNAPSHOTS=1` and review the
//! diff), figures decoded back to their size (`KEEP_FIGURES=DIR` keeps them to look at).

use std::path::Path;

use algorithms::evaluation::EvalPoint;
use harness::experiment::NormaliseTo;
use harness::output::report::aggregate_tables::{aggregate_table, improvement_table, scores_csv};
use harness::output::report::figures::aggregates::{Bands, Improvements, IntervalEstimates};
use harness::output::report::figures::curves::{Panel, TaskCurves, grid};
use harness::output::report::figures::selection::Timeline;
use harness::output::report::figures::{self, Figure};
use harness::output::report::normalise::{Anchors, Normaliser};
use harness::output::report::runs::{Iteration, RunKey, Runs};
use harness::output::report::table3::{table3, table3_runs};
use harness::output::report::tables::{Scope, comparison_table, table1};
use harness::output::report::{aggregate, paper};

/// Two tasks × two methods × three seeds of made-up but fixed curves, one seed of one cell
/// missing, and a C2HRL selection log per seed.
fn fixture() -> Runs {
    let mut runs = Runs::default();
    for (task, scale) in [("hopper", 1.0), ("walker2d", 1.5)] {
        for (method, gain) in [("c2hrl", 3.0), ("td3", 2.0)] {
            for seed in 0..3u64 {
                if task == "walker2d" && method == "td3" && seed == 2 {
                    runs.incomplete.push((RunKey::new(task, method, seed), "failed".into()));
                    continue;
                }
                let curve = (0..=4)
                    .map(|k| {
                        let r = scale * gain * (100.0 * k as f64 + 10.0 * seed as f64)
                            - if k == 4 { 5.0 } else { 0.0 };
                        EvalPoint {
                            env_steps: k * 1_000,
                            mean_return: r,
                            episode_returns: vec![r - 1.0, r + 1.0],
                            episode_lengths: vec![1000, 1000],
                        }
                    })
                    .collect();
                runs.curves.insert(RunKey::new(task, method, seed), curve);
            }
            if method == "c2hrl" {
                for seed in 0..3u64 {
                    let agents = ["td3", "sac", "ea", "td3", "td3", if seed == 1 { "sac" } else { "td3" }];
                    let log = agents
                        .iter()
                        .enumerate()
                        .map(|(i, a)| Iteration {
                            agent_name: (*a).into(),
                            forced: i < 3,
                            steps: 500 + 100 * i as u64,
                            total_steps: (0..=i as u64).map(|j| 500 + 100 * j).sum(),
                            fitness: 100.0 * i as f64,
                        })
                        .collect();
                    runs.selections.insert(RunKey::new(task, method, seed), log);
                }
            }
        }
    }
    runs.cells = 12;
    runs
}

fn scope<'a>(tasks: &[&'a str], methods: &[&'a str], seeds: &[u64]) -> Scope<'a> {
    Scope {
        tasks: tasks.to_vec(),
        methods: methods.to_vec(),
        method_of: methods.iter().map(|m| (*m, *m)).collect(),
        seeds: seeds.to_vec(),
        profile: "fixture",
        total_steps: 4_000,
        freq_steps: 1_000,
        eval_episodes: 2,
        at_papers_budget: false,
        std_ddof: 0,
    }
}

/// A fidelity table of five made-up TD3 runs on Hopper at 100k steps against the TD3 paper's
/// seeds: the widest table of the reports.
fn fidelity_fixture_table() -> harness::output::report::table::Table {
    use algorithms::agents::{Td3Config, Td3Preset};
    use harness::output::report::fidelity::{Learner, fidelity_rows, fidelity_table};
    let mut runs = Runs::default();
    for seed in 0..5_u64 {
        let curve = (0..=20)
            .map(|k| {
                let r = 40.0 * k as f64 + 15.0 * seed as f64;
                EvalPoint {
                    env_steps: k * 5_000,
                    mean_return: r,
                    episode_returns: vec![r],
                    episode_lengths: vec![1000],
                }
            })
            .collect();
        runs.curves.insert(RunKey::new("hopper", "td3-paper2018", seed), curve);
    }
    runs.cells = 5;
    let scope = Scope {
        total_steps: 100_000,
        freq_steps: 5_000,
        method_of: [("td3-paper2018", "td3")].into_iter().collect(),
        seeds: (0..5).collect(),
        ..scope(&["hopper"], &["td3-paper2018"], &[0])
    };
    let learner = |_: &str, task: &str| Some(Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, task)));
    let rows = fidelity_rows(&runs, &scope, &learner, &[3, 4]);
    let mut table = fidelity_table(&rows, &runs, &scope, &[3, 4]);
    assert!(table.csv().is_ok(), "every row has a field per column");
    // The real report's twelve rows (4 configurations × 3 tasks), which no page holds in one
    // float with its notes.
    let row = table.rows[0].clone();
    table.rows = vec![row; 12];
    table
}

/// Anchors for the fixture: random 0 on both tasks, references 1,000 and 1,500.
fn normaliser() -> Normaliser {
    let anchors = [("hopper", 1_000.0), ("walker2d", 1_500.0)]
        .into_iter()
        .map(|(t, r)| (t.to_owned(), Anchors { random: 0.0, reference: r, reference_method: "sac" }))
        .collect();
    Normaliser { to: NormaliseTo::BestBaseline, anchors }
}

fn check_snapshot(name: &str, text: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots").join(name);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; run with UPDATE_SNAPSHOTS=1 to create it", path.display()));
    assert_eq!(
        text, expected,
        "{name} changed; if on purpose, rerun with UPDATE_SNAPSHOTS=1 and review the diff"
    );
}

/// Compiles `tables` in a two-column article, the layout of AAMAS and NeurIPS submissions,
/// with `pdflatex` where it is installed (`scripts/setup.sh --latex`, `just test-latex`, which
/// sets `C2HRL_REQUIRE_LATEX` so that a missing pdflatex fails); elsewhere says that it is
/// skipped. The page is read back as text (`pdftotext`) and rendered to PNG (`pdftoppm`, kept
/// in `C2HRL_KEEP_FIGURES` when set, to be looked at): no glyph a text-mode `>` prints as
/// ("¿"), no caption whose own text starts with another "Table N" label, nothing overfull, and
/// every label resolves.
fn compiles_with_pdflatex(tables: &str) {
    let has = |tool: &str| std::process::Command::new(tool).arg("-v").output().is_ok();
    if !has("pdflatex") || !has("pdftotext") || !has("pdftoppm") {
        assert!(
            std::env::var_os("C2HRL_REQUIRE_LATEX").is_none(),
            "pdflatex, pdftotext or pdftoppm is missing: run scripts/setup.sh --latex"
        );
        eprintln!(
            "skipping the LaTeX compile check: pdflatex is not installed (just test-latex installs it)"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let labels: Vec<&str> =
        tables.lines().filter_map(|l| l.strip_prefix("\\label{")).map(|l| l.trim_end_matches('}')).collect();
    let references: Vec<String> = labels.iter().map(|l| format!("Table~\\ref{{{l}}}")).collect();
    let references = references.join(", ");
    let document = format!(
        "\\documentclass[twocolumn]{{article}}\n\\usepackage{{booktabs}}\n\\usepackage{{array}}\n\
         \\begin{{document}}\nAs {references} show.\n{tables}\\end{{document}}\n"
    );
    std::fs::write(dir.path().join("paper.tex"), document).unwrap();
    let run = |tool: &str, args: &[&str]| {
        std::process::Command::new(tool).args(args).current_dir(dir.path()).output().unwrap()
    };
    // Twice, so that \ref resolves.
    let latex = ["-interaction=nonstopmode", "-halt-on-error", "paper.tex"];
    let (_, second) = (run("pdflatex", &latex), run("pdflatex", &latex));
    let log = String::from_utf8_lossy(&second.stdout);
    assert!(second.status.success(), "pdflatex failed:\n{log}");
    let aux = std::fs::read_to_string(dir.path().join("paper.aux")).unwrap();
    for label in &labels {
        assert!(
            aux.contains(&format!("\\newlabel{{{label}}}")),
            "{label} is not a label of the paper:\n{aux}"
        );
    }
    // Rendered (and kept, to be looked at) before the checks, so that a failure can be seen.
    assert!(run("pdftoppm", &["-png", "-r", "100", "paper.pdf", "page"]).status.success());
    let page = dir.path().join("page-1.png");
    assert!(std::fs::metadata(&page).unwrap().len() > 1_000, "the first page rendered");
    keep_pages(dir.path());
    assert!(!log.contains("Overfull \\hbox"), "a table overflows its column or page:\n{log}");
    // What pdflatex writes only to its log: a glyph the font lacks, a float taller than the page.
    let full_log = std::fs::read_to_string(dir.path().join("paper.log")).unwrap();
    for problem in ["Missing character", "Float too large", "Overfull \\vbox"] {
        assert!(!full_log.contains(problem), "{problem} in the log:\n{full_log}");
    }
    assert!(
        !tables.contains("resizebox") && !tables.contains("\\tiny") && !tables.contains("\\scriptsize"),
        "no table shrunk below 8 pt"
    );
    assert!(run("pdftotext", &["paper.pdf", "paper.txt"]).status.success());
    let text = std::fs::read_to_string(dir.path().join("paper.txt")).unwrap();
    assert!(!text.contains('¿'), "a bare > printed as ¿:\n{text}");
    let doubled = text.lines().find(|l| {
        let rest = l.strip_prefix("Table ").and_then(|r| r.split_once(": ")).map(|(_, rest)| rest);
        rest.is_some_and(|r| r.starts_with("Table "))
    });
    assert!(doubled.is_none(), "a caption with two Table labels: {doubled:?}");
}

/// With `C2HRL_KEEP_FIGURES` set, copies the LaTeX source and its rendered pages there.
fn keep_pages(dir: &Path) {
    let Some(keep) = std::env::var_os("C2HRL_KEEP_FIGURES") else { return };
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let name = entry.file_name();
        if name.to_string_lossy().starts_with("page-") || name == "paper.tex" {
            std::fs::copy(entry.path(), Path::new(&keep).join(name)).unwrap();
        }
    }
}

#[test]
fn table2_renders_as_its_snapshot_and_says_what_is_missing() {
    let table = comparison_table(
        &fixture(),
        &scope(&["walker2d", "hopper"], &["c2hrl", "td3"], &[0, 1, 2]),
        "Table 2",
        paper::TABLE2,
    );
    let markdown = table.markdown();
    assert!(
        markdown.contains("INCOMPLETE: built from 11 of 12 cells; missing: walker2d td3 seed 2 (failed)."),
        "{markdown}"
    );
    check_snapshot("table2.md", &markdown);
    check_snapshot("table2.csv", &table.csv().unwrap());
    check_snapshot("table2.tex", &table.latex("tab:table2"));
    compiles_with_pdflatex(&table.latex("tab:table2"));
}

#[test]
fn table2_numbers_are_the_hand_computed_statistics() {
    let runs = fixture();
    let c = harness::output::report::tables::comparison(&runs, "hopper", "c2hrl", (4_000, 1_000)).unwrap();
    // Seed s: evaluations 3(100k + 10s) for k = 1..4, the last one 5 lower: the maximum is
    // max(3(300 + 10s), 3(400 + 10s) − 5) = 1195 + 30s, i.e. 1195, 1225, 1255.
    assert_eq!(c.max_average.0, 1225.0);
    assert!((c.max_average.1 - (1800.0_f64 / 3.0).sqrt()).abs() < 1e-9, "ddof 0 of ±30");
    assert_eq!(c.iqm.0, 1225.0, "nothing trimmed from three runs");
    assert!(c.iqm.1 >= 1195.0 && c.iqm.2 <= 1255.0 && c.iqm.1 < c.iqm.2);
    // Final return: the mean of the four trained evaluations (fewer than 10):
    // (3(1000 + 40s) − 5) / 4 = 748.75 + 30s, i.e. 778.75 on average over the seeds.
    assert_eq!(c.final_return.0, 778.75);
    // The mean curve peaks at step 4000 (mean 1225, the same ±30 spread as the maxima).
    assert_eq!(c.max_of_mean_curve.0, 1225.0);
    assert!((c.max_of_mean_curve.1 - (1800.0_f64 / 3.0).sqrt()).abs() < 1e-9);
}

/// `metrics.std_ddof = 1` (D-27's alternative): the printed std of three runs is the sample
/// std, √(3/2) times the population std (±30 spread: 24.49 → 30), and the caption says so.
#[test]
fn the_sample_std_is_printed_under_std_ddof_1() {
    let sample = Scope { std_ddof: 1, ..scope(&["hopper"], &["c2hrl"], &[0, 1, 2]) };
    let table = comparison_table(&fixture(), &sample, "Table 2", paper::TABLE2);
    assert!(table.notes.contains("mean ± std (ddof 1)"), "{}", table.notes);
    assert_eq!(table.rows[0][3].display, "1225 ± 30");
    let population =
        comparison_table(&fixture(), &scope(&["hopper"], &["c2hrl"], &[0, 1, 2]), "Table 2", paper::TABLE2);
    assert_eq!(population.rows[0][3].display, "1225 ± 24");
    assert!(sample.shown((1.0, 2.0), 1).1.is_nan(), "one run has no sample std");
}

#[test]
fn at_the_papers_budget_table2_tests_the_difference_and_bolds_only_a_separated_leader() {
    let runs = fixture();
    let mut paper_scope = scope(&["walker2d", "hopper"], &["c2hrl", "td3"], &[0, 1, 2]);
    paper_scope.at_papers_budget = true;
    let table = comparison_table(&runs, &paper_scope, "Table 2", paper::TABLE2);
    let headings: Vec<&str> = table.columns.iter().map(|c| c.heading.as_str()).collect();
    assert!(headings.contains(&"Δ vs paper") && headings.contains(&"p (Welch)"), "{headings:?}");
    assert!(!headings.contains(&"IQM [95% CI]"), "three runs: no per-cell IQM");
    // Hopper: C2HRL 1225 ± 24.5 against TD3 ~815 ± 16 over 3 runs each: Welch separates
    // them, so C2HRL is bold; the quick profile's table has no Δ column at all.
    let hopper_c2hrl =
        table.rows.iter().find(|r| r[0].display == "hopper" && r[1].raw[0] == "c2hrl").unwrap();
    assert!(hopper_c2hrl[3].bold, "{:?}", hopper_c2hrl[3]);
    let p: f64 = hopper_c2hrl[6].raw[0].parse().unwrap();
    assert!(p < 1e-3, "1225 ± 24 against the paper's 3741 ± 125 over 5: {p}");
    let quick =
        comparison_table(&runs, &scope(&["hopper"], &["c2hrl", "td3"], &[0, 1, 2]), "Table 2", paper::TABLE2);
    assert!(quick.columns.iter().all(|c| c.heading != "Δ vs paper"));
    assert!(quick.notes.contains("No Δ vs paper") && quick.notes.contains("No per-cell IQM"));
    // A single run per method cannot be tested: no bold.
    let mut single = runs.clone();
    single.curves.retain(|k, _| k.seed == 0);
    let one_seed =
        comparison_table(&single, &scope(&["hopper"], &["c2hrl", "td3"], &[0]), "Table 2", paper::TABLE2);
    assert!(one_seed.rows.iter().all(|r| !r[3].bold));
}

#[test]
fn aggregate_and_improvement_tables_are_the_hand_computed_values() {
    let runs = fixture();
    let s = scope(&["walker2d", "hopper"], &["c2hrl", "td3"], &[0, 1, 2]);
    let table = aggregate_table(&runs, &s, &normaliser(), "Table 2");
    check_snapshot("table2-aggregates.md", &table.markdown());
    // Normalised maxima of C2HRL: hopper (1195 + 30s)/1000, walker2d (1795 + 45s)/1500. Of the
    // six, sorted, ⌊6/4⌋ = 1 is cut from each end: 1795/1500, 1.225, 1840/1500 and 1.255 stay.
    let row = &table.rows[0];
    assert_eq!(
        (row[0].display.as_str(), row[1].display.as_str(), row[2].display.as_str()),
        ("max average return", "C2HRL", "6")
    );
    let iqm: f64 = row[3].raw[0].parse().unwrap();
    assert!((iqm - ((1_795.0 + 1_840.0) / 1_500.0 + 1.225 + 1.255) / 4.0).abs() < 1e-12, "{iqm}");
    let gap: f64 = row[6].raw[0].parse().unwrap();
    assert!(gap.abs() < 1e-12, "every run is above the reference: gap 0, got {gap}");
    let improvement = improvement_table(&runs, &s, &normaliser(), "Table 2");
    check_snapshot("table2-improvement.md", &improvement.markdown());
    let t3 = table3(&runs, &scope(&["walker2d", "hopper"], &["c2hrl"], &[0, 1, 2]));
    let t3_runs = table3_runs(&runs, &scope(&["walker2d", "hopper"], &["c2hrl"], &[0, 1, 2]));
    // Every new table's caption (α, ≥, −, τ, …) compiles, each float after the first.
    compiles_with_pdflatex(&format!(
        "{}{}{}{}{}{}",
        comparison_table(&runs, &s, "Table 2", paper::TABLE2).latex("tab:table2"),
        table.latex("tab:a"),
        improvement.latex("tab:b"),
        t3.latex("tab:c"),
        t3_runs.latex("tab:d"),
        fidelity_fixture_table().latex("tab:e"),
    ));
    // Table 4's title has words after its number; the float keeps only the words.
    let table4 = comparison_table(&runs, &s, "Table 4 (ablations)", paper::TABLE4).latex("tab:f");
    assert!(table4.contains("\\caption{Ablations: max average return"), "{table4}");
    compiles_with_pdflatex(&table4);
    let p: f64 = improvement.rows[0][3].raw[0].parse().unwrap();
    assert_eq!(p, 1.0, "every C2HRL run beats every TD3 run on both tasks");
    let csv = scores_csv(&runs, &s, &normaliser()).unwrap();
    assert_eq!(csv.lines().count(), 1 + 11, "a row per complete run");
    assert!(csv.contains("hopper,c2hrl,1,1225.0,"), "{csv}");
}

#[test]
fn table1_and_table3_render_as_their_snapshots() {
    let runs = fixture();
    let t1 = table1(&runs, &scope(&["walker2d"], &["td3", "c2hrl"], &[0]));
    check_snapshot("table1.md", &t1.markdown());
    let t3 = table3(&runs, &scope(&["walker2d", "hopper"], &["c2hrl"], &[0, 1, 2]));
    check_snapshot("table3.md", &t3.markdown());
    check_snapshot("table3.csv", &t3.csv().unwrap());
    // TD3 ran the largest share of every one of the three runs of each task.
    let td3 = t3.rows.iter().find(|r| r[0].display == "hopper" && r[1].display == "TD3").unwrap();
    assert_eq!(td3[2].display, "3 of 3");
    assert_eq!(td3[3].display, "3 of 5", "the paper's hopper seeds 0, 1 and 4");
    let runs_table = table3_runs(&runs, &scope(&["walker2d", "hopper"], &["c2hrl"], &[0, 1, 2]));
    check_snapshot("table3-runs.md", &runs_table.markdown());
}

/// Renders `figure` under `name` in `dir` and checks the PNG's size and the SVG's text.
fn check_figure(dir: &Path, name: &str, figure: &impl Figure, text: &str) {
    let [png, svg] = figures::render(&dir.join(name), figure).unwrap();
    let image = image::open(&png).unwrap();
    assert_eq!((image.width(), image.height()), figure.size(), "{name}");
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains(text), "{name}: no {text:?} in the SVG");
}

#[test]
fn figures_render_as_png_and_svg_at_column_and_text_width() {
    let dir = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("C2HRL_KEEP_FIGURES")
        .map_or_else(|| dir.path().to_owned(), std::path::PathBuf::from);
    let dir = &dir;
    std::fs::create_dir_all(dir).unwrap();
    let runs = fixture();
    let methods = ["c2hrl", "td3"];
    let curves = TaskCurves::of(&runs, "hopper", &methods, grid(4_000, 1_000), 4_500.0).unwrap();
    assert_eq!(curves.methods[0].runs.len(), 3);
    let band = &curves.methods[0].band;
    assert!(band.iter().all(|p| p.2 <= p.1 && p.1 <= p.3), "the interval brackets the mean: {band:?}");
    assert_eq!(figures::pixels(figures::COLUMN_INCHES), curves.size().0, "a column wide");
    check_figure(dir, "curves", &curves, "C2HRL (n=3)");
    // Three runs: the band is close to their envelope, and the axis does not call it a 95% CI.
    check_figure(dir, "curves", &curves, "return (mean, runs)");
    let walker = TaskCurves::of(&runs, "walker2d", &methods, grid(4_000, 1_000), 4_500.0).unwrap();
    check_figure(dir, "panel", &Panel { tasks: vec![curves.clone(), walker] }, "walker2d");
    assert!(
        TaskCurves::of(&runs, "ant", &["td3"], grid(4_000, 1_000), 4_000.0).is_none(),
        "no runs, no figure"
    );
    let timeline = Timeline::of(&runs, "hopper", &["c2hrl", "td3"], 4_000.0).unwrap();
    assert_eq!(timeline.rows.len(), 3);
    assert_eq!(timeline.last_step(), 4_500.0, "500 + 600 + … + 1000");
    check_figure(dir, "timeline", &timeline, "C2HRL seed 2");
    check_figure(dir, "timeline", &timeline, "forced phase pale, outlined; dashed: budget");
    // The forced phase is outlined: one black rectangle per forced iteration of each run.
    let svg = std::fs::read_to_string(dir.join("timeline.svg")).unwrap();
    let outlines =
        svg.lines().filter(|l| l.starts_with("<rect") && l.contains(r##"fill="none" stroke="#000000""##));
    assert_eq!(outlines.count(), 9, "3 runs x 3 forced");
    // The budget, dashed: short black segments at one x, the budget's.
    let dashes = svg
        .lines()
        .filter(|l| l.starts_with("<polyline") && l.contains(r##"stroke="#000000" stroke-width="2""##));
    assert!(dashes.count() >= 5, "a dashed line at the budget");
    let strata = vec![vec![0.2, 0.4, 0.5], vec![0.9, 1.1]];
    let mut rng = algorithms::seeding::stream(0, "figure");
    let estimates = IntervalEstimates {
        title: "fixture".into(),
        methods: vec![("c2hrl".into(), aggregate::aggregates(&strata, 500, &mut rng))],
        runs: vec![6],
    };
    check_figure(dir, "aggregates", &estimates, "optimality gap");
    check_figure(dir, "aggregates", &estimates, "C2HRL (n=6)");
    check_figure(dir, "aggregates", &estimates, "normalised score");
    let poi = aggregate::improvement_interval(&strata, &strata, 500, &mut rng);
    check_figure(
        dir,
        "improvement",
        &Improvements { title: "P".into(), pairs: vec![("c2hrl".into(), "td3".into(), poi)] },
        "C2HRL &gt; TD3",
    );
    check_figure(
        dir,
        "improvement",
        &Improvements { title: "P".into(), pairs: vec![("c2hrl".into(), "td3".into(), poi)] },
        "P(X &gt; Y), 95% CI",
    );
    // An interval of zero width (every resample the same) is a point, not a bar.
    let certain = aggregate::Interval { point: 1.0, low: 1.0, high: 1.0 };
    let point = Improvements { title: "P".into(), pairs: vec![("c2hrl".into(), "td3".into(), certain)] };
    check_figure(dir, "improvement-point", &point, "<circle");
    let taus = vec![0.0, 0.5, 1.0];
    let profile = Bands {
        title: "profile".into(),
        x_desc: "τ".into(),
        y_desc: "fraction".into(),
        steps: false,
        methods: vec![(
            "c2hrl".into(),
            aggregate::stratified_bootstrap(&strata, 500, &mut rng, |d| aggregate::fraction_above(d, &taus)),
        )],
        x: taus,
        runs: vec![6],
    };
    // The legend says how many runs each band is from.
    check_figure(dir, "profile", &profile, "C2HRL (n=6)");
}

#[test]
fn the_random_policys_return_is_measured_the_same_way_every_time() {
    use harness::output::report::normalise::{RANDOM_EPISODES, random_policy_return};
    use harness::world::tasks::TaskId;
    let first = random_policy_return(TaskId::Hopper).unwrap();
    assert_eq!(first.to_bits(), random_policy_return(TaskId::Hopper).unwrap().to_bits(), "a fixed stream");
    // Uniform random actions on Hopper fall within tens of steps, at about 1 (the healthy
    // reward) per step: a return of tens, never hundreds.
    assert!((5.0..100.0).contains(&first), "{first} over {RANDOM_EPISODES} episodes");
    let n = Normaliser::measure(NormaliseTo::BestBaseline, &["hopper"]).unwrap();
    assert_eq!(n.anchors["hopper"].random.to_bits(), first.to_bits());
    assert_eq!(n.score("hopper", first), Some(0.0));
    assert!(
        Normaliser::measure(NormaliseTo::BestBaseline, &["pendulum"])
            .unwrap_err()
            .to_string()
            .contains("pendulum")
    );
}

#[test]
fn a_sweep_s_sensitivity_figure_renders_every_task_and_setting() {
    use harness::output::report::aggregate::Interval;
    use harness::output::report::figures::sensitivity::{Sensitivity, Series};
    let dir = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("C2HRL_KEEP_FIGURES")
        .map_or_else(|| dir.path().to_owned(), std::path::PathBuf::from);
    std::fs::create_dir_all(&dir).unwrap();
    let line = |label: &str, shift: f64| Series {
        label: label.into(),
        points: (0..4)
            .map(|i| {
                let point = 1000.0 + 300.0 * f64::from(i) + shift;
                (i != 2 || shift == 0.0).then_some(Interval {
                    point,
                    low: point - 150.0,
                    high: point + 120.0,
                })
            })
            .collect(),
    };
    let figure = Sensitivity {
        key: "c2hrl.selection.mu".into(),
        values: ["0.001", "0.01", "0.1", "1"].map(String::from).to_vec(),
        tasks: vec![
            ("hopper".into(), vec![line("c=0.5", 0.0), line("c=0.9", 200.0)]),
            ("halfcheetah".into(), vec![line("c=0.5", 500.0), line("c=0.9", -100.0)]),
        ],
    };
    check_figure(&dir, "sensitivity", &figure, "Sensitivity to c2hrl.selection.mu");
    let svg = std::fs::read_to_string(dir.join("sensitivity.svg")).unwrap();
    assert!(
        svg.contains("halfcheetah") && svg.contains("c=0.9") && svg.contains("0.001"),
        "tasks, legend and values"
    );
}
