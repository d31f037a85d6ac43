//! Adam (Kingma & Ba), in PyTorch's formulation: β1 = 0.9, β2 = 0.999, ε = 1e-8, no weight
//! decay (ALGORITHM.md §1.5).

use serde::{Deserialize, Serialize};

use super::Float;

/// Adam's state for one parameter vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam<T> {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// First and second moment estimates.
    m: Vec<T>,
    v: Vec<T>,
    /// Steps taken.
    t: u64,
}

impl<T: Float> Adam<T> {
    /// Adam with the spec's defaults for `n` parameters.
    #[must_use]
    pub fn new(n: usize, lr: f64) -> Self {
        Self { lr, beta1: 0.9, beta2: 0.999, eps: 1e-8, m: vec![T::zero(); n], v: vec![T::zero(); n], t: 0 }
    }

    /// Steps taken so far.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// One descent step: `p ← p − lr/(1−β1ᵗ) · m / (√v/√(1−β2ᵗ) + ε)`.
    ///
    /// # Panics
    /// If `params` or `grads` is not the size this optimiser was made for.
    pub fn step(&mut self, params: &mut [T], grads: &[T]) {
        assert_eq!(params.len(), self.m.len(), "adam: parameter count changed");
        assert_eq!(grads.len(), self.m.len(), "adam: gradient of the wrong size");
        self.t += 1;
        let t = i32::try_from(self.t).unwrap_or(i32::MAX);
        let (b1, b2) = (T::lit(self.beta1), T::lit(self.beta2));
        let (one_minus_b1, one_minus_b2) = (T::one() - b1, T::one() - b2);
        let step_size = T::lit(self.lr / (1.0 - self.beta1.powi(t)));
        let inv_sqrt_bias2 = T::lit(1.0 / (1.0 - self.beta2.powi(t)).sqrt());
        let constants = StepConstants {
            b1,
            b2,
            one_minus_b1,
            one_minus_b2,
            step_size,
            inv_sqrt_bias2,
            eps: T::lit(self.eps),
            tiny: T::smallest_normal(),
        };
        update(params, grads, &mut self.m, &mut self.v, &constants);
    }
}

/// What one step's element-wise update needs, computed once per step.
struct StepConstants<T> {
    b1: T,
    b2: T,
    one_minus_b1: T,
    one_minus_b2: T,
    step_size: T,
    inv_sqrt_bias2: T,
    eps: T,
    tiny: T,
}

/// The element-wise update. It is bound by the division and square root per parameter, so
/// an AVX-512 copy (sixteen lanes) or an AVX2 copy (eight instead of SSE's four) is chosen at
/// run time where the CPU has it; every copy does the same IEEE operations in the same order,
/// hence the same bits.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn update<T: Float>(params: &mut [T], grads: &[T], m: &mut [T], v: &mut [T], c: &StepConstants<T>) {
    for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(m).zip(v) {
        *m = flush_subnormal(c.b1 * *m + c.one_minus_b1 * g, c.tiny);
        *v = flush_subnormal(c.b2 * *v + c.one_minus_b2 * g * g, c.tiny);
        *p -= c.step_size * *m / (v.sqrt() * c.inv_sqrt_bias2 + c.eps);
    }
}

/// Deviation from PyTorch: moment estimates below the smallest normal float are set to 0.
/// A parameter whose gradient stays 0 (a dead ReLU unit) has m decaying by β1 per step into
/// the subnormal range within about 800 steps, and x86 arithmetic on subnormals is about
/// 100× slower: without this, Adam took 40% of a TD3 update. The parameter change it
/// drops is below lr · 1e-38 / ε ≈ 1e-33.
#[allow(clippy::inline_always, reason = "it must inline into the vector copies of `update`")]
#[inline(always)]
fn flush_subnormal<T: Float>(x: T, tiny: T) -> T {
    if x.abs() < tiny { T::zero() } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_step_moves_each_parameter_by_about_lr_against_its_gradient_sign() {
        // After one step m̂ = g and v̂ = g², so the update is lr·g/(|g| + ε).
        let mut adam = Adam::<f64>::new(3, 0.1);
        let mut params = vec![1.0, 1.0, 1.0];
        adam.step(&mut params, &[2.0, -0.5, 0.0]);
        assert!((params[0] - 0.9).abs() < 1e-7);
        assert!((params[1] - 1.1).abs() < 1e-7);
        assert_eq!(params[2], 1.0);
        assert_eq!(adam.steps(), 1);
    }

    #[test]
    fn moments_of_a_zero_gradient_decay_to_exactly_zero_instead_of_subnormals() {
        let mut adam = Adam::<f32>::new(1, 1e-3);
        let mut params = vec![0.5_f32];
        adam.step(&mut params, &[1e-3]);
        for _ in 0..2_000 {
            adam.step(&mut params, &[0.0]);
        }
        assert_eq!(adam.m[0], 0.0);
        assert!(adam.v[0] == 0.0 || adam.v[0].is_normal());
    }

    #[test]
    fn adam_minimises_a_quadratic() {
        let mut adam = Adam::<f64>::new(2, 0.05);
        let mut x = vec![3.0, -2.0];
        for _ in 0..2000 {
            let grads = [2.0 * (x[0] - 1.0), 2.0 * (x[1] + 0.5)];
            adam.step(&mut x, &grads);
        }
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] + 0.5).abs() < 1e-3, "{x:?}");
    }
}
