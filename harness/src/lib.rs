//! Everything in c2hrl that touches the world, in four rooms whose imports run one way,
//! `world ← experiment ← run ← output` (a room imports only the rooms to its left, and
//! [`files`], which imports nothing):
//!
//! - [`world`]: MuJoCo through FFI (the only `unsafe` code), the six Gymnasium v4 tasks,
//!   the model files and the conformance check against Gymnasium's own rollouts.
//! - [`experiment`]: what to run. The experiment file's schema, overrides, profiles, the
//!   cells, and resolution: [`experiment::Experiment::resolve`] turns a cell into a
//!   [`experiment::ResolvedCell`], every hyper-parameter after preset → override → scale,
//!   the one value a run is built from, stored in `meta.json` and hashed.
//! - [`run`]: running it. A cell's session (its agents built from the resolved cell), the
//!   grid over cells, checkpoints, cell folders as a run writes them, SLURM arrays, progress
//!   bars, and the throughput benchmarks.
//! - [`output`]: what comes out. Gathering cell folders into polars frames, status, tables
//!   and figures, the regression golden file, CSV curves.

/// The frame library of the results, for code that reads them (tests, notebooks).
pub use polars;

pub mod experiment;
pub mod files;
pub mod output;
pub mod run;
pub mod world;
