//! CERL's configuration (ALGORITHM.md §6, D-32): its own keys (`cerl.*`) with the ICML
//! release's defaults, and their allowed ranges.

use serde::{Deserialize, Serialize};

/// Which constants CERL's SSNE runs with (`cerl.ea_constants`, D-32).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EaConstants {
    /// The ICML release (3f6909f), which the C2HRL experiments predate the changes of.
    Icml2019,
    /// The repository's constants from 2019-11-17 on (§6.5).
    Late2019,
}

/// CERL's hyper-parameters (`cerl.*`, §6, §12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CerlConfig {
    /// Discounts of the portfolio's learners (portfolio id 10). 0.9, 0.99, 0.997, 0.9995.
    pub gammas: Vec<f64>,
    /// Learner rollout slots per generation. 10.
    pub rollout_slots: usize,
    /// Learning starts once the buffer holds more than this many transitions (10 × batch). 2,560.
    pub burn_in: usize,
    /// Learners migrate into the population every this many generations. 5.
    pub migration_period: usize,
    /// Exploration noise σ of learner rollouts, in [0, 1] action units. 0.1.
    pub expl_noise: f64,
    /// UCB exploration coefficient. 0.9.
    pub ucb_c: f64,
    /// EMA weight of a learner's value. 0.2.
    pub value_alpha: f64,
    /// Gradient iterations per new frame. 1.0.
    pub grad_per_step: f64,
    /// Store the time-limit end as terminal, as the reference does (D-32).
    pub timelimit_is_terminal: bool,
    /// Clip a learner's noisy [0, 1]-unit action to the environment's bounds, the
    /// reference's quirk, instead of to [0, 1] (D-32); the mapped action may then leave the
    /// bounds (MuJoCo clamps the force, the control cost counts the excess).
    pub noise_clip_env_bounds: bool,
    /// The population's SSNE constants (D-32).
    pub ea_constants: EaConstants,
    /// Shared buffer capacity. 1e6.
    pub buffer: usize,
    /// Environment-step budget (population and learner rollouts both count).
    pub total_steps: usize,
}

impl Default for CerlConfig {
    fn default() -> Self {
        Self {
            gammas: vec![0.9, 0.99, 0.997, 0.9995],
            rollout_slots: 10,
            burn_in: 2_560,
            migration_period: 5,
            expl_noise: 0.1,
            ucb_c: 0.9,
            value_alpha: 0.2,
            grad_per_step: 1.0,
            timelimit_is_terminal: true,
            noise_clip_env_bounds: false,
            ea_constants: EaConstants::Icml2019,
            buffer: 1_000_000,
            total_steps: 1_000_000,
        }
    }
}

impl CerlConfig {
    /// Every number of CERL's own configuration in its range (keys relative to `cerl`); its
    /// learners and population check themselves.
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{MAX_COUNT, MAX_MEMORY, MAX_STEPS, ParamError, count, non_negative, unit};
        if self.gammas.is_empty() {
            return Err(ParamError {
                key: "gammas".into(),
                problem: "is empty; it needs at least one value".into(),
            });
        }
        self.gammas.iter().try_for_each(|&g| unit("gammas", g))?;
        count("rollout_slots", self.rollout_slots, 1, MAX_COUNT)?;
        count("burn_in", self.burn_in, 0, MAX_STEPS)?;
        count("migration_period", self.migration_period, 1, MAX_COUNT)?;
        non_negative("expl_noise", self.expl_noise)?;
        non_negative("ucb_c", self.ucb_c)?;
        unit("value_alpha", self.value_alpha)?;
        non_negative("grad_per_step", self.grad_per_step)?;
        count("buffer", self.buffer, 1, MAX_MEMORY)?;
        count("total_steps", self.total_steps, 1, MAX_STEPS)
    }
}
