//! The environment interface every learner is written against (ALGORITHM.md §1.1).
//!
//! An environment owns its observation buffer: [`Env::reset`] and [`Env::step`] update it
//! and [`Env::observation`] borrows it, so a training loop allocates nothing per step.

#[cfg(any(test, feature = "testing"))]
mod pendulum;

#[cfg(any(test, feature = "testing"))]
pub use pendulum::Pendulum;

use rand::RngCore;

/// What one step of an environment returns besides the observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The reward of this transition.
    pub reward: f64,
    /// The episode reached a true terminal state (bootstrapping must stop here).
    pub terminated: bool,
    /// The episode hit the time limit without a terminal state (bootstrapping continues).
    pub truncated: bool,
    /// The terms the reward is made of.
    pub components: RewardComponents,
}

impl StepOutcome {
    /// The episode is over, either way.
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The terms of a locomotion reward: `reward = (forward + healthy) − (ctrl_cost + contact_cost)`
/// (TASKS.md §4.7). Absent terms are 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardComponents {
    /// Forward reward: weight × forward velocity.
    pub forward: f64,
    /// Healthy (alive) bonus actually paid this step.
    pub healthy: f64,
    /// Control cost, as a positive number.
    pub ctrl_cost: f64,
    /// Contact cost, as a positive number.
    pub contact_cost: f64,
}

/// Per-dimension action bounds `[low, high]`, in environment units.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActionBounds {
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

impl ActionBounds {
    /// The largest bound magnitude (`max_action` in TD3's code: all six tasks are
    /// symmetric, ALGORITHM.md §1.1).
    #[must_use]
    pub fn max_abs(&self) -> f64 {
        self.low.iter().chain(&self.high).fold(0.0, |m, &b| m.max(b.abs()))
    }
}

/// Why a step could not be taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
pub enum EnvError {
    #[error("{env}: action has {got} values, but the action space has {expected}")]
    ActionLength { env: String, expected: usize, got: usize },
    #[error(
        "{env}: action[{index}] is {value}; actions must be finite (a NaN or inf here usually means the policy diverged)"
    )]
    NonFiniteAction { env: String, index: usize, value: f64 },
    #[error("{env}: step() called after the episode ended; call reset() first")]
    EpisodeOver { env: String },
    #[error("{env}: step() called before the first reset()")]
    NotReset { env: String },
    #[error("{env}: the simulator failed: {message}")]
    Simulator { env: String, message: String },
}

/// A continuous-control environment with episodes.
pub trait Env {
    /// A short name for messages, e.g. `"hopper"`.
    fn name(&self) -> &str;
    /// Observation dimension.
    fn observation_dim(&self) -> usize;
    /// Action dimension.
    fn action_dim(&self) -> usize;
    /// Action bounds.
    fn action_bounds(&self) -> &ActionBounds;
    /// Starts a new episode with start-state noise drawn from `rng`.
    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<(), EnvError>;
    /// Applies `action` for one environment step.
    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError>;
    /// The current observation (after the last `reset` or `step`).
    fn observation(&self) -> &[f64];
    /// Simulator warnings raised so far, as human-readable lines (empty when none).
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
    /// Another instance of the same task, not yet reset, that another thread can step: what
    /// episodes run side by side on. `None` if this environment cannot make one; its episodes
    /// then run one after another on it.
    fn fork(&self) -> Option<Box<dyn Env + Send>> {
        None
    }
}

/// Checks an action's length and finiteness; shared by every `Env` implementation.
pub fn check_action(env: &str, expected: usize, action: &[f64]) -> Result<(), EnvError> {
    if action.len() != expected {
        return Err(EnvError::ActionLength { env: env.to_owned(), expected, got: action.len() });
    }
    match action.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteAction { env: env.to_owned(), index, value: action[index] }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_action_rejects_wrong_length_and_non_finite_values() {
        assert!(check_action("t", 2, &[0.0, 1.0]).is_ok());
        assert_eq!(
            check_action("t", 2, &[0.0]),
            Err(EnvError::ActionLength { env: "t".into(), expected: 2, got: 1 })
        );
        let err = check_action("t", 2, &[0.0, f64::NAN]).unwrap_err();
        assert!(matches!(err, EnvError::NonFiniteAction { index: 1, .. }), "{err}");
        assert!(check_action("t", 1, &[f64::NEG_INFINITY]).is_err());
    }

    #[test]
    fn max_abs_is_the_largest_bound_magnitude() {
        let bounds = ActionBounds { low: vec![-0.4, -0.3], high: vec![0.2, 0.4] };
        assert!((bounds.max_abs() - 0.4).abs() < f64::EPSILON);
    }
}
