//! `c2hrl curves summary`: each learning curve's last and best evaluation, and their mean ±
//! std over runs. Reads the curves a cell folder holds (`curve.parquet`, written by `run` and
//! by `train --out`), named by the file or by its folder.

use std::path::{Path, PathBuf};

use algorithms::evaluation::EvalPoint;

use super::error::OutputError;
use crate::run::results::parquet::{CURVE_FILE, curve_from_frame, read_parquet};

/// The curve of the cell folder or curve file at `path`.
pub fn read_curve(path: &Path) -> Result<Vec<EvalPoint>, OutputError> {
    let file = if path.is_dir() { path.join(CURVE_FILE) } else { path.to_owned() };
    let frame = read_parquet(&file)?;
    curve_from_frame(&frame).map_err(|source| OutputError::NotACurve { path: file, source })
}

/// One curve as `c2hrl curves summary` reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveLine {
    pub path: PathBuf,
    pub last_env_steps: usize,
    pub final_eval: f64,
    /// The best evaluation, the untrained one at step 0 excluded (the paper's "max average
    /// return").
    pub best_eval: f64,
}

/// Curves summarised: each one's last and best evaluation, and their mean ± population std
/// over runs (ddof 0, the paper's convention).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvesSummary {
    pub lines: Vec<CurveLine>,
    pub final_mean_std: (f64, f64),
    pub best_mean_std: (f64, f64),
}

/// Summarises the curves at `paths` (curve files or cell folders).
pub fn summarise(paths: &[PathBuf]) -> Result<CurvesSummary, OutputError> {
    use super::report::stats::{max_average_return, mean, std_ddof0};
    let mut lines = Vec::with_capacity(paths.len());
    for path in paths {
        let curve = read_curve(path)?;
        let none = |after_step_0| OutputError::NoEvaluation { path: path.clone(), after_step_0 };
        let last = curve.last().ok_or_else(|| none(false))?;
        let best = max_average_return(&curve).ok_or_else(|| none(true))?;
        lines.push(CurveLine {
            path: path.clone(),
            last_env_steps: last.env_steps,
            final_eval: last.mean_return,
            best_eval: best,
        });
    }
    let finals: Vec<f64> = lines.iter().map(|l| l.final_eval).collect();
    let bests: Vec<f64> = lines.iter().map(|l| l.best_eval).collect();
    Ok(CurvesSummary {
        lines,
        final_mean_std: (mean(&finals), std_ddof0(&finals)),
        best_mean_std: (mean(&bests), std_ddof0(&bests)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::results::parquet::{curve_frame, write_parquet};

    fn point(env_steps: usize, mean_return: f64) -> EvalPoint {
        EvalPoint { env_steps, mean_return, episode_returns: vec![mean_return], episode_lengths: vec![1000] }
    }

    #[test]
    fn curves_are_read_from_files_or_their_folders_and_summarised() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        for (folder, last) in [(&a, 10.0), (&b, 30.0)] {
            std::fs::create_dir_all(folder).unwrap();
            let curve = [point(0, 100.0), point(1_000, 2.0 * last), point(2_000, last)];
            write_parquet(&folder.join(CURVE_FILE), &mut curve_frame(&curve).unwrap()).unwrap();
        }
        let summary = summarise(&[a.clone(), b.join(CURVE_FILE)]).unwrap();
        assert_eq!(summary.lines[0].final_eval, 10.0);
        assert_eq!(summary.lines[1].best_eval, 60.0, "step 0 is not a trained policy's score");
        assert_eq!(summary.final_mean_std, (20.0, 10.0));
        assert_eq!(summary.best_mean_std, (40.0, 20.0));
    }

    #[test]
    fn a_file_that_is_not_a_curve_is_refused_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        std::fs::write(&path, "a,b\n1,2\n").unwrap();
        assert!(summarise(&[path]).unwrap_err().to_string().contains("x.csv"));
    }
}
