//! Element-wise activations. Each derivative is written in terms of the activation's
//! *output*, so the backward pass needs only what the forward pass already stored.

use serde::{Deserialize, Serialize};

use super::Float;
use super::elementwise::{columns_with, zip_with};

/// An element-wise non-linearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Identity,
    Relu,
    Tanh,
    /// ELU with α = 1 (PyTorch's default).
    Elu,
    /// Logistic sigmoid 1/(1 + e^(−z)) (CERL's actor output, in [0, 1]).
    Sigmoid,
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
                    z.exp_of() - T::one()
                }
            }
            Self::Sigmoid => T::one() / (T::one() + (-z).exp_of()),
        }
    }

    /// `values[i] = apply(values[i] + bias[i mod n])` over a column-major matrix with
    /// columns of `bias.len()` rows. The match is outside the loops so that each variant's
    /// loop vectorises (a match per element costs more than the arithmetic).
    pub fn apply_with_bias<T: Float>(self, values: &mut [T], bias: &[T]) {
        match self {
            Self::Relu => columns_with(values, bias, |v, b| {
                let z = v + b;
                if z > T::zero() { z } else { T::zero() }
            }),
            Self::Tanh => columns_with(values, bias, |v, b| self.apply(v + b)),
            Self::Identity | Self::Elu | Self::Sigmoid => {
                columns_with(values, bias, |v, b| v + b);
                self.apply_in_place(values);
            }
        }
    }

    /// `values[i] = apply(values[i])`, with the match outside the loop.
    pub fn apply_in_place<T: Float>(self, values: &mut [T]) {
        match self {
            Self::Identity => {}
            Self::Relu => values.iter_mut().for_each(|v| *v = if *v > T::zero() { *v } else { T::zero() }),
            Self::Tanh => values.iter_mut().for_each(|v| *v = self.apply(*v)),
            Self::Elu => T::elu_in_place(values),
            Self::Sigmoid => T::sigmoid_in_place(values),
        }
    }

    /// `grad[i] *= dy/dz` at `y = output[i]`, with the match outside the loop.
    pub fn backpropagate<T: Float>(self, grad: &mut [T], output: &[T]) {
        match self {
            Self::Identity => {}
            Self::Relu => zip_with(grad, output, |g, y| if y > T::zero() { g } else { T::zero() }),
            Self::Tanh => zip_with(grad, output, |g, y| g * (T::one() - y * y)),
            // y > 0 ⇔ z > 0; otherwise y = eᶻ − 1, so dy/dz = eᶻ = y + 1.
            Self::Elu => {
                let derivative = |y: T| if y > T::zero() { T::one() } else { y + T::one() };
                zip_with(grad, output, |g, y| g * derivative(y));
            }
            Self::Sigmoid => zip_with(grad, output, |g, y| g * (y * (T::one() - y))),
        }
    }
}
