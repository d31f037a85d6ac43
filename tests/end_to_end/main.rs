//! End-to-end tests through the `c2hrl` binary, in one test crate: each module is what one
//! command or feature does for a user. One crate links the harness (and polars) once instead
//! of once per file, which is most of the test build's time.

mod common;

mod cell_outputs;
mod checkpoint;
mod cli;
mod estimate;
mod export;
mod extension;
mod grid;
mod integrity;
mod render;
mod report;
mod rliable;
mod slurm;
mod threads;
mod variants;
