//! One environment type for all six tasks, following Gymnasium v4's MuJoCo base class
//! call for call (TASKS.md §3), with the per-task differences taken from the
//! table in [`super::spec`].

use std::sync::Arc;

use algorithms::env::{ActionBounds, Env, EnvError, RewardComponents, StepOutcome, check_action};
use rand::{Rng, RngCore};
use rand_distr::StandardNormal;

use super::numpy_sum::{numpy_sum, numpy_sum_of_squares};
use super::spec::{
    CONTACT_COST_WEIGHT, CONTACT_FORCE_RANGE, ForwardPosition, IMPACT_COST_LIMIT, IMPACT_COST_WEIGHT,
    ObservationBlock, TaskId, TaskSpec, VelocityNoise,
};
use super::{Compat, TaskError, TaskOptions};
use crate::world::mujoco::{Data, Model, MujocoError, Warning};

mod snapshot;

pub use snapshot::TaskSnapshot;

/// Where an episode is: stepping is only allowed while one runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Episode {
    NotStarted,
    Running,
    Over,
}

/// The quantities behind a step's info dict (TASKS.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    pub x_position: f64,
    pub y_position: f64,
    pub x_velocity: f64,
    pub y_velocity: f64,
    pub components: RewardComponents,
}

/// A Gymnasium v4 locomotion task on MuJoCo 2.2.2.
///
/// Aligned to a cache line, which also rounds its size up to whole lines: the EA runs forks of
/// a task side by side on threads, each writing its own task's fields every step, and forks
/// made one after another would otherwise share the line where one ends and the next begins.
#[derive(Debug)]
#[repr(align(64))]
pub struct LocomotionEnv {
    spec: &'static TaskSpec,
    options: TaskOptions,
    data: Data,
    /// `opt.timestep × frame_skip`, computed in double from the model (TASKS.md §2).
    dt: f64,
    bounds: ActionBounds,
    /// The body whose frame origin is the forward position (Ant's torso).
    forward_body: usize,
    /// `Σ body_mass`, for the centre of mass (Humanoid).
    total_mass: f64,
    /// Only Humanoid (v4, or with the impact cost) and Ant with contact forces read
    /// `cfrc_ext`; `mj_rnePostConstraint` leaves the simulation state untouched (TASKS.md §3.3 step
    /// 4), so the others skip it, as mujoco-py ≥ 2.0 did for v2 (whose `cfrc_ext` was zeros).
    needs_contact_forces: bool,
    observation_dim: usize,
    observation: Vec<f64>,
    /// `cfrc_ext` of the last step, 14 × 6: clipped for Ant with contact forces, raw for
    /// Humanoid's impact cost.
    clipped_contact_forces: Vec<f64>,
    /// The state the current episode started from (qpos before `mj_forward`), kept so
    /// that a reset does not allocate.
    start_qpos: Vec<f64>,
    start_qvel: Vec<f64>,
    elapsed_steps: usize,
    episode: Episode,
    last_info: StepInfo,
    /// MuJoCo counts warnings in mjData and zeroes them on every reset; this keeps them
    /// for the life of the environment.
    past_warnings: Vec<Warning>,
    /// After a restore, the next step's "before" position ([`snapshot`]).
    pending_before: Option<(f64, f64)>,
}

impl LocomotionEnv {
    /// A task on an already loaded model (see [`super::load_model`]).
    pub fn new(task: TaskId, options: TaskOptions, model: Arc<Model>) -> Result<Self, TaskError> {
        let spec = task.spec();
        check_options(task, options)?;
        let ctrlrange = model.actuator_ctrlrange();
        // Gymnasium's action space is a float32 Box (TASKS.md §3.1); the bounds of all six tasks are
        // float32-exact, so rounding through f32 keeps what an agent sees identical.
        let bounds = ActionBounds {
            low: ctrlrange.iter().map(|r| f64::from(r[0] as f32)).collect(),
            high: ctrlrange.iter().map(|r| f64::from(r[1] as f32)).collect(),
        };
        let forward_body = match spec.forward_position {
            ForwardPosition::BodyFrame(name) => model.body_id(name)?,
            _ => 0,
        };
        let needs_contact_forces = options.use_contact_forces
            || options.impact_cost
            || (observes_raw_contact_forces(spec) && options.compat == Compat::V4);
        let mut env = Self {
            spec,
            options,
            dt: model.timestep() * spec.frame_skip as f64,
            bounds,
            forward_body,
            total_mass: numpy_sum(model.body_mass()),
            needs_contact_forces,
            observation_dim: 0,
            observation: Vec::new(),
            clipped_contact_forces: vec![0.0; model.nbody() * 6],
            start_qpos: vec![0.0; model.nq()],
            start_qvel: vec![0.0; model.nv()],
            elapsed_steps: 0,
            episode: Episode::NotStarted,
            last_info: StepInfo::default(),
            past_warnings: Vec::new(),
            pending_before: None,
            data: Data::new(model)?,
        };
        env.observation_dim = env.computed_observation_dim();
        env.observation.reserve_exact(env.observation_dim);
        Ok(env)
    }

    /// The task's table row.
    #[must_use]
    pub fn spec(&self) -> &'static TaskSpec {
        self.spec
    }

    /// The options it was made with.
    #[must_use]
    pub fn options(&self) -> TaskOptions {
        self.options
    }

    /// Seconds of simulated time per environment step.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The compiled model.
    #[must_use]
    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }

    /// The simulation's data, for the renderer (`mjv_updateScene` takes it mutably; it
    /// changes nothing the next step reads).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Current generalised positions.
    #[must_use]
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Current generalised velocities.
    #[must_use]
    pub fn qvel(&self) -> &[f64] {
        self.data.qvel()
    }

    /// Steps taken in the current episode (Gymnasium's TimeLimit counter).
    #[must_use]
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed_steps
    }

    /// The info quantities of the last step.
    #[must_use]
    pub fn last_info(&self) -> StepInfo {
        self.last_info
    }

    /// The value Gymnasium v4 puts under `key` in the last step's info dict, or `None` if
    /// this task reports no such key.
    #[must_use]
    pub fn info_value(&self, key: &str) -> Option<f64> {
        if !self.spec.info_keys.contains(&key) {
            return None;
        }
        let info = &self.last_info;
        let c = &info.components;
        Some(match key {
            "x_position" => info.x_position,
            "y_position" => info.y_position,
            "x_velocity" => info.x_velocity,
            "y_velocity" => info.y_velocity,
            // np.linalg.norm of a 2-vector is sqrt(dot(v, v)), not hypot.
            "distance_from_origin" => {
                (info.x_position * info.x_position + info.y_position * info.y_position).sqrt()
            }
            "reward_run" | "reward_fwd" | "reward_forward" | "reward_linvel" | "forward_reward" => c.forward,
            "reward_survive" | "reward_alive" => c.healthy,
            // Gymnasium v4 bug, reproduced (TASKS.md §4.4): with contact forces Ant overwrites
            // reward_ctrl with the negated contact cost.
            "reward_ctrl" if self.options.use_contact_forces => -c.contact_cost,
            "reward_ctrl" | "reward_quadctrl" => -c.ctrl_cost,
            _ => return None,
        })
    }

    /// Starts an episode from a given state: `mj_resetData`, write `qpos` and `qvel`
    /// unchanged, `mj_forward` (TASKS.md §3.2). `qpos` is the state *before* `mj_forward`
    /// normalises free-joint quaternions, as the conformance files record it.
    pub fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), EnvError> {
        let (nq, nv) = (self.start_qpos.len(), self.start_qvel.len());
        if qpos.len() != nq || qvel.len() != nv {
            return Err(self.simulator_error(format!(
                "reset_to needs qpos of length {nq} and qvel of length {nv}, got {} and {}",
                qpos.len(),
                qvel.len()
            )));
        }
        self.start_qpos.copy_from_slice(qpos);
        self.start_qvel.copy_from_slice(qvel);
        self.start_episode()
    }

    /// The state the current episode started from: `(qpos before mj_forward, qvel)`.
    #[must_use]
    pub fn start_state(&self) -> (&[f64], &[f64]) {
        (&self.start_qpos, &self.start_qvel)
    }

    fn start_episode(&mut self) -> Result<(), EnvError> {
        self.past_warnings = merge_warnings(&self.past_warnings, &self.data.warnings());
        self.data.reset().map_err(|e| self.mujoco_error(&e))?;
        self.data.qpos_mut().copy_from_slice(&self.start_qpos);
        self.data.qvel_mut().copy_from_slice(&self.start_qvel);
        self.data.forward().map_err(|e| self.mujoco_error(&e))?;
        self.elapsed_steps = 0;
        self.pending_before = None;
        self.episode = Episode::Running;
        self.last_info = StepInfo::default();
        self.write_observation();
        Ok(())
    }

    fn computed_observation_dim(&self) -> usize {
        let model = self.data.model();
        let excluded = if self.options.exclude_current_positions { self.spec.excluded_positions } else { 0 };
        let nbody = model.nbody();
        let extras: usize = self
            .spec
            .extra_observations
            .iter()
            .map(|block| match block {
                ObservationBlock::Cinert => nbody * 10,
                ObservationBlock::Cvel | ObservationBlock::CfrcExt => nbody * 6,
                ObservationBlock::QfrcActuator => model.nv(),
            })
            .sum();
        let contact = if self.appends_contact_block() { nbody * 6 } else { 0 };
        model.nq() - excluded + model.nv() + extras + contact
    }

    /// The (x, y) whose change over dt is the forward velocity, read from the current data
    /// without recomputing anything (TASKS.md §3.3: after a step it describes the last evaluated
    /// stage, not the final qpos; Gymnasium reads it the same way).
    fn forward_position(&self) -> (f64, f64) {
        let d = &self.data;
        match self.spec.forward_position {
            ForwardPosition::RootSlide => {
                let q = d.qpos();
                (q[0], if self.spec.excluded_positions >= 2 { q[1] } else { 0.0 })
            }
            ForwardPosition::BodyFrame(_) => {
                let p = d.xpos()[self.forward_body];
                (p[0], p[1])
            }
            ForwardPosition::CenterOfMass => {
                // Σ_b mass_b · xipos_b in body order, then / Σ mass (TASKS.md §3.5).
                let (mut x, mut y) = (0.0, 0.0);
                for (mass, xipos) in self.data.model().body_mass().iter().zip(d.xipos()) {
                    x += mass * xipos[0];
                    y += mass * xipos[1];
                }
                (x / self.total_mass, y / self.total_mass)
            }
        }
    }

    fn is_healthy(&self) -> bool {
        let Some(check) = &self.spec.health else {
            return true;
        };
        let (q, v) = (self.data.qpos(), self.data.qvel());
        if check.finite_state && !q.iter().chain(v).all(|x| x.is_finite()) {
            return false;
        }
        if let Some(state) = &check.state
            && !q[2..].iter().chain(v).all(|&x| state.contains(x))
        {
            return false;
        }
        check.z.contains(q[check.z_index]) && check.angle.is_none_or(|angle| angle.contains(q[2]))
    }

    fn write_observation(&mut self) {
        let appends_contact_block = self.appends_contact_block();
        let excluded = if self.options.exclude_current_positions { self.spec.excluded_positions } else { 0 };
        let d = &self.data;
        let obs = &mut self.observation;
        obs.clear();
        obs.extend_from_slice(&d.qpos()[excluded..]);
        match self.spec.qvel_clip {
            Some(limit) => obs.extend(d.qvel().iter().map(|v| v.clamp(-limit, limit))),
            None => obs.extend_from_slice(d.qvel()),
        }
        for block in self.spec.extra_observations {
            match block {
                ObservationBlock::Cinert => obs.extend(d.cinert().iter().flatten()),
                ObservationBlock::Cvel => obs.extend(d.cvel().iter().flatten()),
                ObservationBlock::QfrcActuator => obs.extend_from_slice(d.qfrc_actuator()),
                // v2 under mujoco-py ≥ 2.0 observed zeros here (TASKS.md §5).
                ObservationBlock::CfrcExt if self.options.compat == Compat::V2MujocoPy2 => {
                    obs.resize(obs.len() + d.cfrc_ext().len() * 6, 0.0);
                }
                ObservationBlock::CfrcExt => obs.extend(d.cfrc_ext().iter().flatten()),
            }
        }
        if self.options.use_contact_forces {
            obs.extend_from_slice(&self.clipped_contact_forces);
        } else if appends_contact_block {
            obs.resize(obs.len() + self.clipped_contact_forces.len(), 0.0);
        }
    }

    /// Whether Ant's 84 contact values follow the 27 of v4's default observation: real with
    /// `use_contact_forces`, zeros under v2 on mujoco-py ≥ 2.0 (TASKS.md §5).
    fn appends_contact_block(&self) -> bool {
        self.spec.supports_contact_forces
            && (self.options.use_contact_forces || self.options.compat == Compat::V2MujocoPy2)
    }

    fn simulator_error(&self, message: String) -> EnvError {
        EnvError::Simulator { env: self.spec.name.to_owned(), message }
    }

    fn mujoco_error(&self, error: &MujocoError) -> EnvError {
        self.simulator_error(error.to_string())
    }
}

impl Env for LocomotionEnv {
    fn name(&self) -> &str {
        self.spec.name
    }

    fn observation_dim(&self) -> usize {
        self.observation_dim
    }

    fn action_dim(&self) -> usize {
        self.bounds.low.len()
    }

    fn action_bounds(&self) -> &ActionBounds {
        &self.bounds
    }

    /// Gymnasium's `reset`: qpos = qpos0 + U(−s, s) drawn first, then qvel noise (TASKS.md §3.2,
    /// TASKS.md §4). Any good RNG with the same distributions gives the same task; ours is the
    /// caller's ChaCha stream.
    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<(), EnvError> {
        let scale = self.spec.reset_noise_scale;
        for (q, &q0) in self.start_qpos.iter_mut().zip(self.data.model().qpos0()) {
            *q = q0 + rng.random_range(-scale..scale);
        }
        for v in &mut self.start_qvel {
            *v = match self.spec.velocity_noise {
                VelocityNoise::Uniform => rng.random_range(-scale..scale),
                VelocityNoise::Normal => scale * rng.sample::<f64, _>(StandardNormal),
            };
        }
        self.start_episode()
    }

    /// Gymnasium v4's `step` (TASKS.md §3.3): read the "before" position, `ctrl = action`,
    /// `frame_skip × mj_step`, `mj_rnePostConstraint`, then reward terms, health and the
    /// observation from the data as it stands.
    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError> {
        match self.episode {
            Episode::Running => {}
            Episode::NotStarted => {
                return Err(EnvError::NotReset { env: self.spec.name.to_owned() });
            }
            Episode::Over => {
                return Err(EnvError::EpisodeOver { env: self.spec.name.to_owned() });
            }
        }
        check_action(self.spec.name, self.action_dim(), action)?;

        let before = self.pending_before.take().unwrap_or_else(|| self.forward_position());
        // Raw action: MuJoCo clamps to ctrlrange when computing forces, the cost does not.
        self.data.ctrl_mut().copy_from_slice(action);
        let simulated = self
            .data
            .step_n(self.spec.frame_skip)
            .and_then(|()| if self.needs_contact_forces { self.data.rne_post_constraint() } else { Ok(()) });
        if let Err(error) = simulated {
            // After a MuJoCo error the data is unspecified: the episode cannot go on.
            self.episode = Episode::Over;
            return Err(self.mujoco_error(&error));
        }
        let after = self.forward_position();
        let x_velocity = (after.0 - before.0) / self.dt;
        let y_velocity = (after.1 - before.1) / self.dt;

        let contact_cost = if self.options.use_contact_forces {
            let (low, high) = CONTACT_FORCE_RANGE;
            for (clipped, &raw) in
                self.clipped_contact_forces.iter_mut().zip(self.data.cfrc_ext().iter().flatten())
            {
                *clipped = raw.clamp(low, high);
            }
            CONTACT_COST_WEIGHT * numpy_sum_of_squares(&self.clipped_contact_forces)
        } else if self.options.impact_cost {
            // Humanoid-v3: min(w · Σ cfrc_ext², 10), on the raw forces (TASKS.md §5).
            for (copy, &raw) in
                self.clipped_contact_forces.iter_mut().zip(self.data.cfrc_ext().iter().flatten())
            {
                *copy = raw;
            }
            (IMPACT_COST_WEIGHT * numpy_sum_of_squares(&self.clipped_contact_forces)).min(IMPACT_COST_LIMIT)
        } else {
            0.0
        };
        let healthy = self.is_healthy();
        let healthy_bonus = self.spec.healthy_reward.map_or(0.0, |bonus| {
            // v4 pays the bonus on every step while terminate_when_unhealthy (TASKS.md §3.4).
            if healthy || self.options.terminate_when_unhealthy { bonus } else { 0.0 }
        });
        let components = RewardComponents {
            forward: self.spec.forward_weight * x_velocity,
            healthy: healthy_bonus,
            ctrl_cost: self.spec.ctrl_cost_weight * numpy_sum_of_squares(action),
            contact_cost,
        };
        // This grouping is bit-identical to Gymnasium for all six tasks (TASKS.md §4.7).
        let reward =
            (components.forward + components.healthy) - (components.ctrl_cost + components.contact_cost);
        let terminated = self.spec.health.is_some() && self.options.terminate_when_unhealthy && !healthy;
        self.elapsed_steps += 1;
        let truncated = self.elapsed_steps >= self.options.max_episode_steps;
        if terminated || truncated {
            self.episode = Episode::Over;
        }
        self.last_info =
            StepInfo { x_position: after.0, y_position: after.1, x_velocity, y_velocity, components };
        self.write_observation();
        Ok(StepOutcome { reward, terminated, truncated, components })
    }

    fn observation(&self) -> &[f64] {
        &self.observation
    }

    /// A fresh data on the same compiled model, with the same options (MuJoCo's model is
    /// read-only while stepping, so instances on one model step independently).
    fn fork(&self) -> Option<Box<dyn Env + Send>> {
        let fork = Self::new(self.spec.id, self.options, Arc::clone(self.data.model())).ok()?;
        Some(Box::new(fork))
    }

    fn warnings(&self) -> Vec<String> {
        merge_warnings(&self.past_warnings, &self.data.warnings()).iter().map(ToString::to_string).collect()
    }
}

/// Whether the task observes raw `cfrc_ext` (Humanoid's entries 292–375).
fn observes_raw_contact_forces(spec: &TaskSpec) -> bool {
    spec.extra_observations.contains(&ObservationBlock::CfrcExt)
}

/// Refuses options the task does not have, or that contradict each other (TASKS.md §5).
pub fn check_options(task: TaskId, options: TaskOptions) -> Result<(), TaskError> {
    let spec = task.spec();
    let refuse = |option, why| Err(TaskError::UnsupportedOption { task: spec.name, option, why });
    if options.use_contact_forces && !spec.supports_contact_forces {
        return refuse("use_contact_forces", "only Ant has it (Humanoid always observes its contact forces)");
    }
    if options.impact_cost && !observes_raw_contact_forces(spec) {
        return refuse("impact_cost", "only Humanoid has v2/v3's impact cost");
    }
    if options.compat == Compat::V2MujocoPy2 {
        if !spec.supports_contact_forces && !observes_raw_contact_forces(spec) {
            return refuse(
                "compat = \"v2-mujoco-py-2.x\"",
                "this task's v2 is the same as its v4; only Ant and Humanoid differ",
            );
        }
        if options.use_contact_forces || options.impact_cost {
            return refuse(
                "compat = \"v2-mujoco-py-2.x\" with real contact forces",
                "under mujoco-py 2.x the contact forces were zeros; use one or the other",
            );
        }
    }
    Ok(())
}

/// Adds two warning tallies kind by kind.
fn merge_warnings(past: &[Warning], current: &[Warning]) -> Vec<Warning> {
    let mut merged = past.to_vec();
    for warning in current {
        match merged.iter_mut().find(|w| w.kind == warning.kind) {
            Some(existing) => {
                existing.count += warning.count;
                existing.last_info = warning.last_info;
            }
            None => merged.push(*warning),
        }
    }
    merged
}
