//! Throughput benchmarks. Each prints its figure next to a reference measured in the same
//! run on the same machine, so that the ratio means something on a noisy machine.

pub mod cell;
pub mod checkpoint;
pub mod env;
pub mod learner;
pub mod products;

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Config(#[from] crate::experiment::ConfigError),
    #[error(transparent)]
    Train(#[from] crate::run::session::TrainError),
    #[error(transparent)]
    Task(#[from] crate::world::tasks::TaskError),
    #[error(transparent)]
    Checkpoint(#[from] crate::run::checkpoint::file::FileError),
    #[error("cannot write in {}: {source}", dir.display())]
    Scratch { dir: std::path::PathBuf, source: std::io::Error },
    #[error(
        "{0} is not a single gradient learner; the learner benchmark takes td3, sac or cerl (one of its learners)"
    )]
    NotALearner(algorithms::methods::MethodName),
    #[error("cannot start {threads} threads for the cell: {message}")]
    Threads { threads: usize, message: String },
}

/// The median of `values` (mean of the middle two for an even count).
#[must_use]
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
