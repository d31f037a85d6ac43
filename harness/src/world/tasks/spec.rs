//! The facts that define each Gymnasium v4 task, in one table (TASKS.md §2, §4).
//!
//! The six tasks share one implementation ([`super::LocomotionEnv`]); everything in which
//! they differ is data here.

/// The six locomotion tasks (serialised by our name, as in experiment files and `meta.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskId {
    Hopper,
    Walker2d,
    HalfCheetah,
    Ant,
    Humanoid,
    Swimmer,
}

/// Where a task reads the position whose change over `dt` is its forward velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForwardPosition {
    /// `qpos[0]` (and `qpos[1]` as y where the task reports it).
    RootSlide,
    /// The x, y of `xpos` of the named body (Ant: the torso frame origin).
    BodyFrame(&'static str),
    /// The whole-body centre of mass from `xipos` and `body_mass` (Humanoid).
    CenterOfMass,
}

/// An open or closed interval, as the tasks' health tests use them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub low: f64,
    pub high: f64,
    /// Ant's z test is `low <= z <= high`; every other test is strict.
    pub inclusive: bool,
}

impl Range {
    const fn open(low: f64, high: f64) -> Self {
        Self { low, high, inclusive: false }
    }
    const fn closed(low: f64, high: f64) -> Self {
        Self { low, high, inclusive: true }
    }
    /// NaN is never inside (every comparison with NaN is false, as in NumPy).
    #[must_use]
    pub fn contains(&self, value: f64) -> bool {
        if self.inclusive {
            self.low <= value && value <= self.high
        } else {
            self.low < value && value < self.high
        }
    }
}

/// A task's health predicate (TASKS.md §3.4 and TASKS.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HealthCheck {
    /// Index into qpos of the height tested against `z`.
    pub z_index: usize,
    pub z: Range,
    /// Torso pitch `qpos[2]` (Hopper, Walker2d).
    pub angle: Option<Range>,
    /// Every element of `[qpos[2..], qvel]` must lie inside (Hopper).
    pub state: Option<Range>,
    /// Every element of `[qpos, qvel]` must be finite (Ant).
    pub finite_state: bool,
}

/// The distribution of qvel's reset noise; qpos noise is always `U(-scale, scale)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityNoise {
    /// `U(-scale, scale)`.
    Uniform,
    /// `scale × N(0, 1)` (HalfCheetah, Ant).
    Normal,
}

/// Extra observation blocks after qpos and qvel, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObservationBlock {
    /// `cinert`, nbody × 10.
    Cinert,
    /// `cvel`, nbody × 6.
    Cvel,
    /// `qfrc_actuator`, nv.
    QfrcActuator,
    /// `cfrc_ext`, nbody × 6, raw.
    CfrcExt,
}

/// Everything that distinguishes one task from another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpec {
    pub id: TaskId,
    /// Our name, as experiment files and the CLI spell it.
    pub name: &'static str,
    /// The Gymnasium id whose semantics this task reproduces.
    pub gym_id: &'static str,
    /// The MJCF file, unmodified from the gymnasium 1.4.0 wheel.
    pub xml: &'static str,
    /// Its sha256 (TASKS.md §1).
    pub xml_sha256: &'static str,
    /// `mj_step` calls per environment step.
    pub frame_skip: usize,
    pub forward_position: ForwardPosition,
    pub forward_weight: f64,
    pub ctrl_cost_weight: f64,
    /// Healthy bonus per step; `None` for tasks without one (HalfCheetah, Swimmer), which
    /// also never terminate.
    pub healthy_reward: Option<f64>,
    pub health: Option<HealthCheck>,
    /// Leading qpos entries left out of the observation
    /// (`exclude_current_positions_from_observation = True`).
    pub excluded_positions: usize,
    /// Element-wise clip of qvel in the observation (Hopper, Walker2d).
    pub qvel_clip: Option<f64>,
    pub extra_observations: &'static [ObservationBlock],
    pub reset_noise_scale: f64,
    pub velocity_noise: VelocityNoise,
    /// Only Ant has the `use_contact_forces` option.
    pub supports_contact_forces: bool,
    /// The numeric info keys Gymnasium v4 reports, in its order.
    pub info_keys: &'static [&'static str],
}

/// Gymnasium's TimeLimit for all six tasks.
pub const MAX_EPISODE_STEPS: usize = 1000;

/// Ant-v4's `contact_cost_weight` and `contact_force_range`.
pub const CONTACT_COST_WEIGHT: f64 = 5e-4;
pub const CONTACT_FORCE_RANGE: (f64, f64) = (-1.0, 1.0);

/// Humanoid-v3's `contact_cost_weight` and the upper end of its `contact_cost_range`: the
/// impact cost that v4 removed (TASKS.md §5).
pub const IMPACT_COST_WEIGHT: f64 = 5e-7;
pub const IMPACT_COST_LIMIT: f64 = 10.0;

/// The table, in Gymnasium's documentation order.
pub const TASKS: [TaskSpec; 6] = [
    TaskSpec {
        id: TaskId::Hopper,
        name: "hopper",
        gym_id: "Hopper-v4",
        xml: "hopper.xml",
        xml_sha256: "3ce93a055ffdcd83c0c701d2400768e40d2cbb9532f3c4ae33377c27f8b39f9e",
        frame_skip: 4,
        forward_position: ForwardPosition::RootSlide,
        forward_weight: 1.0,
        ctrl_cost_weight: 1e-3,
        healthy_reward: Some(1.0),
        health: Some(HealthCheck {
            z_index: 1,
            z: Range::open(0.7, f64::INFINITY),
            angle: Some(Range::open(-0.2, 0.2)),
            state: Some(Range::open(-100.0, 100.0)),
            finite_state: false,
        }),
        excluded_positions: 1,
        qvel_clip: Some(10.0),
        extra_observations: &[],
        reset_noise_scale: 5e-3,
        velocity_noise: VelocityNoise::Uniform,
        supports_contact_forces: false,
        info_keys: &["x_position", "x_velocity"],
    },
    TaskSpec {
        id: TaskId::Walker2d,
        name: "walker2d",
        gym_id: "Walker2d-v4",
        xml: "walker2d.xml",
        xml_sha256: "ac13373c7ac9003a5311c4704b314ed11149b3dd7600bbc02770487300f9ad2d",
        frame_skip: 4,
        forward_position: ForwardPosition::RootSlide,
        forward_weight: 1.0,
        ctrl_cost_weight: 1e-3,
        healthy_reward: Some(1.0),
        health: Some(HealthCheck {
            z_index: 1,
            z: Range::open(0.8, 2.0),
            angle: Some(Range::open(-1.0, 1.0)),
            state: None,
            finite_state: false,
        }),
        excluded_positions: 1,
        qvel_clip: Some(10.0),
        extra_observations: &[],
        reset_noise_scale: 5e-3,
        velocity_noise: VelocityNoise::Uniform,
        supports_contact_forces: false,
        info_keys: &["x_position", "x_velocity"],
    },
    TaskSpec {
        id: TaskId::HalfCheetah,
        name: "halfcheetah",
        gym_id: "HalfCheetah-v4",
        xml: "half_cheetah.xml",
        xml_sha256: "11797a5d69e8ac955e89ca6fdd3a0087f1c990094fda401ac51420de1b6c5494",
        frame_skip: 5,
        forward_position: ForwardPosition::RootSlide,
        forward_weight: 1.0,
        ctrl_cost_weight: 0.1,
        healthy_reward: None,
        health: None,
        excluded_positions: 1,
        qvel_clip: None,
        extra_observations: &[],
        reset_noise_scale: 0.1,
        velocity_noise: VelocityNoise::Normal,
        supports_contact_forces: false,
        info_keys: &["x_position", "x_velocity", "reward_run", "reward_ctrl"],
    },
    TaskSpec {
        id: TaskId::Ant,
        name: "ant",
        gym_id: "Ant-v4",
        xml: "ant.xml",
        xml_sha256: "cd5f83ef0ea35b0969e65d360c5bacd5b74ccaef6b27e4433b5168c605e3e2be",
        frame_skip: 5,
        forward_position: ForwardPosition::BodyFrame("torso"),
        forward_weight: 1.0,
        ctrl_cost_weight: 0.5,
        healthy_reward: Some(1.0),
        health: Some(HealthCheck {
            z_index: 2,
            z: Range::closed(0.2, 1.0),
            angle: None,
            state: None,
            finite_state: true,
        }),
        excluded_positions: 2,
        qvel_clip: None,
        extra_observations: &[],
        reset_noise_scale: 0.1,
        velocity_noise: VelocityNoise::Normal,
        supports_contact_forces: true,
        info_keys: &[
            "reward_forward",
            "reward_ctrl",
            "reward_survive",
            "x_position",
            "y_position",
            "distance_from_origin",
            "x_velocity",
            "y_velocity",
            "forward_reward",
        ],
    },
    TaskSpec {
        id: TaskId::Humanoid,
        name: "humanoid",
        gym_id: "Humanoid-v4",
        xml: "humanoid.xml",
        xml_sha256: "85816f372c826d2094b4a598918233bd9c5843b2439119eece2733bdc2e0d073",
        frame_skip: 5,
        forward_position: ForwardPosition::CenterOfMass,
        forward_weight: 1.25,
        ctrl_cost_weight: 0.1,
        healthy_reward: Some(5.0),
        health: Some(HealthCheck {
            z_index: 2,
            z: Range::open(1.0, 2.0),
            angle: None,
            state: None,
            finite_state: false,
        }),
        excluded_positions: 2,
        qvel_clip: None,
        extra_observations: &[
            ObservationBlock::Cinert,
            ObservationBlock::Cvel,
            ObservationBlock::QfrcActuator,
            ObservationBlock::CfrcExt,
        ],
        reset_noise_scale: 1e-2,
        velocity_noise: VelocityNoise::Uniform,
        supports_contact_forces: false,
        info_keys: &[
            "reward_linvel",
            "reward_quadctrl",
            "reward_alive",
            "x_position",
            "y_position",
            "distance_from_origin",
            "x_velocity",
            "y_velocity",
            "forward_reward",
        ],
    },
    TaskSpec {
        id: TaskId::Swimmer,
        name: "swimmer",
        gym_id: "Swimmer-v4",
        xml: "swimmer.xml",
        xml_sha256: "25b0d46bf5522920fea6a579353aee39d391ad9e2a0574b53f83704c11b21b12",
        frame_skip: 4,
        forward_position: ForwardPosition::RootSlide,
        forward_weight: 1.0,
        ctrl_cost_weight: 1e-4,
        healthy_reward: None,
        health: None,
        excluded_positions: 2,
        qvel_clip: None,
        extra_observations: &[],
        reset_noise_scale: 0.1,
        velocity_noise: VelocityNoise::Uniform,
        supports_contact_forces: false,
        info_keys: &[
            "reward_fwd",
            "reward_ctrl",
            "x_position",
            "y_position",
            "distance_from_origin",
            "x_velocity",
            "y_velocity",
            "forward_reward",
        ],
    },
];

impl TaskId {
    /// Every task, in table order.
    pub const ALL: [Self; 6] =
        [Self::Hopper, Self::Walker2d, Self::HalfCheetah, Self::Ant, Self::Humanoid, Self::Swimmer];

    /// This task's row of the table.
    #[must_use]
    pub fn spec(self) -> &'static TaskSpec {
        // TASKS is in enum order (checked by a test below).
        &TASKS[self as usize]
    }

    /// Our name for the task (`"hopper"`, …).
    #[must_use]
    pub fn name(self) -> &'static str {
        self.spec().name
    }
}

impl std::fmt::Display for TaskId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TaskId {
    type Err = super::TaskError;

    /// Accepts our names (`hopper`) and Gymnasium ids (`Hopper-v4`), case-insensitively.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        let wanted = name.trim().to_ascii_lowercase();
        TASKS
            .iter()
            .find(|t| t.name == wanted || t.gym_id.to_ascii_lowercase() == wanted)
            .map(|t| t.id)
            .ok_or_else(|| super::TaskError::UnknownTask {
                name: name.to_owned(),
                known: TASKS.iter().map(|t| t.name).collect::<Vec<_>>().join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_serialise_by_their_names() {
        for task in TaskId::ALL {
            let text = serde_json::to_string(&task).unwrap();
            assert_eq!(text, format!("\"{}\"", task.name()));
            assert_eq!(serde_json::from_str::<TaskId>(&text).unwrap(), task);
        }
    }

    #[test]
    fn the_table_is_in_enum_order() {
        for (i, task) in TaskId::ALL.iter().enumerate() {
            assert_eq!(TASKS[i].id, *task);
            assert_eq!(*task as usize, i);
        }
    }

    #[test]
    fn names_and_gymnasium_ids_parse_and_unknown_names_list_the_known_ones() {
        assert_eq!("hopper".parse::<TaskId>().unwrap(), TaskId::Hopper);
        assert_eq!("HalfCheetah-v4".parse::<TaskId>().unwrap(), TaskId::HalfCheetah);
        let err = "hoper".parse::<TaskId>().unwrap_err().to_string();
        assert!(
            err.contains("hoper") && err.contains("hopper, walker2d, halfcheetah, ant, humanoid, swimmer"),
            "{err}"
        );
    }

    /// setup.sh verifies the fetched files against scripts/mujoco-assets.sha256; the Rust
    /// side verifies every load against this table. The two must agree.
    #[test]
    fn the_table_matches_the_checksums_setup_verifies() {
        let listed = include_str!("../../../../scripts/mujoco-assets.sha256");
        let mut pairs: Vec<(&str, &str)> =
            listed.lines().filter_map(|l| l.split_once("  ")).map(|(sha, file)| (file, sha)).collect();
        pairs.sort_unstable();
        let mut ours: Vec<(&str, &str)> = TASKS.iter().map(|t| (t.xml, t.xml_sha256)).collect();
        ours.sort_unstable();
        assert_eq!(pairs, ours);
    }
}
