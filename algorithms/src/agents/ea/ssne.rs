//! SSNE's variation operators, in ERL's version (§5.5–5.6) and CERL's (§6.5).
//!
//! Both act on a network's parameter tensors as PyTorch lays them out: a weight matrix has
//! one row per output unit; biases and layer-norm gains/shifts are vectors.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::EaConfig;
use crate::nn::{Mlp, Tensor, TensorKind};

/// Which SSNE (`ea.variant`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SsneVariant {
    /// ERL @ 14d04a1 (the C2HRL EA agent).
    Erl,
    /// CERL @ 3f6909f (its population).
    Cerl,
}

/// Copies `indices` of one tensor from `b` into `a` or the other way round, ½/½.
fn exchange(a: &mut Mlp<f32>, b: &mut Mlp<f32>, indices: impl Iterator<Item = usize>, into_a: bool) {
    for index in indices {
        if into_a {
            a.params_mut()[index] = b.params()[index];
        } else {
            b.params_mut()[index] = a.params()[index];
        }
    }
}

fn row(tensor: Tensor, r: usize) -> impl Iterator<Item = usize> {
    (0..tensor.cols).map(move |c| tensor.index(r, c))
}

/// Crossover of two individuals in place.
pub(crate) fn crossover(variant: SsneVariant, a: &mut Mlp<f32>, b: &mut Mlp<f32>, rng: &mut ChaCha8Rng) {
    for tensor in a.tensors() {
        match (variant, tensor.kind) {
            // ERL: K ∈ {0, …, 2R−1} row copies of a matrix; K ∈ {0, …, R−1} element copies of a vector.
            (SsneVariant::Erl, TensorKind::Weight) => {
                for _ in 0..rng.random_range(0..2 * tensor.rows) {
                    let r = rng.random_range(0..tensor.rows);
                    exchange(a, b, row(tensor, r), rng.random::<f64>() < 0.5);
                }
            }
            (SsneVariant::Erl, _) => {
                for _ in 0..rng.random_range(0..tensor.len()) {
                    let e = tensor.offset + rng.random_range(0..tensor.len());
                    exchange(a, b, std::iter::once(e), rng.random::<f64>() < 0.5);
                }
            }
            // CERL: K ∈ {0, …, ⌊0.3R⌋} row copies of a matrix; a vector copies one element
            // with probability 0.2.
            (SsneVariant::Cerl, TensorKind::Weight) => {
                for _ in 0..rng.random_range(0..=(0.3 * tensor.rows as f64).floor() as usize) {
                    let r = rng.random_range(0..tensor.rows);
                    exchange(a, b, row(tensor, r), rng.random::<f64>() < 0.5);
                }
            }
            (SsneVariant::Cerl, _) => {
                if rng.random::<f64>() < 0.2 {
                    let e = tensor.offset + rng.random_range(0..tensor.len());
                    exchange(a, b, std::iter::once(e), rng.random::<f64>() < 0.5);
                }
            }
        }
    }
}

/// Mutation of one individual in place. ERL mutates weight matrices only; CERL every
/// tensor, vectors with a 25× smaller probability, and resets matrices to N(0, 0.1²).
pub(crate) fn mutate(config: &EaConfig, net: &mut Mlp<f32>, rng: &mut ChaCha8Rng) {
    let (limit, strength, super_strength) =
        (config.weight_limit as f32, config.mut_strength as f32, config.super_mut_strength as f32);
    let (super_prob, reset_until) = (config.super_mut_prob, config.super_mut_prob + config.reset_prob);
    for tensor in net.tensors() {
        let matrix = tensor.kind == TensorKind::Weight;
        if config.variant == SsneVariant::Erl && !matrix {
            continue;
        }
        let q: f64 = rng.random_range(0.0..2.0);
        let probability = if matrix { q.min(1.0) } else { (0.04 * q).min(1.0) };
        if rng.random::<f64>() >= probability {
            continue;
        }
        let bound = (config.mut_frac * tensor.len() as f64).ceil() as usize;
        let mutations = match config.variant {
            SsneVariant::Erl if bound == 0 => 0,
            SsneVariant::Erl => rng.random_range(0..bound),
            SsneVariant::Cerl => rng.random_range(0..=bound),
        };
        let reset_scale = if config.variant == SsneVariant::Cerl && matrix { 0.1 } else { 1.0 };
        for _ in 0..mutations {
            let index = tensor.index(rng.random_range(0..tensor.rows), rng.random_range(0..tensor.cols));
            let w = &mut net.params_mut()[index];
            let u: f64 = rng.random();
            let noise: f32 = rng.sample(StandardNormal);
            *w = if u < super_prob {
                *w + noise * super_strength * *w
            } else if u < reset_until {
                reset_scale * noise
            } else {
                *w + noise * strength * *w
            };
            *w = w.clamp(-limit, limit);
        }
    }
}
