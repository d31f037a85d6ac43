//! SAC's policy: a Gaussian over pre-squash actions u, squashed as a = m·tanh(u)
//! (ALGORITHM.md §4), with the reparameterised backward pass by hand.
//!
//! Per action dimension, from the heads' outputs (mean μ, raw log-std r) and noise ξ:
//! `log σ = map(r)`, `u = μ + σξ`, `a = m·tanh(u)`, and
//! `log π = Σ G − Σ S` with the Gaussian term `G = −½(σξ/(σ+ε))² − log σ − ½ log 2π` and the
//! squash correction `S = log(1 − tanh² u)` (spinup2018 writes it
//! `log(clip01(1 − tanh² u) + 1e-6)` with a straight-through clip and ε = 1e-8 in G; spinup2020
//! `2(log 2 − u − softplus(−2u))`, exact, with ε = 0). Gradients:
//! `∂ log π/∂μ = −S'(u)`, `∂ log π/∂ log σ = ∂G/∂ log σ − S'(u)·σξ`,
//! `∂a/∂μ = m(1 − tanh² u)`, `∂a/∂ log σ = m(1 − tanh² u)·σξ`.

use nalgebra::DMatrix;

use serde::{Deserialize, Serialize};

use crate::nn::Float;

/// How the raw log-std head output r becomes log σ (`sac.log_std`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogStd {
    /// `min + ½(max − min)(tanh(r) + 1)` (spinup2018).
    TanhRescale,
    /// `clamp(r, min, max)` (spinup2020).
    Clamp,
}

/// A [`LogStd`] rule with its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) enum LogStdMap {
    /// spinup2018: `min + ½(max − min)(tanh(r) + 1)`.
    TanhRescale { min: f64, max: f64 },
    /// spinup2020: `clamp(r, min, max)`.
    Clamp { min: f64, max: f64 },
}

/// The squash correction of log π, and the Gaussian ε with it (`sac.squash`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Squash {
    /// spinup2018: `log(clip01(1 − tanh²u) + 1e-6)`, ε = 1e-8 in the Gaussian term.
    Epsilon,
    /// spinup2020: `2(log 2 − u − softplus(−2u))`, no ε.
    Softplus,
}

const HALF_LOG_TWO_PI: f64 = 0.918_938_533_204_672_8;

impl LogStdMap {
    pub fn new(rule: LogStd, min: f64, max: f64) -> Self {
        match rule {
            LogStd::TanhRescale => Self::TanhRescale { min, max },
            LogStd::Clamp => Self::Clamp { min, max },
        }
    }

    /// `(log σ, d log σ / dr)`.
    pub fn apply<T: Float>(self, r: T) -> (T, T) {
        match self {
            Self::TanhRescale { min, max } => {
                let h = r.tanh();
                let half_range = T::lit(0.5 * (max - min));
                (T::lit(min) + half_range * (h + T::one()), half_range * (T::one() - h * h))
            }
            Self::Clamp { min, max } => {
                let (lo, hi) = (T::lit(min), T::lit(max));
                if r < lo {
                    (lo, T::zero())
                } else if r > hi {
                    (hi, T::zero())
                } else {
                    (r, T::one())
                }
            }
        }
    }
}

impl Squash {
    /// `(S(u), S'(u))` given u and t = tanh(u).
    fn correction<T: Float>(self, u: T, t: T) -> (T, T) {
        match self {
            Self::Epsilon => {
                let one_minus = T::one() - t * t;
                let clipped = one_minus.max(T::zero()).min(T::one());
                let denominator = clipped + T::lit(1e-6);
                // Straight-through clip: the gradient of the unclipped 1 − tanh²u.
                (denominator.ln(), -T::lit(2.0) * t * one_minus / denominator)
            }
            Self::Softplus => {
                let x = -T::lit(2.0) * u;
                // softplus(x) = max(x, 0) + log(1 + e^(−|x|)), stable for large |x|.
                let softplus = x.max(T::zero()) + (T::one() + (-x.abs()).exp()).ln();
                (T::lit(2.0) * (T::lit(std::f64::consts::LN_2) - u - softplus), -T::lit(2.0) * t)
            }
        }
    }

    fn epsilon<T: Float>(self) -> T {
        match self {
            Self::Epsilon => T::lit(1e-8),
            Self::Softplus => T::zero(),
        }
    }
}

/// A batch of samples and what their backward pass needs (A × B each, log π per column).
/// Scratch: every `sample` overwrites it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "T: Float")]
pub(crate) struct Samples<T: nalgebra::Scalar> {
    /// Actions m·tanh(u), environment units.
    #[serde(with = "crate::scratch::matrix")]
    pub actions: DMatrix<T>,
    #[serde(with = "crate::scratch::vec")]
    pub log_prob: Vec<T>,
    #[serde(with = "crate::scratch::matrix")]
    tanh_u: DMatrix<T>,
    #[serde(with = "crate::scratch::matrix")]
    sigma: DMatrix<T>,
    #[serde(with = "crate::scratch::matrix")]
    noise: DMatrix<T>,
    #[serde(with = "crate::scratch::matrix")]
    d_log_std_d_raw: DMatrix<T>,
    /// ∂ log π/∂μ and the part of ∂ log π/∂ log σ, per element.
    #[serde(with = "crate::scratch::matrix")]
    d_logp_d_mu: DMatrix<T>,
    #[serde(with = "crate::scratch::matrix")]
    d_logp_d_log_std: DMatrix<T>,
}

impl<T: Float> Samples<T> {
    pub fn new(action_dim: usize, batch: usize) -> Self {
        let zeros = || DMatrix::zeros(action_dim, batch);
        Self {
            actions: zeros(),
            log_prob: vec![T::zero(); batch],
            tanh_u: zeros(),
            sigma: zeros(),
            noise: zeros(),
            d_log_std_d_raw: zeros(),
            d_logp_d_mu: zeros(),
            d_logp_d_log_std: zeros(),
        }
    }

    /// Noise ξ to use for the next `sample` (fill it from an RNG first).
    pub fn noise_mut(&mut self) -> &mut DMatrix<T> {
        &mut self.noise
    }
}

/// The squashed Gaussian of one preset, with action scale m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct SquashedGaussian {
    pub log_std: LogStdMap,
    pub squash: Squash,
    pub max_action: f64,
}

impl SquashedGaussian {
    /// Samples `a = m·tanh(μ + σξ)` and log π for every column, with ξ from `out.noise`.
    pub fn sample<T: Float>(&self, mean: &DMatrix<T>, raw_log_std: &DMatrix<T>, out: &mut Samples<T>) {
        let m = T::lit(self.max_action);
        let eps = self.squash.epsilon::<T>();
        for j in 0..mean.ncols() {
            let mut log_prob = T::zero();
            for i in 0..mean.nrows() {
                let (log_std, d_log_std) = self.log_std.apply(raw_log_std[(i, j)]);
                let sigma = log_std.exp();
                let xi = out.noise[(i, j)];
                let u = mean[(i, j)] + sigma * xi;
                let t = u.tanh();
                let (s, ds) = self.squash.correction(u, t);
                let r = sigma * xi / (sigma + eps);
                log_prob += -T::lit(0.5) * r * r - log_std - T::lit(HALF_LOG_TWO_PI) - s;
                // ∂G/∂ log σ = σ·∂G/∂σ, with ∂r/∂σ = ξε/(σ+ε)².
                let d_gauss = -r * xi * eps * sigma / ((sigma + eps) * (sigma + eps)) - T::one();
                out.actions[(i, j)] = m * t;
                out.tanh_u[(i, j)] = t;
                out.sigma[(i, j)] = sigma;
                out.d_log_std_d_raw[(i, j)] = d_log_std;
                out.d_logp_d_mu[(i, j)] = -ds;
                out.d_logp_d_log_std[(i, j)] = d_gauss - ds * sigma * xi;
            }
            out.log_prob[j] = log_prob;
        }
    }

    /// From `dL/d log π` per column and `dL/da` per element, the gradients with respect to
    /// the heads' outputs: `d_mean` and `d_raw_log_std`.
    pub fn backward<T: Float>(
        &self,
        samples: &Samples<T>,
        d_log_prob: &[T],
        d_actions: &DMatrix<T>,
        d_mean: &mut DMatrix<T>,
        d_raw_log_std: &mut DMatrix<T>,
    ) {
        let m = T::lit(self.max_action);
        for j in 0..d_actions.ncols() {
            for i in 0..d_actions.nrows() {
                let t = samples.tanh_u[(i, j)];
                let d_u = d_actions[(i, j)] * m * (T::one() - t * t);
                let sigma_xi = samples.sigma[(i, j)] * samples.noise[(i, j)];
                d_mean[(i, j)] = d_log_prob[j] * samples.d_logp_d_mu[(i, j)] + d_u;
                let d_log_std = d_log_prob[j] * samples.d_logp_d_log_std[(i, j)] + d_u * sigma_xi;
                d_raw_log_std[(i, j)] = d_log_std * samples.d_log_std_d_raw[(i, j)];
            }
        }
    }

    /// The deterministic action m·tanh(μ).
    pub fn mode<T: Float>(&self, mean: T) -> T {
        T::lit(self.max_action) * mean.tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const PRESETS: [SquashedGaussian; 2] = [
        SquashedGaussian {
            log_std: LogStdMap::TanhRescale { min: -20.0, max: 2.0 },
            squash: Squash::Epsilon,
            max_action: 0.4,
        },
        SquashedGaussian {
            log_std: LogStdMap::Clamp { min: -20.0, max: 2.0 },
            squash: Squash::Softplus,
            max_action: 1.0,
        },
    ];

    /// L = Σ_j w_j log π_j + Σ c ⊙ a, as a function of the heads' outputs.
    fn loss(
        dist: &SquashedGaussian,
        mean: &DMatrix<f64>,
        raw: &DMatrix<f64>,
        noise: &DMatrix<f64>,
        w: &[f64],
        c: &DMatrix<f64>,
    ) -> f64 {
        let mut samples = Samples::new(mean.nrows(), mean.ncols());
        samples.noise_mut().copy_from(noise);
        dist.sample(mean, raw, &mut samples);
        samples.log_prob.iter().zip(w).map(|(l, w)| l * w).sum::<f64>()
            + samples.actions.component_mul(c).sum()
    }

    #[test]
    fn the_reparameterised_gradients_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (a, b) = (3, 4);
        for dist in PRESETS {
            let mean = DMatrix::from_fn(a, b, |_, _| rng.random_range(-1.5..1.5));
            let raw = DMatrix::from_fn(a, b, |_, _| rng.random_range(-1.5..1.5));
            let noise = DMatrix::from_fn(a, b, |_, _| rng.random_range(-2.0..2.0));
            let w: Vec<f64> = (0..b).map(|_| rng.random_range(-1.0..1.0)).collect();
            let c = DMatrix::from_fn(a, b, |_, _| rng.random_range(-1.0..1.0));
            let mut samples = Samples::new(a, b);
            samples.noise_mut().copy_from(&noise);
            dist.sample(&mean, &raw, &mut samples);
            let (mut d_mean, mut d_raw) = (DMatrix::zeros(a, b), DMatrix::zeros(a, b));
            dist.backward(&samples, &w, &c, &mut d_mean, &mut d_raw);
            let h = 1e-6;
            for k in 0..a * b {
                for (analytic, which) in [(d_mean[k], 0), (d_raw[k], 1)] {
                    let (mut plus, mut minus) = ((mean.clone(), raw.clone()), (mean.clone(), raw.clone()));
                    if which == 0 {
                        plus.0[k] += h;
                        minus.0[k] -= h;
                    } else {
                        plus.1[k] += h;
                        minus.1[k] -= h;
                    }
                    let numeric = (loss(&dist, &plus.0, &plus.1, &noise, &w, &c)
                        - loss(&dist, &minus.0, &minus.1, &noise, &w, &c))
                        / (2.0 * h);
                    let error = (analytic - numeric).abs() / analytic.abs().max(numeric.abs()).max(1e-4);
                    assert!(error < 1e-4, "{dist:?} element {k} head {which}: {analytic} vs {numeric}");
                }
            }
        }
    }

    /// Appendix A: the two corrections agree up to spinup2018's +1e-6 (u = 0.5: −0.24023).
    #[test]
    fn both_squash_corrections_give_log_one_minus_tanh_squared() {
        for u in [0.5_f64, -1.0, 3.0] {
            let t = u.tanh();
            let exact = (1.0 - t * t).ln();
            let (soft, _) = Squash::Softplus.correction(u, t);
            assert!((soft - exact).abs() < 1e-12, "{u}");
            let (eps, _) = Squash::Epsilon.correction(u, t);
            // log(x + 1e-6) − log x = log(1 + 1e-6/x) ≈ 1e-6/x (Appendix A: 1.0e-4 at |u| = 3).
            let expected_gap = (1.0 + 1e-6 / (1.0 - t * t)).ln();
            assert!(((eps - exact) - expected_gap).abs() < 1e-12, "{u}: {}", eps - exact);
        }
        let (at_half, _) = Squash::Softplus.correction(0.5, 0.5_f64.tanh());
        assert!((at_half - -0.240_23).abs() < 1e-5);
    }

    #[test]
    fn spinup2018_log_std_stays_in_its_range() {
        let map = LogStdMap::TanhRescale { min: -20.0, max: 2.0 };
        for r in [-100.0_f64, -1.0, 0.0, 1.0, 100.0] {
            let (log_std, _) = map.apply(r);
            assert!((-20.0..=2.0).contains(&log_std), "{r}: {log_std}");
        }
        assert_eq!(map.apply(0.0_f64).0, -9.0);
    }
}
