//! Conformance of our tasks against Gymnasium's own rollouts.
//!
//! A conformance folder (the format of `tests/data/conformance/README.md`) holds reference
//! episodes recorded from gymnasium 1.4.0 on MuJoCo 2.2.2. Every episode is replayed from
//! its recorded start state and actions, and every column is compared: observation, qpos
//! and qvel within 1e-12 relative, reward, reward components and info within 1e-10,
//! terminated/truncated and episode lengths exactly (the README's tolerances). The first
//! failing (episode, step, column) of each group is kept, because a last-bit error grows
//! over the steps and the first place it shows is where the cause is.

mod files;
mod replay;
mod transformed;

use std::path::PathBuf;

pub use files::Manifest;
pub use replay::{ColumnGroup, GroupResult, Mismatch, VariantReport, check_folder};
pub use transformed::{Transform, TransformReport, check_transformed};

/// Relative tolerance `|Δ| ≤ tol × max(1, |ref|)` on obs, qpos and qvel.
pub const STATE_TOLERANCE: f64 = 1e-12;
/// Relative tolerance on reward, reward components and info values.
pub const REWARD_TOLERANCE: f64 = 1e-10;

/// A conformance folder that cannot be checked at all.
#[derive(Debug, thiserror::Error)]
pub enum ConformanceError {
    #[error("cannot read {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    #[error("variant {variant}: {message}")]
    Variant { variant: String, message: String },
    #[error("variant {variant}: {source}")]
    Task { variant: String, source: crate::world::tasks::TaskError },
}
