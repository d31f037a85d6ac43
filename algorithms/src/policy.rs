//! A trained agent's deterministic policy (ALGORITHM.md §8) as a value of its own: the
//! networks it chains and how their output becomes an action. It is what a cell saves at its
//! end and what `c2hrl eval` reloads, and it computes exactly what the agent's own
//! `policy_action` computes, operation for operation (tested for every agent), so that a
//! reloaded policy reproduces the agent's evaluation returns to the bit.

use serde::{Deserialize, Serialize};

use crate::env::ActionBounds;
use crate::nn::Mlp;

/// The policy: `networks` applied in order to the observation (in f32), then `map`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeterministicPolicy {
    /// The agent that produced it (`td3`, `sac`, `ea`), for errors and file headers.
    pub agent: String,
    /// Applied in order; the last one's output is y. One network for TD3 and the EA; SAC's
    /// trunk, then its mean head.
    pub networks: Vec<Mlp<f32>>,
    pub map: ActionMap,
}

/// How the last network's output y becomes an action in environment units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ActionMap {
    /// TD3: a = scale·y, the product taken in f32 (Fujimoto's `max_action · tanh`), then, for
    /// CERL's TD3 (whose actor works in [0, 1]), mapped affinely onto `[low, high]`.
    Scaled { scale: f32, onto: Option<ActionBounds> },
    /// SAC's mode: a = max_action·tanh(y) in f64 (m·tanh(μ)).
    Tanh { max_action: f64 },
    /// The EA's actors (D-36): a = low + u·(high − low), with u = (y + 1)/2 for ERL's
    /// symmetric actors and u = y for CERL's, whose outputs are already in [0, 1].
    Affine { bounds: ActionBounds, symmetric_output: bool },
}

/// Buffers [`DeterministicPolicy::act`] reuses between steps.
#[derive(Debug, Default)]
pub struct PolicyScratch {
    obs: Vec<f32>,
    layers: Vec<Vec<Vec<f32>>>,
}

/// A deterministic policy's action was not finite (its weights or its input were).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the policy produced a non-finite action ({value})")]
pub struct NonFiniteAction {
    pub value: f64,
}

impl DeterministicPolicy {
    /// The observation size it expects.
    #[must_use]
    pub fn observation_dim(&self) -> usize {
        self.networks.first().map_or(0, Mlp::input_dim)
    }

    /// The action size it produces.
    #[must_use]
    pub fn action_dim(&self) -> usize {
        self.networks.last().map_or(0, Mlp::output_dim)
    }

    /// The action for `obs`, into `action`; a non-finite action is an error, as in training.
    pub fn act(
        &self,
        obs: &[f64],
        action: &mut [f64],
        scratch: &mut PolicyScratch,
    ) -> Result<(), NonFiniteAction> {
        self.write_action(obs, action, scratch);
        if let Some(&value) = action.iter().find(|a| !a.is_finite()) {
            return Err(NonFiniteAction { value });
        }
        Ok(())
    }

    /// The action for `obs`, into `action`, finite or not: for callers that check it
    /// themselves (episodes side by side report the step it failed at).
    pub fn write_action(&self, obs: &[f64], action: &mut [f64], scratch: &mut PolicyScratch) {
        scratch.obs.clear();
        scratch.obs.extend(obs.iter().map(|&o| o as f32));
        scratch.layers.resize_with(self.networks.len(), Vec::new);
        let mut input = scratch.obs.as_slice();
        for (network, buffers) in self.networks.iter().zip(&mut scratch.layers) {
            input = network.forward_one(input, buffers);
        }
        self.map.apply(input, action);
    }
}

impl ActionMap {
    /// The action for the last network's output `y`.
    pub fn apply(&self, y: &[f32], action: &mut [f64]) {
        match self {
            Self::Scaled { scale, onto } => {
                for (a, &u) in action.iter_mut().zip(y) {
                    *a = f64::from(scale * u);
                }
                if let Some(bounds) = onto {
                    for (a, (lo, hi)) in action.iter_mut().zip(bounds.low.iter().zip(&bounds.high)) {
                        *a = lo + *a * (hi - lo);
                    }
                }
            }
            Self::Tanh { max_action } => {
                for (a, &mu) in action.iter_mut().zip(y) {
                    *a = max_action * f64::from(mu).tanh();
                }
            }
            Self::Affine { bounds, symmetric_output } => {
                for ((a, &v), (lo, hi)) in action.iter_mut().zip(y).zip(bounds.low.iter().zip(&bounds.high)) {
                    let v = f64::from(v);
                    let unit = if *symmetric_output { (v + 1.0) * 0.5 } else { v };
                    *a = lo + unit * (hi - lo);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::Rng;

    use super::*;
    use crate::agents::ea::{Ea, EaConfig};
    use crate::agents::{AgentStreams, Learner, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
    use crate::seeding::stream;

    /// The stand-alone policy computes each agent's own evaluation action bit for bit, on
    /// observations that reach every part of the action range.
    fn same_actions(agent: &mut dyn FnMut(&[f64], &mut [f64]), policy: &DeterministicPolicy) {
        let mut rng = stream(7, "observations");
        let mut scratch = PolicyScratch::default();
        for _ in 0..200 {
            let obs: Vec<f64> = (0..policy.observation_dim()).map(|_| rng.random_range(-5.0..5.0)).collect();
            let (mut expected, mut got) = (vec![0.0; policy.action_dim()], vec![0.0; policy.action_dim()]);
            agent(&obs, &mut expected);
            policy.act(&obs, &mut got, &mut scratch).unwrap();
            let bits = |a: &[f64]| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&expected), "{} at {obs:?}", policy.agent);
        }
    }

    fn bounds() -> ActionBounds {
        ActionBounds { low: vec![-0.4, -1.0, -2.0], high: vec![0.4, 1.0, 2.0] }
    }

    #[test]
    fn every_agent_s_policy_acts_as_the_agent_evaluates() {
        let td3s = [Td3Config::preset(Td3Preset::Paper2018, "hopper"), Td3Config::cerl(0.99)];
        for config in td3s {
            let mut td3 = Td3::new(config, 5, bounds(), AgentStreams::new(1, "td3"));
            let policy = td3.deterministic_policy();
            same_actions(&mut |o, a| td3.policy_action(o, a).unwrap(), &policy);
        }
        for preset in [SacPreset::Spinup2018, SacPreset::Spinup2020] {
            let mut sac = Sac::new(SacConfig::preset(preset), 5, bounds(), AgentStreams::new(2, "sac"));
            let policy = sac.deterministic_policy();
            same_actions(&mut |o, a| sac.policy_action(o, a).unwrap(), &policy);
        }
        for config in [EaConfig::for_task("hopper"), EaConfig::cerl()] {
            let mut ea = Ea::new(config, 5, bounds(), &mut stream(3, "init"), stream(3, "operators"));
            let policy = ea.deterministic_policy();
            same_actions(&mut |o, a| ea.policy_action(o, a).unwrap(), &policy);
        }
    }

    #[test]
    fn a_non_finite_action_is_an_error() {
        let td3 = Td3::new(Td3Config::cerl(0.99), 5, bounds(), AgentStreams::new(1, "td3"));
        let policy = td3.deterministic_policy();
        let mut action = vec![0.0; 3];
        let error = policy.act(&[f64::NAN; 5], &mut action, &mut PolicyScratch::default()).unwrap_err();
        assert!(error.value.is_nan(), "{error}");
    }
}
