//! Weight initialisation schemes (ALGORITHM.md §1.4).

use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// How a linear layer's weights and biases are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// INIT-TORCH, PyTorch's `nn.Linear` default: W, b ~ U(−1/√f_in, 1/√f_in).
    Torch,
    /// INIT-GLOROT, TF1's dense default: W ~ U(±√(6/(f_in+f_out))), b = 0.
    Glorot,
    /// INIT-KAIMING-CERL: W ~ U(±√(6/f_in)), b = 0.01.
    KaimingCerl,
}

impl Init {
    /// Fills `weights` (f_out × f_in, any order) and `bias` (f_out).
    pub fn fill(
        self,
        fan_in: usize,
        fan_out: usize,
        weights: &mut [f64],
        bias: &mut [f64],
        rng: &mut dyn RngCore,
    ) {
        let (weight_bound, bias_value) = match self {
            Self::Torch => (1.0 / (fan_in as f64).sqrt(), None),
            Self::Glorot => ((6.0 / (fan_in + fan_out) as f64).sqrt(), Some(0.0)),
            Self::KaimingCerl => ((6.0 / fan_in as f64).sqrt(), Some(0.01)),
        };
        for w in weights.iter_mut() {
            *w = rng.random_range(-weight_bound..weight_bound);
        }
        for b in bias.iter_mut() {
            *b = bias_value.unwrap_or_else(|| rng.random_range(-weight_bound..weight_bound));
        }
    }
}
