//! The world: MuJoCo 2.2.2 through FFI ([`mujoco`], the crate's only `unsafe` code), the six
//! Gymnasium v4 locomotion tasks on it ([`tasks`]), the model files and their checksums
//! ([`assets`]), and the check of our tasks against Gymnasium's own rollouts
//! ([`conformance`]). Imports nothing else of the crate but [`crate::files`].

pub mod assets;
pub mod conformance;
pub mod demo;
pub mod mujoco;
pub mod platform;
pub mod tasks;
