//! The two layer norms of spec/ALGORITHMS.md §1.3, over the feature dimension of each
//! sample (each column), with learned gain γ (starts at 1) and bias β (starts at 0).
//!
//! * LN-ERL (ERL's own): `y = γ ⊙ (x − mean) / (std + 1e-6) + β`, unbiased (n − 1) std.
//! * LN-STD (PyTorch's `nn.LayerNorm`, used by CERL): `y = γ ⊙ (x − mean) / √(var + 1e-5) + β`,
//!   biased variance.
//!
//! Backward, with `g = γ ⊙ dL/dy` and `x̂` the normalised input of one sample:
//! `dL/dx = s⁻¹ · (g − mean(g) − x̂ · k · Σᵢ gᵢ x̂ᵢ)`, where `s` is the divisor
//! (std + 1e-6, or √(var + 1e-5)) and `k = 1/n` for LN-STD, `k = s / ((n − 1)·std)` for
//! LN-ERL (whose divisor adds ε outside the square root).

use serde::{Deserialize, Serialize};

use super::Float;

/// Which normalisation follows a linear layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Norm {
    None,
    /// LN-ERL.
    Erl,
    /// LN-STD.
    Std,
}

/// What a normalised column needs for its backward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ColumnStats<T> {
    pub inv_divisor: T,
    pub k: T,
}

impl Norm {
    /// Normalises `column` in place to x̂ and returns what the backward pass needs.
    pub(super) fn normalise<T: Float>(self, column: &mut [T]) -> ColumnStats<T> {
        let n = T::lit(column.len() as f64);
        let mean = column.iter().fold(T::zero(), |a, &x| a + x) / n;
        let squares = column.iter().fold(T::zero(), |a, &x| a + (x - mean) * (x - mean));
        let (divisor, k) = match self {
            Self::None => return ColumnStats { inv_divisor: T::one(), k: T::zero() },
            Self::Erl => {
                let std = (squares / (n - T::one())).sqrt();
                let divisor = std + T::lit(1e-6);
                // A constant column has std = 0: the variance term contributes nothing.
                let k = if std > T::zero() { divisor / ((n - T::one()) * std) } else { T::zero() };
                (divisor, k)
            }
            Self::Std => ((squares / n + T::lit(1e-5)).sqrt(), T::one() / n),
        };
        let inv_divisor = T::one() / divisor;
        for x in column.iter_mut() {
            *x = (*x - mean) * inv_divisor;
        }
        ColumnStats { inv_divisor, k }
    }

    /// Turns `g = γ ⊙ dL/dy` (in `grad`) into `dL/dx` in place, for one column.
    pub(super) fn backward<T: Float>(stats: ColumnStats<T>, normalised: &[T], grad: &mut [T]) {
        let n = T::lit(grad.len() as f64);
        let mean_g = grad.iter().fold(T::zero(), |a, &g| a + g) / n;
        let dot = grad.iter().zip(normalised).fold(T::zero(), |a, (&g, &x)| a + g * x);
        for (g, &x) in grad.iter_mut().zip(normalised) {
            *g = stats.inv_divisor * (*g - mean_g - x * stats.k * dot);
        }
    }
}
