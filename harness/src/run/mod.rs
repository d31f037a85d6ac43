//! Running an experiment: one cell's training run in progress ([`session`], with its agents
//! built from the resolved cell by [`method_state`]), the grid that runs cells on a rayon pool
//! ([`grid`]), mid-run checkpoints ([`checkpoint`]), the cell folders a run writes
//! ([`results`]), SLURM job arrays ([`slurm`]), progress bars ([`progress`]) and the
//! throughput benchmarks ([`bench`]). Imports [`crate::world`] and [`crate::experiment`],
//! never the output room.

pub mod bench;
pub mod checkpoint;
pub mod claim;
pub mod estimate;
pub mod evaluation_taps;
pub mod grid;
pub mod method_state;
pub mod outcome;
pub mod probe;
pub mod progress;
pub mod results;
pub mod saved_policy;
pub mod session;
pub mod slurm;
pub mod video;
