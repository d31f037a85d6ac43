//! Everything in c2hrl that touches the world: MuJoCo through FFI, the six Gymnasium v4
//! locomotion tasks, their conformance check against Gymnasium's own rollouts, and the
//! throughput benchmarks.

pub mod assets;
pub mod bench;
pub mod config;
pub mod conformance;
pub mod curve_file;
pub mod grid;
pub mod mujoco;
pub mod progress;
pub mod results;
pub mod tasks;
pub mod train;
