//! The harness's integration tests, in one test crate (one link of the harness and polars
//! instead of one per file): the tasks against Gymnasium's rollouts, their behaviour, the
//! reports against hand-computed values and snapshots, and bit-identical resume.

mod committed;
mod conformance;
mod documentation;
mod estimate;
mod layout;
mod report;
mod resume;
mod tasks;
