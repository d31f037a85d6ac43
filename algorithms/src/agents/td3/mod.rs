//! TD3 (Fujimoto, van Hoof & Meger, 2018), ALGORITHM.md §3.
//!
//! Actor μ(s) = m·tanh(MLP[S, H1, H2, A]); two critic heads Q1, Q2 = MLP[S+A, H1, H2, 1];
//! target copies of all three. One iteration on a minibatch (s, a, r, s', d):
//! 1. a' = clip(μ'(s') + clip(ε', −c, c), −m, m), ε' ~ N(0, σ²);
//! 2. y = r + γ(1 − d)·min(Q1'(s', a'), Q2'(s', a'));
//! 3. L_Q = mean(Q1(s,a) − y)² + mean(Q2(s,a) − y)², one Adam step on both heads;
//! 4. every d-th iteration: L_μ = −mean Q1(s, μ(s)), one Adam step on the actor (the
//!    critic's gradients from this loss are not even computed), then Polyak on all targets.
//!
//! | preset | hidden | lr (actor/critic) | batch | warm-up | noise | schedule |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | `paper2018` (default) | 400, 300 | 1e-3 / 1e-3 | 100 | per task (§2) | absolute | per episode, delay counter per call |
//! | `repo2019` | 256, 256 | 3e-4 / 3e-4 | 256 | 10,000 | × m | per step, global delay counter |
//! | `repo2023` | 256, 256 | 3e-4 / 3e-4 | 256 | 25,000 | × m | per step, global delay counter |
//!
//! Sources: sfujim/TD3 @ c717e75 (paper2018), d6c6b64 (repo2019), 34770cc (repo2023).

mod config;
#[cfg(test)]
mod tests;

use nalgebra::DMatrix;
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

pub use config::{DelayCounter, Td3Config, Td3Preset, Td3Schedule, Td3Style, paper2018_start_steps};
/// Buffers reused by every update, so that a gradient step does not allocate. All scratch:
/// a checkpoint keeps their shapes only ([`crate::scratch`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Workspace {
    batch: Batch,
    actor: Tape<f32>,
    actor_target: Tape<f32>,
    q1: Tape<f32>,
    q2: Tape<f32>,
    q1_target: Tape<f32>,
    q2_target: Tape<f32>,
    q1_policy: Tape<f32>,
    /// `[s; μ(s)]` for the actor loss.
    #[serde(with = "crate::scratch::matrix")]
    policy_obs_action: DMatrix<f32>,
    /// dL/d[s; a] from Q1 at (s, μ(s)).
    #[serde(with = "crate::scratch::matrix")]
    d_obs_action: DMatrix<f32>,
    #[serde(with = "crate::scratch::vec")]
    targets: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    actor_grads: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    q1_grads: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    q2_grads: Vec<f32>,
    #[serde(with = "crate::scratch::vec")]
    obs32: Vec<f32>,
    #[serde(skip)]
    act_scratch: Vec<Vec<f32>>,
}

/// A TD3 agent. It serialises (for checkpoints) to everything that determines its future:
/// networks, targets, optimiser moments, streams with their positions and counters.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Td3 {
    config: Td3Config,
    bounds: ActionBounds,
    /// Actor output u → action in the critics' units: `scale·u`, clamped to `[low, high]`
    /// (Fujimoto: m·tanh(u) within ±m; CERL: sigmoid(u) within [0, 1]).
    scale: f32,
    action_range: (f32, f32),
    obs_dim: usize,
    action_dim: usize,
    actor: Mlp<f32>,
    actor_target: Mlp<f32>,
    q1: Mlp<f32>,
    q2: Mlp<f32>,
    q1_target: Mlp<f32>,
    q2_target: Mlp<f32>,
    actor_opt: Adam<f32>,
    q1_opt: Adam<f32>,
    q2_opt: Adam<f32>,
    streams: AgentStreams,
    env_steps: usize,
    iterations: u64,
    /// What the updates measured since the diagnostics last took it.
    stats: UpdateStats,
    work: Workspace,
}

impl Td3 {
    /// A fresh agent for observations of `obs_dim` and actions within `bounds`.
    #[must_use]
    pub fn new(config: Td3Config, obs_dim: usize, bounds: ActionBounds, mut streams: AgentStreams) -> Self {
        let action_dim = bounds.low.len();
        let actor_sizes: Vec<usize> =
            std::iter::once(obs_dim).chain(config.hidden.iter().copied()).chain([action_dim]).collect();
        let critic_sizes: Vec<usize> =
            std::iter::once(obs_dim + action_dim).chain(config.hidden.iter().copied()).chain([1]).collect();
        let rng = &mut streams.init;
        let (actor, q1, q2) = match config.style {
            Td3Style::Fujimoto => {
                let critic = |rng: &mut rand_chacha::ChaCha8Rng| {
                    Mlp::with_sizes(
                        &critic_sizes,
                        Activation::Relu,
                        Norm::None,
                        Activation::Identity,
                        Init::Torch,
                        rng,
                    )
                };
                let actor = Mlp::with_sizes(
                    &actor_sizes,
                    Activation::Relu,
                    Norm::None,
                    Activation::Tanh,
                    Init::Torch,
                    rng,
                );
                (actor, critic(rng), critic(rng))
            }
            Td3Style::Cerl => {
                let net = |sizes: &[usize], output, rng: &mut rand_chacha::ChaCha8Rng| {
                    Mlp::with_sizes(sizes, Activation::Elu, Norm::Std, output, Init::KaimingCerl, rng)
                        .with_norm_after_activation()
                };
                let actor = net(&actor_sizes, Activation::Sigmoid, rng);
                (
                    actor,
                    net(&critic_sizes, Activation::Identity, rng),
                    net(&critic_sizes, Activation::Identity, rng),
                )
            }
        };
        let m = bounds.max_abs() as f32;
        let (scale, action_range) = match config.style {
            Td3Style::Fujimoto => (m, (-m, m)),
            Td3Style::Cerl => (1.0, (0.0, 1.0)),
        };
        let b = config.batch_size;
        let work = Workspace {
            batch: Batch::new(obs_dim, action_dim, b),
            actor: actor.tape(b),
            actor_target: actor.tape(b),
            q1: q1.tape(b),
            q2: q1.tape(b),
            q1_target: q1.tape(b),
            q2_target: q1.tape(b),
            q1_policy: q1.tape(b),
            policy_obs_action: DMatrix::zeros(obs_dim + action_dim, b),
            d_obs_action: DMatrix::zeros(obs_dim + action_dim, b),
            targets: vec![0.0; b],
            actor_grads: vec![0.0; actor.params().len()],
            q1_grads: vec![0.0; q1.params().len()],
            q2_grads: vec![0.0; q2.params().len()],
            obs32: vec![0.0; obs_dim],
            act_scratch: Vec::new(),
        };
        Self {
            scale,
            action_range,
            actor_opt: Adam::new(actor.params().len(), config.actor_lr),
            q1_opt: Adam::new(q1.params().len(), config.critic_lr),
            q2_opt: Adam::new(q2.params().len(), config.critic_lr),
            actor_target: actor.clone(),
            q1_target: q1.clone(),
            q2_target: q2.clone(),
            actor,
            q1,
            q2,
            config,
            bounds,
            obs_dim,
            action_dim,
            streams,
            env_steps: 0,
            iterations: 0,
            stats: UpdateStats::default(),
            work,
        }
    }

    #[must_use]
    pub fn config(&self) -> &Td3Config {
        &self.config
    }

    /// Actor (and target) updates so far.
    #[must_use]
    pub fn actor_updates(&self) -> u64 {
        self.actor_opt.steps()
    }

    /// The actor, for inspection and checkpoints.
    #[must_use]
    pub fn actor(&self) -> &Mlp<f32> {
        &self.actor
    }

    fn noise_scale(&self) -> f64 {
        if self.config.noise_scaled_by_max_action { f64::from(self.scale) } else { 1.0 }
    }

    /// μ(s) in the critics' units (environment units for Fujimoto's, [0, 1] for CERL's).
    pub fn unit_action(&mut self, obs: &[f64], action: &mut [f64]) {
        for (o32, &o) in self.work.obs32.iter_mut().zip(obs) {
            *o32 = o as f32;
        }
        let out = self.actor.forward_one(&self.work.obs32, &mut self.work.act_scratch);
        for (a, &u) in action.iter_mut().zip(out) {
            *a = f64::from(self.scale * u);
        }
    }

    /// μ(s) in environment units, into `action`.
    fn mu(&mut self, obs: &[f64], action: &mut [f64]) {
        self.unit_action(obs, action);
        if self.config.style == Td3Style::Cerl {
            for (a, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
                *a = lo + *a * (hi - lo);
            }
        }
    }

    /// `L_μ = −mean Q1(s, μ(s))` on the current batch (forward passes only).
    fn actor_loss(&mut self) -> f64 {
        let work = &mut self.work;
        let (s, m) = (self.obs_dim, self.scale);
        self.actor.forward(work.batch.obs(), &mut work.actor);
        work.policy_obs_action.rows_mut(0, s).copy_from(&work.batch.obs());
        let actions = work.actor.output();
        for (j, column) in actions.column_iter().enumerate() {
            for (i, &u) in column.iter().enumerate() {
                work.policy_obs_action[(s + i, j)] = m * u;
            }
        }
        let q_policy = self.q1.forward(work.policy_obs_action.as_view(), &mut work.q1_policy);
        -f64::from(q_policy.sum()) / work.batch.size() as f64
    }

    /// `dL_μ/dθ_μ` into `work.actor_grads` (the critic's own gradients are not computed);
    /// returns `L_μ`.
    fn actor_gradient(&mut self) -> f64 {
        let loss = self.actor_loss();
        let work = &mut self.work;
        let (s, m) = (self.obs_dim, self.scale);
        let inv_b = 1.0 / work.batch.size() as f32;
        self.q1.output_grad(&mut work.q1_policy).fill(-inv_b);
        self.q1.backward(
            work.policy_obs_action.as_view(),
            &mut work.q1_policy,
            None,
            Some(&mut work.d_obs_action),
        );
        // a = m·tanh(u): the actor's output (tanh) receives m·dL/da.
        let d_actor = self.actor.output_grad(&mut work.actor);
        for (j, mut column) in d_actor.column_iter_mut().enumerate() {
            for (i, d) in column.iter_mut().enumerate() {
                *d = m * work.d_obs_action[(s + i, j)];
            }
        }
        self.actor.backward(work.batch.obs(), &mut work.actor, Some(&mut work.actor_grads), None);
        loss
    }

    /// One gradient iteration; `delayed` says whether the actor and targets update too.
    fn iterate(&mut self, delayed: bool, source: &mut dyn BatchSource) -> Result<(), AgentError> {
        self.iterations += 1;
        let step = self.iterations;
        let (s, a, m) = (self.obs_dim, self.action_dim, self.scale);
        let (lowest, highest) = self.action_range;
        let scale = self.noise_scale();
        let work = &mut self.work;
        source.fill(&mut self.streams.sample, &mut work.batch);
        let b = work.batch.size();
        let inv_b = 1.0 / b as f32;

        // 1. Target actions with clipped smoothing noise.
        self.actor_target.forward(work.batch.next_obs(), &mut work.actor_target);
        let (sigma, clip) =
            ((self.config.policy_noise * scale) as f32, (self.config.noise_clip * scale) as f32);
        for j in 0..b {
            for i in 0..a {
                let noise: f32 = self.streams.update.sample(StandardNormal);
                let target = m * work.actor_target.output()[(i, j)] + (sigma * noise).clamp(-clip, clip);
                work.batch.next_obs_action[(s + i, j)] = target.clamp(lowest, highest);
            }
        }
        // 2. Clipped double-Q target.
        let q1_next = self.q1_target.forward(work.batch.next_obs_action.as_view(), &mut work.q1_target);
        let q2_next = self.q2_target.forward(work.batch.next_obs_action.as_view(), &mut work.q2_target);
        let gamma = self.config.gamma as f32;
        for (j, y) in work.targets.iter_mut().enumerate() {
            *y =
                work.batch.rewards[j] + gamma * work.batch.not_done[j] * q1_next[(0, j)].min(q2_next[(0, j)]);
        }
        // 3. Both critic heads regress on y.
        let mut critic_loss = 0.0;
        for (net, tape, grads, opt) in [
            (&mut self.q1, &mut work.q1, &mut work.q1_grads, &mut self.q1_opt),
            (&mut self.q2, &mut work.q2, &mut work.q2_grads, &mut self.q2_opt),
        ] {
            net.forward(work.batch.obs_action.as_view(), tape);
            let (q, d) = tape.output_and_grad();
            for j in 0..b {
                let error = q[(0, j)] - work.targets[j];
                critic_loss += f64::from(error * error * inv_b);
                d[(0, j)] = 2.0 * error * inv_b;
            }
            net.backward(work.batch.obs_action.as_view(), tape, Some(grads), None);
            opt.step(net.params_mut(), grads);
        }
        ensure_finite("td3", step, "critic loss", critic_loss)?;
        self.stats.critic(
            critic_loss,
            mean_of(work.q1.output().row(0).iter().copied()),
            mean_of(work.targets.iter().copied()),
        );
        let tau = self.config.tau as f32;
        if self.config.style == Td3Style::Cerl {
            // CERL soft-updates the critic targets after every critic step (§6.2).
            polyak_update(self.q1_target.params_mut(), self.q1.params(), tau);
            polyak_update(self.q2_target.params_mut(), self.q2.params(), tau);
        }
        if !delayed {
            return Ok(());
        }
        // 4. Deterministic policy gradient through Q1, then the targets.
        let actor_loss = self.actor_gradient();
        self.actor_opt.step(self.actor.params_mut(), &self.work.actor_grads);
        ensure_finite("td3", step, "actor loss", actor_loss)?;
        self.stats.actor(actor_loss);
        polyak_update(self.actor_target.params_mut(), self.actor.params(), tau);
        if self.config.style == Td3Style::Fujimoto {
            polyak_update(self.q1_target.params_mut(), self.q1.params(), tau);
            polyak_update(self.q2_target.params_mut(), self.q2.params(), tau);
        }
        Ok(())
    }
}

impl Learner for Td3 {
    fn take_stats(&mut self) -> UpdateStats {
        std::mem::take(&mut self.stats)
    }
    fn stats(&self) -> &UpdateStats {
        &self.stats
    }
    fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy {
        let onto = (self.config.style == Td3Style::Cerl).then(|| self.bounds.clone());
        crate::policy::DeterministicPolicy {
            agent: "td3".into(),
            networks: vec![self.actor.clone()],
            map: crate::policy::ActionMap::Scaled { scale: self.scale, onto },
        }
    }
    fn name(&self) -> &'static str {
        "td3"
    }

    /// §3.3: uniform in the bounds during warm-up, then clip(μ(s) + N(0, σ²), low, high).
    fn behaviour_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        if self.env_steps < self.config.start_steps {
            for (x, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
                *x = self.streams.warmup.random_range(*lo..*hi);
            }
        } else {
            self.mu(obs, action);
            let sigma = self.config.expl_noise * self.noise_scale();
            for (x, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
                let noise: f64 = self.streams.explore.sample(StandardNormal);
                *x = (*x + sigma * noise).clamp(*lo, *hi);
            }
        }
        ensure_finite_action("td3", self.env_steps, action)?;
        self.env_steps += 1;
        Ok(())
    }

    fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.mu(obs, action);
        ensure_finite_action("td3", self.env_steps, action)
    }

    fn env_steps(&self) -> usize {
        self.env_steps
    }

    fn schedule(&self) -> TrainSchedule {
        self.config.train_schedule()
    }

    /// The actor's delay counted within the call (k = 0, 2, …) or over the agent's life,
    /// incremented before each iteration (`td3.delay_counter`, §3.1).
    fn train(&mut self, iterations: usize, source: &mut dyn BatchSource) -> Result<(), AgentError> {
        if source.is_empty() {
            return Err(AgentError::EmptyMemory { agent: "td3", have: 0 });
        }
        let d = self.config.policy_delay.max(1);
        for k in 0..iterations {
            let delayed = match self.config.delay_counter {
                DelayCounter::PerCall => k % d == 0,
                DelayCounter::Global => (self.iterations + 1) % d as u64 == 0,
            };
            self.iterate(delayed, source)?;
        }
        Ok(())
    }

    fn iterations(&self) -> u64 {
        self.iterations
    }

    /// `2B·(2.5a + 9.5q)` with a, q the actor's and one head's multiply-adds per sample (§10.1).
    fn flops_per_iteration(&self) -> f64 {
        let a = self.actor.forward_flops_per_sample() as f64 / 2.0;
        let q = self.q1.forward_flops_per_sample() as f64 / 2.0;
        2.0 * self.config.batch_size as f64 * (2.5 * a + 9.5 * q)
    }
}
