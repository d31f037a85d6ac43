//! Regression checks on fixed-seed returns: an experiment's every evaluation return and
//! C2HRL selection, to the bit, against a committed golden file.
//!
//! The golden file is JSON Lines, one record per evaluation or C2HRL iteration, in cell order
//! then time order, so that a change shows up in a diff where it happens. Floats are written
//! as the shortest decimal that parses back to the same double, so the file is exact.
//!
//! **Updating it** (`just regression-update`) is deliberate: do it only when a change is
//! meant to move the numbers (a bug fix, a spec decision, a new default), and say in the
//! commit message which change moved them and why; a numbers change nobody explained is
//! exactly what this check exists to catch.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::experiment::resolve::RESULTS_VERSION;
use crate::experiment::{Cell, Experiment};
use crate::output::report::runs::Runs;
use crate::run::grid::{GridError, RunOptions, run_experiment};
use crate::world::platform::PlatformClass;

/// What a regression check found.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every record equals the golden file's, to the bit (this many records).
    Passed(usize),
    /// The first difference, naming its cell and step.
    Differs(String),
    /// The golden file was rewritten with this many records.
    Updated(usize),
    /// The golden file was made on another platform class, where the bits are not expected
    /// to match (nothing was compared).
    OtherPlatform { golden: PlatformClass, this: PlatformClass },
}

/// Why the check could not compare.
#[derive(Debug, thiserror::Error)]
pub enum RegressionError {
    #[error(transparent)]
    Grid(#[from] GridError),
    #[error("{} cells failed, nothing to compare: {}", .0.len(), .0.iter().map(|(c, r)| format!("{c}: {r}")).collect::<Vec<_>>().join("; "))]
    CellsFailed(Vec<(Cell, crate::run::grid::CellFailure)>),
    #[error("cannot read the results: {0}")]
    Results(#[from] polars::prelude::PolarsError),
    #[error("no temporary folder for the run: {0}")]
    TempDir(#[source] std::io::Error),
    #[error("cannot write the records as JSON: {0}")]
    Records(#[from] serde_json::Error),
    #[error("cannot read the golden file {} (create it with --update): {source}", path.display())]
    ReadGolden { path: PathBuf, source: std::io::Error },
    #[error("cannot write {}: {source}", path.display())]
    WriteGolden { path: PathBuf, source: std::io::Error },
    #[error("{}: {source}", path.display())]
    BadGolden { path: PathBuf, source: GoldenLineError },
    #[error(
        "the numbers moved, but RESULTS_VERSION is still {version} (the golden file's): a change meant to move \
         them bumps RESULTS_VERSION in harness/src/experiment/resolve.rs (its results are then stale, not mixed \
         with older ones) and says why in the commit; first difference: {difference}"
    )]
    MovedWithoutVersionBump { version: u32, difference: String },
    #[error(
        "the golden file is of platform class {golden}, this machine is class {this}: its numbers are not \
         expected to match here, so it is not rewritten in place; write this machine's golden file to another path"
    )]
    OtherPlatform { golden: Box<PlatformClass>, this: Box<PlatformClass> },
}

/// Runs `experiment` afresh on `jobs` workers into `out` (a temporary folder, removed after,
/// if `None`) and compares it with the golden file at `golden`; with `update`, rewrites the
/// golden file instead.
pub fn check(
    experiment: &Experiment,
    golden: &Path,
    jobs: usize,
    out: Option<&Path>,
    update: bool,
) -> Result<Outcome, RegressionError> {
    let scratch = tempfile::tempdir().map_err(RegressionError::TempDir)?;
    let options = RunOptions { jobs, out: out.unwrap_or(scratch.path()).to_owned(), force: false };
    let summary = run_experiment(experiment, &options)?;
    if !summary.failed.is_empty() {
        return Err(RegressionError::CellsFailed(summary.failed));
    }
    let gathered = crate::output::gather::gather(experiment, &options.out)?;
    let runs = Runs::from_gathered(&gathered)?;
    let now = records(&runs, &PlatformClass::this_machine());
    let path = golden.to_owned();
    let existing = match std::fs::read_to_string(golden) {
        Ok(text) => Some(parse_golden(&text)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(source) => return Err(RegressionError::ReadGolden { path, source }),
    };
    match (update, existing) {
        (true, existing) => {
            if let Some(Ok(existing)) = existing {
                check_version_bump(&existing, &now)?;
            }
            let text = golden_text(&now)?;
            std::fs::write(golden, text).map_err(|source| RegressionError::WriteGolden { path, source })?;
            Ok(Outcome::Updated(now.len()))
        }
        (false, None) => {
            Err(RegressionError::ReadGolden { path, source: std::io::ErrorKind::NotFound.into() })
        }
        (false, Some(Err(source))) => Err(RegressionError::BadGolden { path, source }),
        (false, Some(Ok(expected))) => Ok(compare_versioned(&expected, &now)),
    }
}

/// The golden file's version line, if it has one.
fn version_of(records: &[Record]) -> Option<u32> {
    match records.first() {
        Some(Record::Version { results_version, .. }) => Some(*results_version),
        _ => None,
    }
}

/// The platform class a header records, if it does (golden files before it did not).
fn platform_of(records: &[Record]) -> Option<&PlatformClass> {
    match records.first() {
        Some(Record::Version { platform, .. }) => platform.as_ref(),
        _ => None,
    }
}

/// The check: the golden file must be of this platform class and this [`RESULTS_VERSION`],
/// then equal to the bit.
fn compare_versioned(golden: &[Record], now: &[Record]) -> Outcome {
    if let (Some(golden), Some(this)) = (platform_of(golden), platform_of(now)) {
        if golden != this {
            return Outcome::OtherPlatform { golden: golden.clone(), this: this.clone() };
        }
    }
    match version_of(golden) {
        Some(v) if v == RESULTS_VERSION => match compare(golden, now) {
            Ok(()) => Outcome::Passed(now.len()),
            Err(difference) => Outcome::Differs(difference),
        },
        other => Outcome::Differs(format!(
            "the golden file holds results version {}, this build computes version {RESULTS_VERSION}: after a \
             change meant to move the numbers, rewrite it with `just regression-update`",
            other.map_or_else(|| "(none)".into(), |v| v.to_string())
        )),
    }
}

/// An update may rewrite the numbers only under a new [`RESULTS_VERSION`], and only on the
/// golden file's own platform class (another class's numbers differ without any change).
fn check_version_bump(existing: &[Record], now: &[Record]) -> Result<(), RegressionError> {
    if let (Some(golden), Some(this)) = (platform_of(existing), platform_of(now)) {
        if golden != this {
            let (golden, this) = (Box::new(golden.clone()), Box::new(this.clone()));
            return Err(RegressionError::OtherPlatform { golden, this });
        }
    }
    if version_of(existing) != Some(RESULTS_VERSION) {
        return Ok(());
    }
    compare(existing, now).map_err(|difference| RegressionError::MovedWithoutVersionBump {
        version: RESULTS_VERSION,
        difference,
    })
}

/// One line of the golden file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Record {
    /// The first line: the [`RESULTS_VERSION`] the numbers belong to, and the platform class
    /// they were computed on (not compared as a number: another class is its own outcome).
    Version {
        results_version: u32,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        platform: Option<PlatformClass>,
    },
    Evaluation {
        cell: String,
        env_steps: usize,
        mean_return: f64,
        episode_returns: Vec<f64>,
    },
    Iteration {
        cell: String,
        agent: String,
        forced: bool,
        steps: u64,
        total_steps: u64,
    },
}

impl Record {
    fn cell(&self) -> &str {
        match self {
            Self::Evaluation { cell, .. } | Self::Iteration { cell, .. } => cell,
            Self::Version { .. } => "(version)",
        }
    }

    fn describe(&self) -> String {
        match self {
            Self::Evaluation { env_steps, mean_return, episode_returns, .. } => {
                format!("evaluation at step {env_steps}: mean {mean_return:?}, episodes {episode_returns:?}")
            }
            Self::Version { results_version, .. } => format!("results version {results_version}"),
            Self::Iteration { agent, forced, steps, total_steps, .. } => format!(
                "iteration ending at step {total_steps}: {agent}{} for {steps} steps",
                if *forced { " (forced)" } else { "" }
            ),
        }
    }
}

/// The records of every complete run, in cell order then time order, under a header naming
/// `platform`.
#[must_use]
pub fn records(runs: &Runs, platform: &PlatformClass) -> Vec<Record> {
    let mut all =
        vec![Record::Version { results_version: RESULTS_VERSION, platform: Some(platform.clone()) }];
    for (key, curve) in &runs.curves {
        let cell = format!("{}/{}/seed{}", key.task, key.variant, key.seed);
        all.extend(curve.iter().map(|p| Record::Evaluation {
            cell: cell.clone(),
            env_steps: p.env_steps,
            mean_return: p.mean_return,
            episode_returns: p.episode_returns.clone(),
        }));
        all.extend(runs.selections.get(key).into_iter().flatten().map(|it| Record::Iteration {
            cell: cell.clone(),
            agent: it.agent_name.clone(),
            forced: it.forced,
            steps: it.steps,
            total_steps: it.total_steps,
        }));
    }
    all
}

/// The golden file's text for `records`.
pub fn golden_text(records: &[Record]) -> Result<String, serde_json::Error> {
    let mut text = String::new();
    for r in records {
        let _ = writeln!(text, "{}", serde_json::to_string(r)?);
    }
    Ok(text)
}

/// Parses a golden file.
pub fn parse_golden(text: &str) -> Result<Vec<Record>, GoldenLineError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, l)| serde_json::from_str(l).map_err(|source| GoldenLineError { line: n + 1, source }))
        .collect()
}

/// A line of a golden file that is not a record.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {source}")]
pub struct GoldenLineError {
    pub line: usize,
    pub source: serde_json::Error,
}

/// `Ok` if `now` equals `golden` exactly (the headers' results versions, and every number to
/// the bit); else the first difference, naming its cell and step.
pub fn compare(golden: &[Record], now: &[Record]) -> Result<(), String> {
    for (i, (g, n)) in golden.iter().zip(now).enumerate() {
        let differ = match (g, n) {
            (Record::Version { results_version: a, .. }, Record::Version { results_version: b, .. }) => {
                a != b
            }
            _ => g != n,
        };
        if differ {
            return Err(if g.cell() == n.cell() {
                format!(
                    "{}: the golden file has {}\n  but this run has {}",
                    g.cell(),
                    g.describe(),
                    n.describe()
                )
            } else {
                format!(
                    "record {}: the golden file has cell {} where this run has cell {}",
                    i + 1,
                    g.cell(),
                    n.cell()
                )
            });
        }
    }
    match golden.len().cmp(&now.len()) {
        std::cmp::Ordering::Equal => Ok(()),
        std::cmp::Ordering::Greater => Err(format!(
            "{}: the golden file goes on with {} (this run has {} records, the golden file {})",
            golden[now.len()].cell(),
            golden[now.len()].describe(),
            now.len(),
            golden.len()
        )),
        std::cmp::Ordering::Less => Err(format!(
            "{}: this run goes on with {} (this run has {} records, the golden file {})",
            now[golden.len()].cell(),
            now[golden.len()].describe(),
            now.len(),
            golden.len()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(cell: &str, env_steps: usize, mean_return: f64) -> Record {
        Record::Evaluation { cell: cell.into(), env_steps, mean_return, episode_returns: vec![mean_return] }
    }

    #[test]
    fn the_golden_file_round_trips_to_the_bit() {
        let records = vec![
            eval("hopper/td3/seed0", 0, 0.1 + 0.2),
            // serde_json's default parser reads this one back as 102.39051420859003; the golden
            // file needs its `float_roundtrip` feature.
            eval("hopper/c2hrl/seed0", 0, 102.390_514_208_590_05),
            Record::Iteration {
                cell: "hopper/c2hrl/seed0".into(),
                agent: "sac".into(),
                forced: true,
                steps: 40,
                total_steps: 80,
            },
        ];
        assert_eq!(parse_golden(&golden_text(&records).unwrap()).unwrap(), records);
        assert!(parse_golden("{\"kind\":\"evaluation\"}").unwrap_err().to_string().starts_with("line 1"));
    }

    #[test]
    fn a_difference_is_named_by_its_cell_and_step() {
        let golden = vec![eval("hopper/td3/seed0", 0, 1.0), eval("hopper/td3/seed0", 100, 2.0)];
        let mut now = golden.clone();
        assert_eq!(compare(&golden, &now), Ok(()));
        now[1] = eval("hopper/td3/seed0", 100, 2.000_000_000_000_000_4);
        let err = compare(&golden, &now).unwrap_err();
        assert!(
            err.starts_with("hopper/td3/seed0: the golden file has evaluation at step 100: mean 2.0"),
            "{err}"
        );
        assert!(err.contains("2.0000000000000004"), "{err}");
        let err = compare(&golden, &golden[..1]).unwrap_err();
        assert!(err.contains("goes on with evaluation at step 100"), "{err}");
    }

    fn versioned(version: u32, records: &[Record]) -> Vec<Record> {
        std::iter::once(Record::Version { results_version: version, platform: Some(class("2.36")) })
            .chain(records.iter().cloned())
            .collect()
    }

    fn class(glibc: &str) -> PlatformClass {
        PlatformClass {
            arch: "x86_64".into(),
            avx2_fma: true,
            glibc: glibc.into(),
            libmujoco: "2.2.2".into(),
        }
    }

    #[test]
    fn a_golden_file_of_another_platform_class_is_its_own_outcome() {
        let here = versioned(RESULTS_VERSION, &[eval("hopper/td3/seed0", 0, 1.0)]);
        let mut there = versioned(RESULTS_VERSION, &[eval("hopper/td3/seed0", 0, 1.5)]);
        there[0] = Record::Version { results_version: RESULTS_VERSION, platform: Some(class("2.41")) };
        let Outcome::OtherPlatform { golden, this } = compare_versioned(&there, &here) else {
            panic!("another class was compared");
        };
        assert_eq!((golden.glibc.as_str(), this.glibc.as_str()), ("2.41", "2.36"));
        // A header without a class (older golden files) is compared as before.
        let mut unnamed = here.clone();
        unnamed[0] = Record::Version { results_version: RESULTS_VERSION, platform: None };
        assert_eq!(compare_versioned(&unnamed, &here), Outcome::Passed(2));
        // Nor is it rewritten in place from another class.
        let refused = check_version_bump(&there, &here).unwrap_err().to_string();
        assert!(refused.contains("platform class") && refused.contains("another path"), "{refused}");
    }

    #[test]
    fn the_check_refuses_a_golden_file_of_another_results_version() {
        let now = versioned(RESULTS_VERSION, &[eval("hopper/td3/seed0", 0, 1.0)]);
        assert_eq!(compare_versioned(&now, &now), Outcome::Passed(2));
        let Outcome::Differs(why) = compare_versioned(&versioned(RESULTS_VERSION + 1, &now[1..]), &now)
        else {
            panic!("another version passed");
        };
        assert!(
            why.contains("regression-update") && why.contains(&format!("version {}", RESULTS_VERSION + 1)),
            "{why}"
        );
        let Outcome::Differs(why) = compare_versioned(&now[1..], &now) else { panic!("no version passed") };
        assert!(why.contains("(none)"), "{why}");
    }

    #[test]
    fn numbers_move_only_with_a_new_results_version() {
        let old = versioned(RESULTS_VERSION, &[eval("hopper/td3/seed0", 0, 1.0)]);
        let moved = versioned(RESULTS_VERSION, &[eval("hopper/td3/seed0", 0, 1.5)]);
        assert!(check_version_bump(&old, &old).is_ok(), "rewriting the same numbers is fine");
        let refused = check_version_bump(&old, &moved).unwrap_err().to_string();
        assert!(
            refused.contains("bumps RESULTS_VERSION") && refused.contains("hopper/td3/seed0"),
            "{refused}"
        );
        let older = versioned(RESULTS_VERSION - 1, &old[1..]);
        assert!(check_version_bump(&older, &moved).is_ok(), "a bumped version may move them");
    }
}
