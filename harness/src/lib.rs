//! Everything in c2hrl that touches the world: MuJoCo through FFI, the six Gymnasium v4
//! locomotion tasks, their conformance check against Gymnasium's own rollouts, and the
//! throughput benchmarks, experiment grids, their results and their reports.

/// The frame library of the results, for code that reads them (tests, notebooks).
pub use polars;

pub mod assets;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod conformance;
pub mod curve_file;
pub mod grid;
pub mod mujoco;
pub mod overrides;
pub mod progress;
pub mod regression;
pub mod report;
pub mod results;
pub mod session;
pub mod slurm;
pub mod status;
pub mod tasks;
pub mod train;
