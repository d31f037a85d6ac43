//! SAC's policy network: the tanh-squashed Gaussian actor with its trunk, mean and
//! log-std heads, their forward and backward passes, tapes and optimisers (§4).

use nalgebra::{DMatrix, DMatrixView};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::agents::squashed_gaussian::{LogStdMap, Samples, SquashedGaussian};
use crate::nn::{Activation, Adam, Mlp, Norm, Tape};

use super::SacConfig;

/// The policy network: trunk and the two heads, with their tapes and optimisers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct GaussianPolicy {
    pub(super) trunk: Mlp<f32>,
    pub(super) mean: Mlp<f32>,
    pub(super) log_std: Mlp<f32>,
    pub(super) dist: SquashedGaussian,
    pub(super) opts: [Adam<f32>; 3],
    pub(super) tapes: [Tape<f32>; 3],
    #[serde(with = "crate::scratch::vecs")]
    pub(super) grads: [Vec<f32>; 3],
    pub(super) samples: Samples<f32>,
    #[serde(with = "crate::scratch::matrix")]
    pub(super) d_mean: DMatrix<f32>,
    #[serde(with = "crate::scratch::matrix")]
    pub(super) d_log_std: DMatrix<f32>,
    #[serde(with = "crate::scratch::matrix")]
    pub(super) d_trunk_from_log_std: DMatrix<f32>,
    #[serde(skip)]
    pub(super) scratch: [Vec<Vec<f32>>; 3],
}

impl GaussianPolicy {
    pub(super) fn new(
        config: &SacConfig,
        obs_dim: usize,
        action_dim: usize,
        max_action: f64,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Self {
        let (init, squash) = (config.init, config.squash);
        let log_std = LogStdMap::new(config.log_std, config.log_std_min, config.log_std_max);
        let sizes: Vec<usize> = std::iter::once(obs_dim).chain(config.hidden.iter().copied()).collect();
        let trunk = Mlp::with_sizes(&sizes, Activation::Relu, Norm::None, Activation::Relu, init, rng);
        let last = *sizes.last().expect("hidden sizes are not empty");
        let head = |rng: &mut rand_chacha::ChaCha8Rng| {
            Mlp::with_sizes(
                &[last, action_dim],
                Activation::Identity,
                Norm::None,
                Activation::Identity,
                init,
                rng,
            )
        };
        let (mean, log_std_head) = (head(rng), head(rng));
        let b = config.batch_size;
        Self {
            opts: [&trunk, &mean, &log_std_head].map(|n| Adam::new(n.params().len(), config.lr)),
            tapes: [trunk.tape(b), mean.tape(b), log_std_head.tape(b)],
            grads: [&trunk, &mean, &log_std_head].map(|n| vec![0.0; n.params().len()]),
            samples: Samples::new(action_dim, b),
            d_mean: DMatrix::zeros(action_dim, b),
            d_log_std: DMatrix::zeros(action_dim, b),
            d_trunk_from_log_std: DMatrix::zeros(last, b),
            scratch: [Vec::new(), Vec::new(), Vec::new()],
            dist: SquashedGaussian { log_std, squash, max_action },
            trunk,
            mean,
            log_std: log_std_head,
        }
    }

    /// Samples ã ~ π(·|obs) for the batch, with fresh noise from `rng`.
    pub(super) fn sample(&mut self, obs: DMatrixView<'_, f32>, rng: &mut impl Rng) -> &Samples<f32> {
        for xi in self.samples.noise_mut().iter_mut() {
            *xi = rng.sample(StandardNormal);
        }
        self.evaluate(obs)
    }

    /// ã and log π for the batch with the noise already drawn (the reparameterised sample).
    pub(super) fn evaluate(&mut self, obs: DMatrixView<'_, f32>) -> &Samples<f32> {
        let [trunk_tape, mean_tape, log_std_tape] = &mut self.tapes;
        self.trunk.forward(obs, trunk_tape);
        let hidden = trunk_tape.output().as_view();
        self.mean.forward(hidden, mean_tape);
        self.log_std.forward(hidden, log_std_tape);
        self.dist.sample(self.tapes[1].output(), self.tapes[2].output(), &mut self.samples);
        &self.samples
    }

    /// Gradients of a loss with `dL/d log π` and `dL/dã` for the last `evaluate`, into
    /// `grads` (trunk, mean head, log-std head).
    pub(super) fn gradients(
        &mut self,
        obs: DMatrixView<'_, f32>,
        d_log_prob: &[f32],
        d_actions: &DMatrix<f32>,
    ) {
        self.dist.backward(&self.samples, d_log_prob, d_actions, &mut self.d_mean, &mut self.d_log_std);
        self.mean.output_grad(&mut self.tapes[1]).copy_from(&self.d_mean);
        self.log_std.output_grad(&mut self.tapes[2]).copy_from(&self.d_log_std);
        let [trunk_tape, mean_tape, log_std_tape] = &mut self.tapes;
        let [trunk_grads, mean_grads, log_std_grads] = &mut self.grads;
        // The trunk's output gradient is the sum of both heads' input gradients.
        let mut d_hidden = std::mem::replace(trunk_tape.output_and_grad().1, DMatrix::zeros(0, 0));
        let hidden = trunk_tape.output().as_view();
        self.mean.backward(hidden, mean_tape, Some(mean_grads), Some(&mut d_hidden));
        self.log_std.backward(
            hidden,
            log_std_tape,
            Some(log_std_grads),
            Some(&mut self.d_trunk_from_log_std),
        );
        d_hidden += &self.d_trunk_from_log_std;
        *trunk_tape.output_and_grad().1 = d_hidden;
        self.trunk.backward(obs, trunk_tape, Some(trunk_grads), None);
    }

    /// One Adam step on the three networks with the last `gradients`.
    pub(super) fn step(&mut self) {
        for ((net, opt), grads) in [&mut self.trunk, &mut self.mean, &mut self.log_std]
            .into_iter()
            .zip(&mut self.opts)
            .zip(&self.grads)
        {
            opt.step(net.params_mut(), grads);
        }
    }

    /// One observation: the heads' outputs (mean, raw log-std).
    pub(super) fn heads_one(&mut self, obs: &[f32]) -> (&[f32], &[f32]) {
        let [trunk_scratch, mean_scratch, log_std_scratch] = &mut self.scratch;
        let hidden = self.trunk.forward_one(obs, trunk_scratch);
        let mean = self.mean.forward_one(hidden, mean_scratch);
        let raw = self.log_std.forward_one(hidden, log_std_scratch);
        (mean, raw)
    }

    pub(super) fn forward_flops(&self) -> f64 {
        (self.trunk.forward_flops_per_sample()
            + self.mean.forward_flops_per_sample()
            + self.log_std.forward_flops_per_sample()) as f64
    }
}
