//! `progress.json`: a running cell's heartbeat, so that `c2hrl status` can tell running,
//! interrupted and not-started cells apart and estimate the time left, on this machine or
//! from a cluster's shared filesystem. Written atomically at every evaluation and at most
//! every few seconds in between; removed when the cell ends.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use algorithms::evaluation::EvalPoint;
use algorithms::methods::{Observer, Record};
use serde::{Deserialize, Serialize};

use crate::files::write_atomically;

/// File name of the heartbeat.
pub const PROGRESS_FILE: &str = "progress.json";

/// How often, at most, a heartbeat is rewritten between evaluations.
const MIN_INTERVAL: Duration = Duration::from_secs(5);

/// What a heartbeat records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub env_steps: usize,
    pub total_steps: usize,
    pub last_eval_return: Option<f64>,
    pub started_unix: u64,
    pub updated_unix: u64,
    pub host: String,
    pub pid: u32,
    /// The step of the cell's newest checkpoint.
    #[serde(default)]
    pub checkpoint_steps: Option<usize>,
}

impl Progress {
    /// Whether the process that writes this heartbeat is still alive: known only on the host
    /// that runs it (`None` elsewhere, e.g. a cluster node seen from the login node).
    #[must_use]
    pub fn writer_alive(&self) -> Option<bool> {
        // A killed process whose parent has not reaped it yet is a zombie: dead all the same.
        (self.host == host_name()).then(|| {
            std::fs::read_to_string(format!("/proc/{}/stat", self.pid))
                .is_ok_and(|stat| stat.rsplit_once(") ").is_some_and(|(_, rest)| !rest.starts_with('Z')))
        })
    }

    /// Reads `dir`'s heartbeat, if any.
    #[must_use]
    pub fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join(PROGRESS_FILE)).ok()?;
        serde_json::from_str(&text).ok()
    }
}

/// This machine's name (for telling local heartbeats from remote ones).
#[must_use]
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map_or_else(|_| "unknown".into(), |h| h.trim().to_owned())
}

pub(crate) fn unix_seconds(t: SystemTime) -> u64 {
    t.duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs())
}

/// An [`Observer`] that keeps a cell's heartbeat and forwards every event to `inner`.
#[derive(Debug)]
pub struct Heartbeat<O> {
    pub inner: O,
    path: PathBuf,
    progress: Progress,
    last_write: Option<Instant>,
}

impl<O: Observer> Heartbeat<O> {
    /// A heartbeat in cell folder `dir` for a run of `total_steps`.
    pub fn new(dir: &Path, total_steps: usize, inner: O) -> Self {
        let now = unix_seconds(SystemTime::now());
        let progress = Progress {
            env_steps: 0,
            total_steps,
            last_eval_return: None,
            started_unix: now,
            updated_unix: now,
            host: host_name(),
            pid: std::process::id(),
            checkpoint_steps: None,
        };
        let mut beat = Self { inner, path: dir.join(PROGRESS_FILE), progress, last_write: None };
        beat.write(true);
        beat
    }

    fn write(&mut self, now: bool) {
        if !now && self.last_write.is_some_and(|t| t.elapsed() < MIN_INTERVAL) {
            return;
        }
        self.progress.updated_unix = unix_seconds(SystemTime::now());
        self.last_write = Some(Instant::now());
        // A heartbeat is informational: failing to write one must not fail the cell.
        if let Ok(text) = serde_json::to_string(&self.progress) {
            let _ = write_atomically(&self.path, text.as_bytes());
        }
    }

    /// A resumed run: at `env_steps`, with its newest checkpoint at `checkpoint_steps`.
    pub fn resumed_at(&mut self, env_steps: usize, checkpoint_steps: Option<usize>) {
        self.progress.env_steps = env_steps;
        self.progress.checkpoint_steps = checkpoint_steps;
        self.write(true);
    }

    /// A checkpoint at `env_steps` is on disk.
    pub fn checkpointed(&mut self, env_steps: usize) {
        self.progress.env_steps = env_steps;
        self.progress.checkpoint_steps = Some(env_steps);
        self.write(true);
    }

    /// Leaves the heartbeat in place (the cell was interrupted and will resume).
    pub fn keep(self) -> O {
        self.inner
    }

    /// Removes the heartbeat (the cell ended; its result or failure says the rest).
    pub fn finish(self) -> O {
        let _ = std::fs::remove_file(&self.path);
        self.inner
    }
}

impl<O: Observer> Observer for Heartbeat<O> {
    fn evaluation(&mut self, point: &EvalPoint) {
        self.progress.env_steps = point.env_steps;
        self.progress.last_eval_return = Some(point.mean_return);
        self.write(true);
        self.inner.evaluation(point);
    }

    fn progress(&mut self, env_steps: usize) {
        self.progress.env_steps = env_steps;
        self.write(false);
        self.inner.progress(env_steps);
    }

    fn record(&mut self, record: Record<'_>) {
        self.inner.record(record);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Nothing;
    impl Observer for Nothing {}

    #[test]
    fn a_heartbeat_records_progress_and_disappears_when_the_cell_ends() {
        let dir = tempfile::tempdir().unwrap();
        let mut beat = Heartbeat::new(dir.path(), 5_000, Nothing);
        beat.evaluation(&EvalPoint {
            env_steps: 1_000,
            mean_return: 12.5,
            episode_returns: vec![12.5],
            episode_lengths: vec![1000],
        });
        let read = Progress::read(dir.path()).unwrap();
        assert_eq!((read.env_steps, read.total_steps, read.last_eval_return), (1_000, 5_000, Some(12.5)));
        assert_eq!(read.writer_alive(), Some(true), "this process wrote it");
        let _ = beat.finish();
        assert!(Progress::read(dir.path()).is_none());
    }
}
