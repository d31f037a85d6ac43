//! Simulation state (`mjData`) bound to its model, with the pipeline calls the tasks use.

use std::ptr::NonNull;
use std::sync::Arc;

use super::bindings::{self, mjData, mjtWarning__mjNWARNING};
use super::error::{MujocoError, guarded};
use super::model::{Model, slice, slice_mut};

/// Simulation state for one model. Holds an `Arc` to its model, so a `Data` can never be
/// stepped with a model it was not made for, nor outlive it.
#[derive(Debug)]
pub struct Data {
    ptr: NonNull<mjData>,
    model: Arc<Model>,
}

// SAFETY: mjData is owned exclusively by this value (no aliasing pointers are handed out
// except through borrows of `self`), and the shared model is Sync.
unsafe impl Send for Data {}

/// The kinds of warning MuJoCo counts in `mjData.warning` (`mjtWarning`, mjmodel.h order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WarningKind {
    Inertia,
    ContactFull,
    ConstraintFull,
    VisualGeomFull,
    BadQpos,
    BadQvel,
    BadQacc,
    BadCtrl,
}

impl WarningKind {
    const ALL: [Self; mjtWarning__mjNWARNING as usize] = [
        Self::Inertia,
        Self::ContactFull,
        Self::ConstraintFull,
        Self::VisualGeomFull,
        Self::BadQpos,
        Self::BadQvel,
        Self::BadQacc,
        Self::BadCtrl,
    ];

    /// What the warning means for a simulation, in words.
    #[must_use]
    pub fn description(self) -> &'static str {
        match self {
            Self::Inertia => "a body's inertia is too small or violates the triangle inequality",
            Self::ContactFull => "the contact buffer (nconmax) is full: contacts were dropped",
            Self::ConstraintFull => "the constraint buffer (njmax) is full: constraints were dropped",
            Self::VisualGeomFull => "the visual geom buffer is full",
            Self::BadQpos => "qpos became NaN/inf or exceeded 1e10: MuJoCo reset the simulation",
            Self::BadQvel => "qvel became NaN/inf or exceeded 1e10: MuJoCo reset the simulation",
            Self::BadQacc => "qacc became NaN/inf or exceeded 1e10: MuJoCo reset the simulation",
            Self::BadCtrl => "ctrl was NaN/inf or exceeded 1e10: MuJoCo zeroed it",
        }
    }
}

/// A warning kind with how often MuJoCo raised it and its last info value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Warning {
    pub kind: WarningKind,
    pub count: u64,
    pub last_info: i32,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MuJoCo warning x{}: {} (info {})", self.count, self.kind.description(), self.last_info)
    }
}

/// Declares a read-only slice accessor for an mjData field of `len(model)` elements.
macro_rules! field {
    ($(#[$doc:meta])* $name:ident: $ty:ty, $len:ident) => {
        $(#[$doc])*
        #[must_use]
        pub fn $name(&self) -> &[$ty] {
            // SAFETY: MuJoCo allocates this field with exactly this many elements of this
            // layout for the model the data was made for, and it lives as long as `self`.
            unsafe { slice(self.raw().$name.cast::<$ty>(), self.model.$len()) }
        }
    };
}

/// Declares a mutable slice accessor, like `field!`.
macro_rules! field_mut {
    ($(#[$doc:meta])* $name:ident => $field:ident: $ty:ty, $len:ident) => {
        $(#[$doc])*
        pub fn $name(&mut self) -> &mut [$ty] {
            // SAFETY: as in `field!`; `&mut self` guarantees the borrow is exclusive.
            unsafe { slice_mut(self.raw().$field.cast::<$ty>(), self.model.$len()) }
        }
    };
}

impl Data {
    /// Allocates data for `model`; qpos = qpos0, everything else zero (as `mj_makeData`).
    pub fn new(model: Arc<Model>) -> Result<Self, MujocoError> {
        // SAFETY: the model pointer is valid for the lifetime of the Arc.
        let raw = guarded("mj_makeData", || unsafe { bindings::mj_makeData(model.as_ptr()) })?;
        let ptr =
            NonNull::new(raw).ok_or_else(|| MujocoError::Allocation { path: model.path().to_owned() })?;
        Ok(Self { ptr, model })
    }

    /// The model this data belongs to.
    #[must_use]
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The raw pointer, for the renderer's `mjv_updateScene`.
    pub(super) fn as_mut_ptr(&mut self) -> *mut mjData {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &mjData {
        // SAFETY: `ptr` came from mj_makeData and lives until drop.
        unsafe { self.ptr.as_ref() }
    }

    /// `mj_resetData`: qpos = qpos0; qvel, ctrl, act, time, warm start, warnings zeroed.
    pub fn reset(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data are valid and belong together.
        guarded("mj_resetData", || unsafe { bindings::mj_resetData(m, d) })
    }

    /// `mj_forward`: the full pipeline without integration. In 2.2.2 this normalises
    /// free-joint quaternions inside qpos (TASKS.md §3.2 step 4).
    pub fn forward(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data are valid and belong together.
        guarded("mj_forward", || unsafe { bindings::mj_forward(m, d) })
    }

    /// `mj_step` once.
    pub fn step(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data are valid and belong together.
        guarded("mj_step", || unsafe { bindings::mj_step(m, d) })
    }

    /// `mj_step` `n` times under one error guard (the hot loop of every task).
    pub fn step_n(&mut self, n: usize) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        guarded("mj_step", || {
            for _ in 0..n {
                // SAFETY: model and data are valid and belong together.
                unsafe { bindings::mj_step(m, d) }
            }
        })
    }

    /// `mj_rnePostConstraint`: fills `cacc`, `cfrc_int` and `cfrc_ext` from the current
    /// kinematics without changing the simulation state (TASKS.md §3.3 step 4).
    pub fn rne_post_constraint(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data are valid and belong together.
        guarded("mj_rnePostConstraint", || unsafe {
            bindings::mj_rnePostConstraint(m, d);
        })
    }

    /// Simulation time.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    field!(
        /// Generalised positions (nq).
        qpos: f64, nq
    );
    field!(
        /// Generalised velocities (nv).
        qvel: f64, nv
    );
    field!(
        /// Controls (nu), as written; MuJoCo clamps them only when computing forces.
        ctrl: f64, nu
    );
    field!(
        /// Actuator activations (na; zero-length for the six tasks).
        act: f64, na
    );
    field!(
        /// Accelerations of the last step, used to warm-start the solver (nv).
        qacc_warmstart: f64, nv
    );
    field!(
        /// Cartesian body frame positions (nbody × 3).
        xpos: [f64; 3], nbody
    );
    field!(
        /// Cartesian body centre-of-mass positions (nbody × 3).
        xipos: [f64; 3], nbody
    );
    field!(
        /// Body inertias in the centre-of-mass frame (nbody × 10).
        cinert: [f64; 10], nbody
    );
    field!(
        /// Body velocities in the centre-of-mass frame (nbody × 6).
        cvel: [f64; 6], nbody
    );
    field!(
        /// Actuator forces in joint space (nv).
        qfrc_actuator: f64, nv
    );
    field!(
        /// External contact forces per body (nbody × 6); filled by `rne_post_constraint`.
        cfrc_ext: [f64; 6], nbody
    );

    field_mut!(
        /// Generalised positions, writable.
        qpos_mut => qpos: f64, nq
    );
    field_mut!(
        /// Generalised velocities, writable.
        qvel_mut => qvel: f64, nv
    );
    field_mut!(
        /// Controls, writable.
        ctrl_mut => ctrl: f64, nu
    );
    field_mut!(
        /// Actuator activations, writable (restoring a checkpoint).
        act_mut => act: f64, na
    );
    field_mut!(
        /// The solver's warm start, writable (restoring a checkpoint: `mj_step` reads it).
        qacc_warmstart_mut => qacc_warmstart: f64, nv
    );

    /// Sets the simulation time (restoring a checkpoint).
    pub fn set_time(&mut self, time: f64) {
        // SAFETY: `ptr` came from mj_makeData and lives until drop; `&mut self` is exclusive.
        unsafe { self.ptr.as_mut().time = time }
    }

    /// The warnings MuJoCo has counted since the last reset, one entry per kind raised.
    #[must_use]
    pub fn warnings(&self) -> Vec<Warning> {
        WarningKind::ALL
            .iter()
            .zip(self.raw().warning.iter())
            .filter(|(_, stat)| stat.number > 0)
            .map(|(&kind, stat)| Warning { kind, count: stat.number as u64, last_info: stat.lastinfo })
            .collect()
    }
}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: we own the data, and it is never used after this.
        unsafe { bindings::mj_deleteData(self.ptr.as_ptr()) }
    }
}
