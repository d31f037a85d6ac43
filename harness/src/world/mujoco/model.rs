//! A compiled MuJoCo model (`mjModel`), loaded from an MJCF file and freed on drop.

use std::ffi::{CStr, CString, c_char};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use super::bindings::{self, mjModel, mjtObj__mjOBJ_BODY};
use super::error::{MujocoError, guarded, install_handlers};
use super::{REQUIRED_VERSION, library_version, version_string};

/// Size of the buffer MuJoCo writes its load errors and warnings into (its own examples
/// use 1000 bytes).
const ERROR_BUFFER_LEN: usize = 1000;

/// A compiled model. Immutable after loading: stepping takes `*const mjModel`.
#[derive(Debug)]
pub struct Model {
    ptr: NonNull<mjModel>,
    path: PathBuf,
    load_warning: Option<String>,
}

// SAFETY: the model is only read after `mj_loadXML` returns (every simulation function
// takes `const mjModel*`), and it owns its memory exclusively, so moving it to another
// thread and sharing it between threads is sound.
unsafe impl Send for Model {}
// SAFETY: see above; no interior mutability is exposed.
unsafe impl Sync for Model {}

impl Model {
    /// Loads and compiles an MJCF file, unmodified (TASKS.md §1: no option may
    /// be changed after loading). Checks first that the linked library is MuJoCo 2.2.2.
    pub fn load(path: &Path) -> Result<Self, MujocoError> {
        let found = library_version();
        if found != REQUIRED_VERSION {
            return Err(MujocoError::VersionMismatch {
                found: version_string(found),
                required: version_string(REQUIRED_VERSION),
            });
        }
        install_handlers();
        let load_error = |message: String| MujocoError::Load { path: path.to_owned(), message };
        let c_path = CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| load_error("the path contains a NUL byte".into()))?;
        let mut buffer = [0 as c_char; ERROR_BUFFER_LEN];
        let raw = guarded("mj_loadXML", || {
            // SAFETY: `c_path` is NUL-terminated, a null VFS is allowed, and `buffer` is
            // writable for the length we pass.
            unsafe {
                bindings::mj_loadXML(
                    c_path.as_ptr(),
                    std::ptr::null(),
                    buffer.as_mut_ptr(),
                    ERROR_BUFFER_LEN as i32,
                )
            }
        })?;
        // SAFETY: MuJoCo always NUL-terminates the buffer (it was zeroed, and it writes at
        // most len-1 bytes).
        let message = unsafe { CStr::from_ptr(buffer.as_ptr()) }.to_string_lossy().trim().to_owned();
        match NonNull::new(raw) {
            None => Err(load_error(if message.is_empty() { "unknown error".into() } else { message })),
            Some(ptr) => Ok(Self {
                ptr,
                path: path.to_owned(),
                load_warning: (!message.is_empty()).then_some(message),
            }),
        }
    }

    /// The file this model was compiled from.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A warning the compiler gave while loading, if any.
    #[must_use]
    pub fn load_warning(&self) -> Option<&str> {
        self.load_warning.as_deref()
    }

    pub(super) fn raw(&self) -> &mjModel {
        // SAFETY: `ptr` came from a successful mj_loadXML and lives until drop.
        unsafe { self.ptr.as_ref() }
    }

    pub(super) fn as_ptr(&self) -> *const mjModel {
        self.ptr.as_ptr()
    }

    /// Number of generalised coordinates.
    #[must_use]
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    #[must_use]
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators (= action dimension).
    #[must_use]
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of activation states.
    #[must_use]
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    /// Number of bodies, the world body included.
    #[must_use]
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// The physics time step `opt.timestep`.
    #[must_use]
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// `opt.integrator` as MuJoCo's enum value (0 Euler, 1 RK4).
    #[must_use]
    pub fn integrator(&self) -> i32 {
        self.raw().opt.integrator
    }

    /// `actuator_ctrlrange`, one `[low, high]` per actuator.
    #[must_use]
    pub fn actuator_ctrlrange(&self) -> &[[f64; 2]] {
        // SAFETY: MuJoCo allocates nu × 2 doubles for actuator_ctrlrange; [f64; 2] has the
        // same layout as two consecutive doubles.
        unsafe { slice(self.raw().actuator_ctrlrange.cast(), self.nu()) }
    }

    /// `body_mass`, one value per body.
    #[must_use]
    pub fn body_mass(&self) -> &[f64] {
        // SAFETY: MuJoCo allocates nbody doubles for body_mass.
        unsafe { slice(self.raw().body_mass, self.nbody()) }
    }

    /// `qpos0`, the reference configuration (what `mj_resetData` writes into qpos).
    #[must_use]
    pub fn qpos0(&self) -> &[f64] {
        // SAFETY: MuJoCo allocates nq doubles for qpos0.
        unsafe { slice(self.raw().qpos0, self.nq()) }
    }

    /// The index of the body called `name`.
    pub fn body_id(&self, name: &str) -> Result<usize, MujocoError> {
        let unknown = || MujocoError::UnknownBody { path: self.path.clone(), name: name.to_owned() };
        let c_name = CString::new(name).map_err(|_| unknown())?;
        // SAFETY: the model is valid and `c_name` is NUL-terminated; mj_name2id only reads.
        let id = unsafe { bindings::mj_name2id(self.as_ptr(), mjtObj__mjOBJ_BODY as i32, c_name.as_ptr()) };
        usize::try_from(id).map_err(|_| unknown())
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: we own the model; no Data outlives it because every Data holds an Arc to it.
        unsafe { bindings::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

/// A slice over a MuJoCo-owned array.
///
/// # Safety
/// `ptr` must point to `len` initialised values that live as long as the borrow `'a`.
pub(super) unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 {
        return &[];
    }
    debug_assert!(!ptr.is_null());
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts(ptr, len) }
}

/// A mutable slice over a MuJoCo-owned array.
///
/// # Safety
/// As for [`slice`], and no other reference to the array may exist during `'a`.
pub(super) unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if len == 0 {
        return &mut [];
    }
    debug_assert!(!ptr.is_null());
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts_mut(ptr, len) }
}
