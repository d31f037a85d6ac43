//! Everything that learns in c2hrl: the environment interface the learners see, and (as
//! the project grows) networks, replay memories, agents and the methods a table row names.
//!
//! This crate does no I/O and knows nothing about MuJoCo; `harness` implements [`env::Env`]
//! for the Gymnasium tasks. Spec: `docs/ALGORITHM.md` (in the project's shared folder).

pub mod agents;
pub mod check;
pub mod env;
pub mod evaluation;
pub mod methods;
pub mod named;
pub mod nn;
pub mod policy;
pub mod replay;
pub mod scratch;
pub mod seeding;
pub mod select;
mod side_by_side;
