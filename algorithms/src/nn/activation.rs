//! Element-wise activations. Each derivative is written in terms of the activation's
//! *output*, so the backward pass needs only what the forward pass already stored.

use serde::{Deserialize, Serialize};

use super::Float;

/// An element-wise non-linearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Identity,
    Relu,
    Tanh,
    /// ELU with α = 1 (PyTorch's default).
    Elu,
}

impl Activation {
    #[inline]
    pub fn apply<T: Float>(self, z: T) -> T {
        match self {
            Self::Identity => z,
            Self::Relu => {
                if z > T::zero() {
                    z
                } else {
                    T::zero()
                }
            }
            Self::Tanh => z.tanh(),
            Self::Elu => {
                if z > T::zero() {
                    z
                } else {
                    z.exp() - T::one()
                }
            }
        }
    }

    /// `dy/dz` given the output `y = apply(z)`.
    #[inline]
    pub fn derivative_from_output<T: Float>(self, y: T) -> T {
        match self {
            Self::Identity => T::one(),
            Self::Relu => {
                if y > T::zero() {
                    T::one()
                } else {
                    T::zero()
                }
            }
            Self::Tanh => T::one() - y * y,
            // y > 0 ⇔ z > 0; otherwise y = eᶻ − 1, so dy/dz = eᶻ = y + 1.
            Self::Elu => {
                if y > T::zero() {
                    T::one()
                } else {
                    y + T::one()
                }
            }
        }
    }
}
