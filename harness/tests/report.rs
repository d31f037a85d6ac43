//! The report's tables and figures from a small fixed set of runs: rendered text against
//! committed snapshots (tests/snapshots/, rewrite with `UPDATE_SNAPSHOTS=1` and review the
//! diff), figures decoded back to their size (`KEEP_FIGURES=DIR` keeps them to look at).

use std::path::Path;

use algorithms::evaluation::EvalPoint;
use harness::output::report::runs::{Iteration, RunKey, Runs};
use harness::output::report::tables::{Scope, comparison_table, table1, table3};
use harness::output::report::{figures, paper};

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
        seeds: seeds.to_vec(),
        profile: "fixture",
        total_steps: 4_000,
        freq_steps: 1_000,
        eval_episodes: 2,
    }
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

/// Compiles `table` in a two-column article, the layout of AAMAS and NeurIPS submissions,
/// with `pdflatex` where it is installed (`scripts/setup.sh --latex`, `just test-latex`);
/// elsewhere says that it is skipped.
fn compiles_with_pdflatex(table: &str) {
    if std::process::Command::new("pdflatex").arg("--version").output().is_err() {
        eprintln!(
            "skipping the LaTeX compile check: pdflatex is not installed (just test-latex installs it)"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let document = format!(
        "\\documentclass[twocolumn]{{article}}\n\\usepackage{{booktabs}}\n\\usepackage{{graphicx}}\n\
         \\begin{{document}}\nAs Table~\\ref{{tab:table2}} shows.\n{table}\\end{{document}}\n"
    );
    std::fs::write(dir.path().join("paper.tex"), document).unwrap();
    let run = || {
        std::process::Command::new("pdflatex")
            .args(["-interaction=nonstopmode", "-halt-on-error", "paper.tex"])
            .current_dir(dir.path())
            .output()
            .unwrap()
    };
    // Twice, so that \ref resolves.
    let (_, second) = (run(), run());
    let log = String::from_utf8_lossy(&second.stdout);
    assert!(second.status.success(), "pdflatex failed:\n{log}");
    assert!(dir.path().join("paper.pdf").exists());
    let aux = std::fs::read_to_string(dir.path().join("paper.aux")).unwrap();
    assert!(aux.contains("\\newlabel{tab:table2}{{1}"), "the label is table 1 of the paper:\n{aux}");
    assert!(!log.contains("Overfull \\hbox"), "the table overflows its column:\n{log}");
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

#[test]
fn table1_and_table3_render_as_their_snapshots() {
    let runs = fixture();
    let t1 = table1(&runs, &scope(&["walker2d"], &["td3", "c2hrl"], &[0]));
    check_snapshot("table1.md", &t1.markdown());
    let t3 = table3(&runs, &scope(&["walker2d", "hopper"], &["c2hrl"], &[0, 1, 2]));
    check_snapshot("table3.md", &t3.markdown());
    check_snapshot("table3.csv", &t3.csv().unwrap());
}

#[test]
fn figures_are_pngs_of_the_stated_size() {
    let dir = tempfile::tempdir().unwrap();
    let dir =
        std::env::var_os("KEEP_FIGURES").map_or_else(|| dir.path().to_owned(), std::path::PathBuf::from);
    let dir = &dir;
    let runs = fixture();
    let curves = dir.join("curves.png");
    assert!(
        figures::training_curves(&curves, &runs, "hopper", &["c2hrl", "td3"], (4_000, 1_000), "fixture")
            .unwrap()
    );
    let image = image::open(&curves).unwrap();
    assert_eq!((image.width(), image.height()), figures::SIZE);
    let timeline = dir.join("timeline.png");
    assert!(figures::selection_timeline(&timeline, &runs, "hopper", 4_000).unwrap());
    let image = image::open(&timeline).unwrap();
    assert_eq!((image.width(), image.height()), (figures::SIZE.0, 160 + 48 * 3));
    assert!(
        !figures::training_curves(&curves, &runs, "ant", &["td3"], (4_000, 1_000), "x").unwrap(),
        "no runs, no figure"
    );
}
