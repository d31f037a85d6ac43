//! Transitions a method holds until it decides where they go: C2HRL's episode until the HM
//! decision (§7.11), CERL's generation until after its training (§6.6). Stored as the replay
//! memory stores them, f32 with each observation once (an episode's `s'` is the next `s`), so
//! a checkpoint taken mid-episode carries them at their information content.

use serde::{Deserialize, Serialize};

use crate::replay::ReplayMemory;

/// Transitions in arrival order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Trajectory {
    obs_dim: usize,
    action_dim: usize,
    /// Observation frames, `obs_dim` each; transition i goes from frame `starts[i]` to the next.
    frames: Vec<f32>,
    starts: Vec<usize>,
    actions: Vec<f32>,
    rewards: Vec<f64>,
    terminals: Vec<bool>,
}

impl Trajectory {
    pub fn new(obs_dim: usize, action_dim: usize) -> Self {
        Self { obs_dim, action_dim, ..Self::default() }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    fn frame(&self, index: usize) -> &[f32] {
        &self.frames[index * self.obs_dim..(index + 1) * self.obs_dim]
    }

    fn frames(&self) -> usize {
        self.frames.len() / self.obs_dim.max(1)
    }

    /// Appends `(s, a, r, s', d)`; `s` reuses the last frame when it is that frame, bit for bit.
    pub fn push(&mut self, obs: &[f64], action: &[f64], reward: f64, next_obs: &[f64], terminal: bool) {
        let continues = self.frames() > 0
            && self
                .frame(self.frames() - 1)
                .iter()
                .zip(obs)
                .all(|(&f, &o)| f.to_bits() == (o as f32).to_bits());
        if !continues {
            self.frames.extend(obs.iter().map(|&o| o as f32));
        }
        self.starts.push(self.frames() - 1);
        self.frames.extend(next_obs.iter().map(|&o| o as f32));
        self.actions.extend(action.iter().map(|&a| a as f32));
        self.rewards.push(reward);
        self.terminals.push(terminal);
    }

    /// Pushes every transition into `memory`, in order.
    pub fn push_into(&self, memory: &mut ReplayMemory) {
        for (i, &start) in self.starts.iter().enumerate() {
            let action = &self.actions[i * self.action_dim..(i + 1) * self.action_dim];
            memory.push(self.frame(start), action, self.rewards[i], self.frame(start + 1), self.terminals[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A staged trajectory lands in a memory exactly as pushing the steps directly would.
    #[test]
    fn staging_then_pushing_equals_pushing_directly() {
        let steps: Vec<([f64; 2], f64, [f64; 2], bool)> = vec![
            ([0.1, 0.2], 1.0, [0.3, 0.4], false),
            ([0.3, 0.4], 2.0, [0.5, 0.6], true),
            ([9.0, 9.5], 3.0, [0.7, 0.8], false), // a new episode
        ];
        let (mut direct, mut staged) = (ReplayMemory::new(2, 1, 10), ReplayMemory::new(2, 1, 10));
        let mut trajectory = Trajectory::new(2, 1);
        for (obs, reward, next, terminal) in &steps {
            direct.push(obs, &[0.5], *reward, next, *terminal);
            trajectory.push(obs, &[0.5], *reward, next, *terminal);
        }
        assert_eq!(trajectory.len(), 3);
        assert_eq!(trajectory.frames(), 5, "observations stored once within an episode");
        trajectory.push_into(&mut staged);
        assert_eq!(staged, direct);
    }
}
