//! MuJoCo's errors and warnings, turned into Rust values.
//!
//! MuJoCo reports a fatal error by calling `mju_user_error` (by default it prints, waits
//! for Enter and calls `exit`). We install a handler that unwinds with a private payload;
//! [`guarded`] catches exactly that payload at the FFI boundary and returns
//! [`MujocoError::Engine`]. The bindings declare every MuJoCo function with the
//! `"C-unwind"` ABI, which is what makes unwinding through MuJoCo's frames defined. After
//! such an error the `mjData` involved is in an unspecified state; the caller must reset it.
//!
//! Warnings (`mju_user_warning`) would by default be printed and appended to
//! `MUJOCO_LOG.TXT` in the working directory, from every worker at once. MuJoCo also counts
//! them per kind in `mjData.warning`, which is where [`super::Data::warnings`] reads them
//! and from where the tasks surface them; so the text hook discards the text.

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::path::PathBuf;
use std::sync::Once;

use super::bindings;

/// Everything that can go wrong between us and the MuJoCo library.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    #[error(
        "the linked MuJoCo library is version {found}, but c2hrl needs {required} \
         (physics must match Gymnasium's reference rollouts bit for bit, TASKS.md §6); \
         run `just setup` to install Debian's libmujoco-dev 2.2.2"
    )]
    VersionMismatch { found: String, required: String },
    #[error("cannot load MuJoCo model {}: {message}", path.display())]
    Load { path: PathBuf, message: String },
    #[error("MuJoCo could not allocate mjData for {} (out of memory?)", path.display())]
    Allocation { path: PathBuf },
    #[error("MuJoCo error in {call}: {message}")]
    Engine { call: &'static str, message: String },
    #[error("model {} has no body named {name:?}", path.display())]
    UnknownBody { path: PathBuf, name: String },
}

/// The unwind payload of our `mju_user_error` handler.
struct EngineError(String);

static INSTALL: Once = Once::new();

/// Installs the error and warning hooks, once per process, before the first MuJoCo call
/// that can raise either.
pub(super) fn install_handlers() {
    INSTALL.call_once(|| {
        // SAFETY: the hooks are plain global function pointers that MuJoCo reads when it
        // raises an error or warning. They are written exactly once, inside `Once`, before
        // any model exists, so no MuJoCo call can read them concurrently.
        unsafe {
            bindings::mju_user_error = Some(on_error);
            bindings::mju_user_warning = Some(on_warning);
        }
    });
}

unsafe extern "C-unwind" fn on_error(message: *const c_char) {
    // SAFETY: MuJoCo passes a NUL-terminated message that lives for the call.
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    // resume_unwind, not panic!: this is an expected error value, not a bug, so the panic
    // hook must not print a backtrace. `guarded` catches it.
    resume_unwind(Box::new(EngineError(text)));
}

unsafe extern "C-unwind" fn on_warning(_message: *const c_char) {}

/// Runs one MuJoCo call, turning an error raised inside it into `MujocoError::Engine`.
pub(super) fn guarded<T>(call: &'static str, f: impl FnOnce() -> T) -> Result<T, MujocoError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(value) => Ok(value),
        Err(payload) => match payload.downcast::<EngineError>() {
            Ok(error) => Err(MujocoError::Engine { call, message: error.0 }),
            Err(other) => resume_unwind(other),
        },
    }
}
