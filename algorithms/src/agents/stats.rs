//! What a learner's gradient updates measured, for the training diagnostics: sums over a
//! window of updates (so that windows add up and a resumed run sums the same), with the
//! counts to average them by. Computing them reads values the update computes anyway; the
//! updates themselves are unchanged.

use serde::{Deserialize, Serialize};

/// Sums over the gradient iterations of one window.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    /// Gradient iterations (critic updates).
    pub updates: u64,
    /// Σ critic loss: TD3 the two heads' mean squared TD errors added; SAC its Q losses
    /// (and, for spinup2018, the V loss) as its reference sums them.
    pub critic_loss: f64,
    /// Σ of the batch mean of Q1(s, a) on the replayed actions, and of the target y.
    pub q: f64,
    pub target: f64,
    /// Actor (policy) updates, and Σ of their loss.
    pub actor_updates: u64,
    pub actor_loss: f64,
    /// SAC: updates that measured the entropy, Σ of the batch mean of −log π(ã|s) for the
    /// policy's fresh actions ã (an entropy estimate), and Σ of α (fixed in both presets).
    pub entropy_updates: u64,
    pub entropy: f64,
    pub alpha: f64,
}

impl UpdateStats {
    /// The mean of a summed quantity over `count` updates (`None` for none).
    #[must_use]
    pub fn mean(sum: f64, count: u64) -> Option<f64> {
        (count > 0).then(|| sum / count as f64)
    }

    /// Records one critic update.
    pub fn critic(&mut self, loss: f64, q: f64, target: f64) {
        self.updates += 1;
        self.critic_loss += loss;
        self.q += q;
        self.target += target;
    }

    /// Records one update's entropy estimate and temperature (SAC).
    pub fn entropy(&mut self, entropy: f64, alpha: f64) {
        self.entropy_updates += 1;
        self.entropy += entropy;
        self.alpha += alpha;
    }

    /// Records one actor update.
    pub fn actor(&mut self, loss: f64) {
        self.actor_updates += 1;
        self.actor_loss += loss;
    }
}

/// The mean of `values` in f64 (0 for none).
pub fn mean_of(values: impl ExactSizeIterator<Item = f32>) -> f64 {
    let n = values.len();
    values.map(f64::from).sum::<f64>() / n.max(1) as f64
}
