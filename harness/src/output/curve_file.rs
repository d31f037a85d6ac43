//! Learning curves as CSV: one row per evaluation, `env_steps, mean_return, return_0, …`.
//! Written atomically ([`crate::files`]), so a reader never sees half a file.

use std::fmt::Write as _;
use std::path::Path;

use algorithms::evaluation::EvalPoint;
use algorithms::methods::c2hrl::IterationRecord;

use crate::files::write_atomically;

/// Writes `curve` to `path` as CSV.
pub fn write_curve_csv(path: &Path, curve: &[EvalPoint]) -> std::io::Result<()> {
    let episodes = curve.iter().map(|p| p.episode_returns.len()).max().unwrap_or(0);
    let mut text = String::from("env_steps,mean_return");
    for i in 0..episodes {
        let _ = write!(text, ",return_{i}");
    }
    text.push('\n');
    for point in curve {
        // `{:?}` prints the shortest decimal that parses back to the same double.
        let _ = write!(text, "{},{:?}", point.env_steps, point.mean_return);
        for r in &point.episode_returns {
            let _ = write!(text, ",{r:?}");
        }
        text.push('\n');
    }
    write_atomically(path, text.as_bytes())
}

/// Writes C2HRL's iteration log (§7.13) as CSV, one row per iteration; `scores` is the list
/// of U_j separated by `;`.
pub fn write_iterations_csv(path: &Path, records: &[IterationRecord]) -> std::io::Result<()> {
    let mut text = String::from(
        "generation,agent,agent_name,forced,steps,episodes,total_steps,agent_steps,agent_visits,fitness,scaled_growth,growth,classic,scores,chosen,shared_len,high_value_len,admitted_to_high_value,high_value_batch_fraction,wall_seconds\n",
    );
    for r in records {
        let scores: Vec<String> = r.scores.iter().map(|u| format!("{u:?}")).collect();
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{:?},{:?},{:?},{:?},{},{},{},{},{},{:?},{:.3}",
            r.generation,
            r.agent,
            r.agent_name,
            u8::from(r.forced),
            r.steps,
            r.episodes,
            r.total_steps,
            r.agent_steps,
            r.agent_visits,
            r.fitness,
            r.scaled_growth,
            r.growth,
            r.classic,
            scores.join(";"),
            r.chosen,
            r.shared_len,
            r.high_value_len,
            r.admitted_to_high_value,
            r.high_value_batch_fraction,
            r.wall_seconds
        );
    }
    write_atomically(path, text.as_bytes())
}

/// Reads a curve written by [`write_curve_csv`].
pub fn read_curve_csv(path: &Path) -> Result<Vec<EvalPoint>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    match lines.next() {
        Some(header) if header.starts_with("env_steps,mean_return") => {}
        _ => {
            return Err(format!(
                "{}: not a learning curve (expected the header env_steps,mean_return,…)",
                path.display()
            ));
        }
    }
    lines
        .enumerate()
        .map(|(n, line)| {
            let bad = || format!("{}: line {} is not a curve row: {line:?}", path.display(), n + 2);
            let mut fields = line.split(',');
            let env_steps = fields.next().and_then(|f| f.parse().ok()).ok_or_else(bad)?;
            let mean_return = fields.next().and_then(|f| f.parse().ok()).ok_or_else(bad)?;
            let episode_returns = fields.map(|f| f.parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
            Ok(EvalPoint { env_steps, mean_return, episode_returns })
        })
        .collect()
}

/// One curve file as `c2hrl curves summary` reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveLine {
    pub path: std::path::PathBuf,
    pub last_env_steps: usize,
    pub final_eval: f64,
    /// The best evaluation, the untrained one at step 0 excluded (spec §8).
    pub best_eval: f64,
}

/// Curve files summarised: each one's last and best evaluation, and their mean ± population
/// std over files (ddof 0, D-27).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvesSummary {
    pub lines: Vec<CurveLine>,
    pub final_mean_std: (f64, f64),
    pub best_mean_std: (f64, f64),
}

/// Summarises the curve files at `paths`.
pub fn summarise(paths: &[std::path::PathBuf]) -> Result<CurvesSummary, String> {
    use super::report::stats::{max_average_return, mean, std_ddof0};
    let mut lines = Vec::with_capacity(paths.len());
    for path in paths {
        let curve = read_curve_csv(path)?;
        let last = curve.last().ok_or_else(|| format!("{} has no evaluations", path.display()))?;
        let best = max_average_return(&curve)
            .ok_or_else(|| format!("{} has no evaluation after step 0", path.display()))?;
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

    #[test]
    fn a_curve_round_trips_through_csv_to_the_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/curve.csv");
        let curve = vec![
            EvalPoint { env_steps: 0, mean_return: -0.1 + 0.2, episode_returns: vec![0.1, 1.0 / 3.0] },
            EvalPoint { env_steps: 10_000, mean_return: 1234.5, episode_returns: vec![1e-300, -7.0] },
        ];
        write_curve_csv(&path, &curve).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("env_steps,mean_return,return_0,return_1"));
        let first: Vec<f64> = lines.next().unwrap().split(',').map(|f| f.parse().unwrap()).collect();
        assert_eq!(first, vec![0.0, -0.1 + 0.2, 0.1, 1.0 / 3.0]);
        assert_eq!(lines.next(), Some("10000,1234.5,1e-300,-7.0"));
        assert_eq!(read_curve_csv(&path).unwrap(), curve);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn a_file_that_is_not_a_curve_is_refused_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        std::fs::write(&path, "a,b\n1,2\n").unwrap();
        assert!(read_curve_csv(&path).unwrap_err().contains("x.csv"));
    }
}
