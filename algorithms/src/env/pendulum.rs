//! The classic inverted pendulum (Gym's Pendulum-v1 dynamics), in pure Rust: a small
//! continuous-control task on which TD3 and SAC learn in seconds, for the fast tests.
//!
//! State (θ, θ̇); observation (cos θ, sin θ, θ̇); torque u ∈ [−2, 2];
//! reward −(θ̃² + 0.1 θ̇² + 0.001 u²) with θ̃ the angle normalised to [−π, π);
//! θ̇ ← clip(θ̇ + (3g/2l · sin θ + 3/(ml²) · u)·dt, −8, 8), θ ← θ + θ̇·dt with g = 10,
//! m = l = 1, dt = 0.05. Start θ ~ U(−π, π), θ̇ ~ U(−1, 1); episodes of 200 steps, never
//! terminal. A random policy scores about −1,200 per episode; a good one about −150.

use std::f64::consts::PI;

use rand::{Rng, RngCore};

use super::{ActionBounds, Env, EnvError, RewardComponents, StepOutcome, check_action};

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
const DT: f64 = 0.05;
const G: f64 = 10.0;
const EPISODE_STEPS: usize = 200;

/// The pendulum swing-up task.
#[derive(Debug, Clone)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: usize,
    started: bool,
    observation: [f64; 3],
    bounds: ActionBounds,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

impl Pendulum {
    #[must_use]
    pub fn new() -> Self {
        Self {
            theta: 0.0,
            theta_dot: 0.0,
            steps: 0,
            started: false,
            observation: [1.0, 0.0, 0.0],
            bounds: ActionBounds { low: vec![-MAX_TORQUE], high: vec![MAX_TORQUE] },
        }
    }

    fn observe(&mut self) {
        self.observation = [self.theta.cos(), self.theta.sin(), self.theta_dot];
    }
}

fn normalise_angle(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Env for Pendulum {
    fn name(&self) -> &'static str {
        "pendulum"
    }

    fn observation_dim(&self) -> usize {
        3
    }

    fn action_dim(&self) -> usize {
        1
    }

    fn action_bounds(&self) -> &ActionBounds {
        &self.bounds
    }

    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<(), EnvError> {
        self.theta = rng.random_range(-PI..PI);
        self.theta_dot = rng.random_range(-1.0..1.0);
        self.steps = 0;
        self.started = true;
        self.observe();
        Ok(())
    }

    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError> {
        if !self.started {
            return Err(EnvError::NotReset { env: "pendulum".into() });
        }
        if self.steps >= EPISODE_STEPS {
            return Err(EnvError::EpisodeOver { env: "pendulum".into() });
        }
        check_action("pendulum", 1, action)?;
        let u = action[0].clamp(-MAX_TORQUE, MAX_TORQUE);
        let angle = normalise_angle(self.theta);
        let cost = angle * angle + 0.1 * self.theta_dot * self.theta_dot + 0.001 * u * u;
        self.theta_dot =
            (self.theta_dot + (1.5 * G * self.theta.sin() + 3.0 * u) * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta += self.theta_dot * DT;
        self.steps += 1;
        self.observe();
        Ok(StepOutcome {
            reward: -cost,
            terminated: false,
            truncated: self.steps >= EPISODE_STEPS,
            components: RewardComponents { forward: -cost, ..RewardComponents::default() },
        })
    }

    fn observation(&self) -> &[f64] {
        &self.observation
    }

    fn fork(&self) -> Option<Box<dyn Env + Send>> {
        Some(Box::new(Self::new()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn hanging_still_at_the_bottom_costs_pi_squared_and_stays_there() {
        let mut env = Pendulum::new();
        env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        (env.theta, env.theta_dot) = (PI, 0.0);
        let outcome = env.step(&[0.0]).unwrap();
        assert!((outcome.reward + PI * PI).abs() < 1e-9, "{}", outcome.reward);
        assert!(env.theta_dot.abs() < 1e-12 && (env.theta - PI).abs() < 1e-12);
    }

    #[test]
    fn episodes_last_200_steps() {
        let mut env = Pendulum::new();
        env.reset(&mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        for step in 1..=200 {
            assert_eq!(env.step(&[1.0]).unwrap().truncated, step == 200);
        }
        assert!(env.step(&[1.0]).is_err());
    }
}
