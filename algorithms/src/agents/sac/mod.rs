//! Soft Actor-Critic as OpenAI SpinningUp implements it, ALGORITHM.md §4.
//!
//! Policy: trunk MLP[S, H1, H2] (ReLU after both layers), a linear mean head and a log-std
//! head, squashed Gaussian (see `squashed_gaussian`). α is fixed (no automatic tuning).
//!
//! | preset | hidden | init | critics | policy loss | schedule |
//! | --- | --- | --- | --- | --- | --- |
//! | `spinup2018` (default) | 400, 300 | Glorot | Q1, Q2, V, V_targ | α log π − Q1 | per episode |
//! | `spinup2020` | 256, 256 | Torch | Q1, Q2, Q1_targ, Q2_targ | α log π − min Q | 50 every 50 steps after 1,000 |
//!
//! Both: lr 1e-3, α = 0.2, batch 100, γ = 0.99, τ = 0.005, log σ ∈ [−20, 2], uniform warm-up
//! while the step index t ≤ 10,000. Sources: openai/spinningup @ 07bb739 (TF1, with V) and
//! @ 2092113 (PyTorch). Deviation from both: none in the update; SpinningUp's epochs and
//! test episodes are replaced by the harness's evaluation protocol (§8).

mod config;
mod policy;
#[cfg(test)]
mod tests;

use nalgebra::{DMatrix, DMatrixView};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::stats::{UpdateStats, mean_of};
use super::{
    AgentError, AgentStreams, BatchSource, Learner, TrainSchedule, ensure_finite, ensure_finite_action,
};
use crate::env::ActionBounds;
use crate::nn::{Activation, Adam, Init, Mlp, Norm, Tape, polyak_update};
use crate::replay::Batch;

pub use config::{LogStd, SacConfig, SacCritics, SacPreset, SacSchedule, Squash};
use policy::GaussianPolicy;
/// Critic networks with their optimisers, tapes and gradients.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Critic {
    net: Mlp<f32>,
    opt: Adam<f32>,
    #[serde(with = "crate::scratch::vec")]
    grads: Vec<f32>,
    /// Tape for the minibatch's own input, and for a policy action's input.
    data_tape: Tape<f32>,
    policy_tape: Tape<f32>,
}

impl Critic {
    fn new(inputs: usize, config: &SacConfig, init: Init, rng: &mut rand_chacha::ChaCha8Rng) -> Self {
        let sizes: Vec<usize> =
            std::iter::once(inputs).chain(config.hidden.iter().copied()).chain([1]).collect();
        let net = Mlp::with_sizes(&sizes, Activation::Relu, Norm::None, Activation::Identity, init, rng);
        let b = config.batch_size;
        Self {
            opt: Adam::new(net.params().len(), config.lr),
            grads: vec![0.0; net.params().len()],
            data_tape: net.tape(b),
            policy_tape: net.tape(b),
            net,
        }
    }

    /// Regression step towards `targets`: loss `weight · mean(q − y)²` (returns it), gradients only.
    fn regression_grads(&mut self, input: DMatrixView<'_, f32>, targets: &[f32], weight: f32) -> f64 {
        self.net.forward(input, &mut self.data_tape);
        let (q, d) = self.data_tape.output_and_grad();
        let inv_b = 1.0 / targets.len() as f32;
        let mut loss = 0.0;
        for (j, &y) in targets.iter().enumerate() {
            let error = q[(0, j)] - y;
            loss += f64::from(weight * error * error * inv_b);
            d[(0, j)] = 2.0 * weight * error * inv_b;
        }
        self.net.backward(input, &mut self.data_tape, Some(&mut self.grads), None);
        loss
    }

    fn step(&mut self) {
        self.opt.step(self.net.params_mut(), &self.grads);
    }
}

/// A SAC agent; serialises like [`crate::agents::Td3`] (scratch as shapes only).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sac {
    config: SacConfig,
    bounds: ActionBounds,
    obs_dim: usize,
    action_dim: usize,
    policy: GaussianPolicy,
    q1: Critic,
    q2: Critic,
    /// spinup2018: V and its target; spinup2020: target copies of Q1 and Q2.
    v: Option<Critic>,
    targets: Vec<Mlp<f32>>,
    target_tapes: Vec<Tape<f32>>,
    streams: AgentStreams,
    env_steps: usize,
    iterations: u64,
    /// What the updates measured since the diagnostics last took it.
    stats: UpdateStats,
    batch: Batch,
    #[serde(with = "crate::scratch::matrix")]
    policy_obs_action: DMatrix<f32>,
    #[serde(with = "crate::scratch::matrix")]
    d_obs_action: DMatrix<f32>,
    #[serde(with = "crate::scratch::matrix")]
    d_obs_action_2: DMatrix<f32>,
    #[serde(with = "crate::scratch::matrix")]
    d_actions: DMatrix<f32>,
    #[serde(with = "crate::scratch::vec")]
    d_log_prob: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    y: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    y_v: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    obs32: Vec<f32>,
}

impl Sac {
    #[must_use]
    pub fn new(config: SacConfig, obs_dim: usize, bounds: ActionBounds, mut streams: AgentStreams) -> Self {
        let action_dim = bounds.low.len();
        let rng = &mut streams.init;
        let init = config.init;
        let policy = GaussianPolicy::new(&config, obs_dim, action_dim, bounds.max_abs(), rng);
        let q1 = Critic::new(obs_dim + action_dim, &config, init, rng);
        let q2 = Critic::new(obs_dim + action_dim, &config, init, rng);
        let (v, targets) = match config.critics {
            SacCritics::ValueNetwork => {
                let v = Critic::new(obs_dim, &config, init, rng);
                let target = v.net.clone();
                (Some(v), vec![target])
            }
            SacCritics::TwinQTargets => (None, vec![q1.net.clone(), q2.net.clone()]),
        };
        let b = config.batch_size;
        Self {
            target_tapes: targets.iter().map(|t| t.tape(b)).collect(),
            targets,
            batch: Batch::new(obs_dim, action_dim, b),
            policy_obs_action: DMatrix::zeros(obs_dim + action_dim, b),
            d_obs_action: DMatrix::zeros(obs_dim + action_dim, b),
            d_obs_action_2: DMatrix::zeros(obs_dim + action_dim, b),
            d_actions: DMatrix::zeros(action_dim, b),
            d_log_prob: vec![0.0; b],
            y: vec![0.0; b],
            y_v: vec![0.0; b],
            obs32: vec![0.0; obs_dim],
            config,
            bounds,
            obs_dim,
            action_dim,
            policy,
            q1,
            q2,
            v,
            streams,
            env_steps: 0,
            iterations: 0,
            stats: UpdateStats::default(),
        }
    }

    #[must_use]
    pub fn config(&self) -> &SacConfig {
        &self.config
    }

    /// Writes `[obs; actions]` of the current batch into `policy_obs_action`.
    fn stack_policy_input(&mut self, actions: &DMatrix<f32>) {
        self.policy_obs_action.rows_mut(0, self.obs_dim).copy_from(&self.batch.obs());
        self.policy_obs_action.rows_mut(self.obs_dim, self.action_dim).copy_from(actions);
    }

    /// The policy objective with a value network (spinup2018) `L_π = mean(α log π(ã|s) − Q1(s, ã))` for the policy's
    /// last `evaluate`d samples (stacks `[s; ã]` and runs Q1 on it).
    fn policy_objective_on_q1(&mut self) -> f64 {
        let (alpha, b) = (self.config.alpha as f32, self.batch.size());
        let actions = self.policy.samples.actions.clone_owned();
        self.stack_policy_input(&actions);
        let q1_pi = self.q1.net.forward(self.policy_obs_action.as_view(), &mut self.q1.policy_tape);
        let log_prob = &self.policy.samples.log_prob;
        (0..b).map(|j| f64::from(alpha * log_prob[j] - q1_pi[(0, j)])).sum::<f64>() / b as f64
    }

    /// `dL_π/dθ_π` into the policy's gradients (Q1's own gradients are not computed);
    /// returns `L_π`.
    fn policy_gradient_on_q1(&mut self) -> f64 {
        let loss = self.policy_objective_on_q1();
        let inv_b = 1.0 / self.batch.size() as f32;
        self.q1.net.output_grad(&mut self.q1.policy_tape).fill(-inv_b);
        self.q1.net.backward(
            self.policy_obs_action.as_view(),
            &mut self.q1.policy_tape,
            None,
            Some(&mut self.d_obs_action),
        );
        self.d_actions.copy_from(&self.d_obs_action.rows(self.obs_dim, self.action_dim));
        self.d_log_prob.fill(self.config.alpha as f32 * inv_b);
        self.policy.gradients(self.batch.obs(), &self.d_log_prob, &self.d_actions);
        loss
    }

    /// `sac.critics = value_network` (spinup2018, §4.1): one forward pass, then the policy step and the value step.
    fn update_with_value_network(&mut self) -> Result<(), AgentError> {
        let (alpha, gamma, b) = (self.config.alpha as f32, self.config.gamma as f32, self.batch.size());
        self.policy.sample(self.batch.obs(), &mut self.streams.update);
        let policy_loss = self.policy_gradient_on_q1();
        let log_prob = self.policy.samples.log_prob.clone();
        let q1_pi = self.q1.policy_tape.output().clone_owned();
        let q2_pi = self.q2.net.forward(self.policy_obs_action.as_view(), &mut self.q2.policy_tape);
        let v_next = self.targets[0].forward(self.batch.next_obs(), &mut self.target_tapes[0]);
        for j in 0..b {
            self.y[j] = self.batch.rewards[j] + gamma * self.batch.not_done[j] * v_next[(0, j)];
            self.y_v[j] = q1_pi[(0, j)].min(q2_pi[(0, j)]) - alpha * log_prob[j];
        }
        // Value: ½mean(Q1 − y)² + ½mean(Q2 − y)² + ½mean(V − y_v)², gradients at the
        // pre-update parameters (the reference computes both losses in one graph run).
        let mut value_loss = self.q1.regression_grads(self.batch.obs_action.as_view(), &self.y, 0.5);
        value_loss += self.q2.regression_grads(self.batch.obs_action.as_view(), &self.y, 0.5);
        let v = self.v.as_mut().expect("sac.critics = value_network has a V network");
        value_loss += v.regression_grads(self.batch.obs(), &self.y_v, 0.5);
        self.policy.step();
        for critic in [&mut self.q1, &mut self.q2] {
            critic.step();
        }
        v.step();
        polyak_update(self.targets[0].params_mut(), v.net.params(), self.config.tau as f32);
        ensure_finite("sac", self.iterations, "policy loss", policy_loss)?;
        ensure_finite("sac", self.iterations, "value loss", value_loss)?;
        self.record_stats(value_loss, policy_loss, &log_prob);
        Ok(())
    }

    /// `sac.critics = twin_q_targets` (spinup2020, §4.2): the Q step with a' ~ π(·|s'), then the policy step on min Q.
    fn update_with_twin_q_targets(&mut self) -> Result<(), AgentError> {
        let (alpha, gamma, b) = (self.config.alpha as f32, self.config.gamma as f32, self.batch.size());
        let inv_b = 1.0 / b as f32;
        let (s, a) = (self.obs_dim, self.action_dim);
        let next = self.policy.sample(self.batch.next_obs(), &mut self.streams.update);
        for j in 0..b {
            for i in 0..a {
                self.batch.next_obs_action[(s + i, j)] = next.actions[(i, j)];
            }
        }
        let next_log_prob = next.log_prob.clone();
        let (first_tape, second_tape) = self.target_tapes.split_at_mut(1);
        let q1_next = self.targets[0].forward(self.batch.next_obs_action.as_view(), &mut first_tape[0]);
        let q2_next = self.targets[1].forward(self.batch.next_obs_action.as_view(), &mut second_tape[0]);
        for j in 0..b {
            let soft = q1_next[(0, j)].min(q2_next[(0, j)]) - alpha * next_log_prob[j];
            self.y[j] = self.batch.rewards[j] + gamma * self.batch.not_done[j] * soft;
        }
        let mut q_loss = self.q1.regression_grads(self.batch.obs_action.as_view(), &self.y, 1.0);
        q_loss += self.q2.regression_grads(self.batch.obs_action.as_view(), &self.y, 1.0);
        self.q1.step();
        self.q2.step();

        // Policy: L_π = mean(α log π(ã|s) − min(Q1, Q2)(s, ã)), with the updated critics.
        let samples = self.policy.sample(self.batch.obs(), &mut self.streams.update);
        let (actions, log_prob) = (samples.actions.clone_owned(), samples.log_prob.clone());
        self.stack_policy_input(&actions);
        let q1_pi =
            self.q1.net.forward(self.policy_obs_action.as_view(), &mut self.q1.policy_tape).clone_owned();
        let q2_pi =
            self.q2.net.forward(self.policy_obs_action.as_view(), &mut self.q2.policy_tape).clone_owned();
        let mut policy_loss = 0.0;
        let d1 = self.q1.net.output_grad(&mut self.q1.policy_tape);
        for j in 0..b {
            let first_is_min = q1_pi[(0, j)] <= q2_pi[(0, j)];
            policy_loss += f64::from((alpha * log_prob[j] - q1_pi[(0, j)].min(q2_pi[(0, j)])) * inv_b);
            d1[(0, j)] = if first_is_min { -inv_b } else { 0.0 };
        }
        let d2 = self.q2.net.output_grad(&mut self.q2.policy_tape);
        for j in 0..b {
            d2[(0, j)] = if q1_pi[(0, j)] <= q2_pi[(0, j)] { 0.0 } else { -inv_b };
        }
        self.q1.net.backward(
            self.policy_obs_action.as_view(),
            &mut self.q1.policy_tape,
            None,
            Some(&mut self.d_obs_action),
        );
        self.q2.net.backward(
            self.policy_obs_action.as_view(),
            &mut self.q2.policy_tape,
            None,
            Some(&mut self.d_obs_action_2),
        );
        self.d_obs_action += &self.d_obs_action_2;
        self.d_actions.copy_from(&self.d_obs_action.rows(s, a));
        self.d_log_prob.fill(alpha * inv_b);
        self.policy.gradients(self.batch.obs(), &self.d_log_prob, &self.d_actions);
        self.policy.step();
        let tau = self.config.tau as f32;
        polyak_update(self.targets[0].params_mut(), self.q1.net.params(), tau);
        polyak_update(self.targets[1].params_mut(), self.q2.net.params(), tau);
        ensure_finite("sac", self.iterations, "Q loss", q_loss)?;
        ensure_finite("sac", self.iterations, "policy loss", policy_loss)?;
        self.record_stats(q_loss, policy_loss, &log_prob);
        Ok(())
    }

    /// One update's diagnostics: its critic and policy losses, mean Q1 on the minibatch's
    /// actions and mean target (the critics' tapes and `y` still hold them), the entropy
    /// estimate −mean log π(ã|s) of the policy step's actions, and α.
    fn record_stats(&mut self, critic_loss: f64, policy_loss: f64, log_prob: &[f32]) {
        let q = mean_of(self.q1.data_tape.output().row(0).iter().copied());
        self.stats.critic(critic_loss, q, mean_of(self.y.iter().copied()));
        self.stats.actor(policy_loss);
        self.stats.entropy(-mean_of(log_prob.iter().copied()), self.config.alpha);
    }

    fn observe(&mut self, obs: &[f64]) {
        for (o32, &o) in self.obs32.iter_mut().zip(obs) {
            *o32 = o as f32;
        }
    }
}

impl Learner for Sac {
    fn take_stats(&mut self) -> UpdateStats {
        std::mem::take(&mut self.stats)
    }
    fn stats(&self) -> &UpdateStats {
        &self.stats
    }
    fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy {
        crate::policy::DeterministicPolicy {
            agent: "sac".into(),
            networks: vec![self.policy.trunk.clone(), self.policy.mean.clone()],
            map: crate::policy::ActionMap::Tanh { max_action: self.policy.dist.max_action },
        }
    }
    fn name(&self) -> &'static str {
        "sac"
    }

    /// Uniform while the step index t ≤ `start_steps`, then a sample of π (§4.1).
    fn behaviour_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        if self.env_steps <= self.config.start_steps {
            for (x, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
                *x = self.streams.warmup.random_range(*lo..*hi);
            }
        } else {
            self.observe(obs);
            let obs32 = std::mem::take(&mut self.obs32);
            let dist = self.policy.dist;
            let (mean, raw) = self.policy.heads_one(&obs32);
            for (x, (&mu, &r)) in action.iter_mut().zip(mean.iter().zip(raw)) {
                let (log_std, _) = dist.log_std.apply(f64::from(r));
                let noise: f64 = self.streams.explore.sample(StandardNormal);
                *x = dist.max_action * (f64::from(mu) + log_std.exp() * noise).tanh();
            }
            self.obs32 = obs32;
        }
        ensure_finite_action("sac", self.env_steps, action)?;
        self.env_steps += 1;
        Ok(())
    }

    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.observe(obs);
        let obs32 = std::mem::take(&mut self.obs32);
        let dist = self.policy.dist;
        let (mean, _) = self.policy.heads_one(&obs32);
        for (x, &mu) in action.iter_mut().zip(mean) {
            *x = dist.mode(f64::from(mu));
        }
        self.obs32 = obs32;
        ensure_finite_action("sac", self.env_steps, action)
    }

    fn env_steps(&self) -> usize {
        self.env_steps
    }

    fn schedule(&self) -> TrainSchedule {
        self.config.train_schedule()
    }

    fn train(&mut self, iterations: usize, source: &mut dyn BatchSource) -> Result<(), AgentError> {
        if source.is_empty() {
            return Err(AgentError::EmptyMemory { agent: "sac", have: 0 });
        }
        for _ in 0..iterations {
            self.iterations += 1;
            source.fill(&mut self.streams.sample, &mut self.batch);
            match self.config.critics {
                SacCritics::ValueNetwork => self.update_with_value_network()?,
                SacCritics::TwinQTargets => self.update_with_twin_q_targets()?,
            }
        }
        Ok(())
    }

    fn iterations(&self) -> u64 {
        self.iterations
    }

    /// spinup2018: `2B·(3p + 9q + 4v)`; spinup2020: `2B·(4p + 12q)` (§10.2), with p, q, v
    /// the multiply-adds per sample of the policy (both heads), one Q and V.
    fn flops_per_iteration(&self) -> f64 {
        let p = self.policy.forward_flops() / 2.0;
        let q = self.q1.net.forward_flops_per_sample() as f64 / 2.0;
        let per_sample = match &self.v {
            Some(v) => 3.0 * p + 9.0 * q + 4.0 * v.net.forward_flops_per_sample() as f64 / 2.0,
            None => 4.0 * p + 12.0 * q,
        };
        2.0 * self.config.batch_size as f64 * per_sample
    }
}
