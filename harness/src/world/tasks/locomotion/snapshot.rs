//! A task's state between two steps, for checkpoints: what `mj_step` reads from
//! `mjData` (qpos, qvel, act, ctrl, time and the solver's warm start `qacc_warmstart`;
//! TASKS.md §3.3) plus the episode's own bookkeeping.
//!
//! Everything else in `mjData` is recomputed by the next `mj_forward` inside `mj_step`, with
//! one exception the task itself reads: the "before" position of a step comes from `xpos` /
//! `xipos` as the previous step left them (one substep stale, TASKS.md §3.3), so it is saved as a value.
//! `tests::a_restored_task_steps_bit_identically` checks the list on all six tasks.

use serde::{Deserialize, Serialize};

use super::{Episode, LocomotionEnv, StepInfo, merge_warnings};
use crate::world::mujoco::Warning;
use algorithms::env::{EnvError, RewardComponents};

/// A [`LocomotionEnv`]'s state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskSnapshot {
    task: String,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    act: Vec<f64>,
    ctrl: Vec<f64>,
    qacc_warmstart: Vec<f64>,
    time: f64,
    /// The next step's "before" position (see the module doc).
    before: (f64, f64),
    start_qpos: Vec<f64>,
    start_qvel: Vec<f64>,
    elapsed_steps: usize,
    episode: u8,
    observation: Vec<f64>,
    clipped_contact_forces: Vec<f64>,
    /// x, y position and velocity of the last step's info.
    info: [f64; 4],
    warnings: Vec<Warning>,
}

impl LocomotionEnv {
    /// The state to resume from.
    #[must_use]
    pub fn snapshot(&self) -> TaskSnapshot {
        let d = &self.data;
        let info = self.last_info;
        TaskSnapshot {
            task: self.spec.name.to_owned(),
            qpos: d.qpos().to_vec(),
            qvel: d.qvel().to_vec(),
            act: d.act().to_vec(),
            ctrl: d.ctrl().to_vec(),
            qacc_warmstart: d.qacc_warmstart().to_vec(),
            time: d.time(),
            before: self.pending_before.unwrap_or_else(|| self.forward_position()),
            start_qpos: self.start_qpos.clone(),
            start_qvel: self.start_qvel.clone(),
            elapsed_steps: self.elapsed_steps,
            episode: match self.episode {
                Episode::NotStarted => 0,
                Episode::Running => 1,
                Episode::Over => 2,
            },
            observation: self.observation.clone(),
            clipped_contact_forces: self.clipped_contact_forces.clone(),
            info: [info.x_position, info.y_position, info.x_velocity, info.y_velocity],
            warnings: merge_warnings(&self.past_warnings, &self.data.warnings()),
        }
    }

    /// Puts this task in `snapshot`'s state; the next step is the one that would have
    /// followed it.
    pub fn restore(&mut self, snapshot: &TaskSnapshot) -> Result<(), EnvError> {
        let mismatch = |what: &str| {
            self.simulator_error(format!(
                "cannot restore a snapshot of {} ({what} differs): the checkpoint is from another task",
                snapshot.task
            ))
        };
        if snapshot.task != self.spec.name {
            return Err(mismatch("the task"));
        }
        let d = &self.data;
        // A task never reset (the EA's episodes all run on forks of it) has no observation yet.
        let never_reset = snapshot.episode == 0 && snapshot.observation.is_empty();
        if snapshot.qpos.len() != d.qpos().len()
            || snapshot.qvel.len() != d.qvel().len()
            || snapshot.act.len() != d.act().len()
            || snapshot.ctrl.len() != d.ctrl().len()
            || (snapshot.observation.len() != self.observation_dim && !never_reset)
        {
            return Err(mismatch("a dimension"));
        }
        self.data.reset().map_err(|e| self.mujoco_error(&e))?;
        self.data.qpos_mut().copy_from_slice(&snapshot.qpos);
        self.data.qvel_mut().copy_from_slice(&snapshot.qvel);
        self.data.act_mut().copy_from_slice(&snapshot.act);
        self.data.ctrl_mut().copy_from_slice(&snapshot.ctrl);
        self.data.qacc_warmstart_mut().copy_from_slice(&snapshot.qacc_warmstart);
        self.data.set_time(snapshot.time);
        self.pending_before = Some(snapshot.before);
        self.start_qpos.clone_from(&snapshot.start_qpos);
        self.start_qvel.clone_from(&snapshot.start_qvel);
        self.elapsed_steps = snapshot.elapsed_steps;
        self.episode = match snapshot.episode {
            0 => Episode::NotStarted,
            1 => Episode::Running,
            _ => Episode::Over,
        };
        self.observation.clone_from(&snapshot.observation);
        self.clipped_contact_forces.clone_from(&snapshot.clipped_contact_forces);
        let [x_position, y_position, x_velocity, y_velocity] = snapshot.info;
        self.last_info = StepInfo {
            x_position,
            y_position,
            x_velocity,
            y_velocity,
            components: RewardComponents::default(),
        };
        self.past_warnings.clone_from(&snapshot.warnings);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use algorithms::env::Env;
    use rand::Rng;

    use super::*;
    use crate::world::tasks::{TaskId, TaskOptions, load_model};

    /// Steps `env` with actions from `rng`, resetting at episode ends; the rewards and
    /// observations it saw, as bits.
    fn run(env: &mut LocomotionEnv, steps: usize, rng: &mut impl Rng, reset: &mut impl Rng) -> Vec<u64> {
        let (low, high) = (env.action_bounds().low.clone(), env.action_bounds().high.clone());
        let mut seen = Vec::new();
        for _ in 0..steps {
            let action: Vec<f64> = low.iter().zip(&high).map(|(&l, &h)| rng.random_range(l..h)).collect();
            let outcome = env.step(&action).unwrap();
            seen.push(outcome.reward.to_bits());
            seen.extend(env.observation().iter().map(|o| o.to_bits()));
            if outcome.done() {
                env.reset(reset).unwrap();
            }
        }
        seen
    }

    /// For every task: stepping on after a snapshot, and stepping a fresh task restored from
    /// it, see the same rewards and observations bit for bit.
    #[test]
    fn a_restored_task_steps_bit_identically() {
        let assets = crate::world::assets::assets_dir();
        for task in TaskId::ALL {
            let model = load_model(task, &assets).unwrap();
            let mut env = LocomotionEnv::new(task, TaskOptions::default(), model.clone()).unwrap();
            let (mut actions, mut resets) =
                (algorithms::seeding::stream(3, "a"), algorithms::seeding::stream(3, "r"));
            env.reset(&mut resets).unwrap();
            let _ = run(&mut env, 137, &mut actions, &mut resets);
            let snapshot = env.snapshot();
            let (mut actions2, mut resets2) = (actions.clone(), resets.clone());
            let expected = run(&mut env, 300, &mut actions, &mut resets);
            let mut restored = LocomotionEnv::new(task, TaskOptions::default(), model).unwrap();
            restored.restore(&snapshot).unwrap();
            assert_eq!(restored.observation(), snapshot.observation.as_slice(), "{task}");
            let resumed = run(&mut restored, 300, &mut actions2, &mut resets2);
            assert!(resumed == expected, "{task}: the restored task diverged");
        }
    }

    /// The standalone EA steps only forks of its training task, whose checkpoints then hold a
    /// task never reset: it restores as one, which still refuses a step before a reset.
    #[test]
    fn a_task_never_reset_restores_as_never_reset() {
        let assets = crate::world::assets::assets_dir();
        let model = load_model(TaskId::Hopper, &assets).unwrap();
        let fresh = LocomotionEnv::new(TaskId::Hopper, TaskOptions::default(), model.clone()).unwrap();
        let mut restored = LocomotionEnv::new(TaskId::Hopper, TaskOptions::default(), model).unwrap();
        restored.restore(&fresh.snapshot()).unwrap();
        let error = restored.step(&[0.0; 3]).unwrap_err();
        assert!(matches!(error, EnvError::NotReset { .. }), "{error}");
    }

    #[test]
    fn a_snapshot_of_another_task_is_refused() {
        let assets = crate::world::assets::assets_dir();
        let hopper = LocomotionEnv::new(
            TaskId::Hopper,
            TaskOptions::default(),
            load_model(TaskId::Hopper, &assets).unwrap(),
        )
        .unwrap();
        let model = load_model(TaskId::Walker2d, &assets).unwrap();
        let mut walker = LocomotionEnv::new(TaskId::Walker2d, TaskOptions::default(), model).unwrap();
        let error = walker.restore(&hopper.snapshot()).unwrap_err().to_string();
        assert!(error.contains("another task"), "{error}");
    }
}
