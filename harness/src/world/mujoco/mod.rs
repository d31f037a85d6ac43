//! MuJoCo 2.2.2 through FFI, and the small safe layer the tasks are written against.
//!
//! This is the only module of the project that contains `unsafe` code. The raw
//! declarations in [`bindings`] are generated from Debian's `libmujoco-dev` headers by
//! `scripts/gen-mujoco-bindings.sh` and committed (no bindgen or libclang at build time).
//!
//! The call sequence the tasks need, and nothing else, is exposed (TASKS.md §3): load a model, make data, `mj_resetData`, `mj_forward`, `mj_step`,
//! `mj_rnePostConstraint`, and typed slices of the fields the tasks read and write; and,
//! for `c2hrl render`, MuJoCo's offscreen renderer in an EGL context ([`Renderer`]).
#![allow(unsafe_code)]

#[allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    dead_code,
    unused_imports,
    missing_debug_implementations,
    clippy::all,
    clippy::pedantic
)]
mod bindings;
mod data;
mod error;
mod model;
mod render;

pub use data::{Data, Warning, WarningKind};
pub use error::MujocoError;
pub use model::Model;
pub use render::{Camera, RenderError, Renderer};

/// The MuJoCo version this project is pinned to (TASKS.md §6): physics is
/// bit-identical to Gymnasium's reference rollouts only on 2.2.x/2.3.1.
pub const REQUIRED_VERSION: i32 = 222;

/// The version of the linked MuJoCo library, as `mj_version()` reports it (222 = 2.2.2).
#[must_use]
pub fn library_version() -> i32 {
    // SAFETY: mj_version takes no arguments and only returns a constant.
    unsafe { bindings::mj_version() }
}

/// The C library's version (`"2.36"`), from glibc itself: its `exp`, `log` and `pow` are the
/// ones MuJoCo and the learners call, so it is part of the platform class results depend on.
/// `"unknown"` on another C library.
#[must_use]
pub fn c_library_version() -> String {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn gnu_get_libc_version() -> *const std::ffi::c_char;
        }
        // SAFETY: glibc returns a pointer to a static NUL-terminated string.
        unsafe { std::ffi::CStr::from_ptr(gnu_get_libc_version()) }.to_string_lossy().into_owned()
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        "unknown".to_owned()
    }
}

/// `222` → `"2.2.2"`.
#[must_use]
pub fn version_string(version: i32) -> String {
    format!("{}.{}.{}", version / 100, (version / 10) % 10, version % 10)
}
