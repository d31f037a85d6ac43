//! Replaying a conformance variant through [`LocomotionEnv`] and comparing every column.

use std::fmt::{self, Write as _};
use std::path::Path;
use std::str::FromStr;

use algorithms::env::{Env, StepOutcome};

use super::files::{Manifest, Table, Variant};
use super::{ConformanceError, REWARD_TOLERANCE, STATE_TOLERANCE};
use crate::world::tasks::{self, LocomotionEnv, TaskId, TaskOptions};

/// The groups of columns that are compared, each with its own tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnGroup {
    Observation,
    Qpos,
    Qvel,
    Reward,
    Components,
    Info,
    Flags,
}

impl ColumnGroup {
    pub const ALL: [Self; 7] =
        [Self::Observation, Self::Qpos, Self::Qvel, Self::Reward, Self::Components, Self::Info, Self::Flags];

    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Observation => "obs",
            Self::Qpos => "qpos",
            Self::Qvel => "qvel",
            Self::Reward => "reward",
            Self::Components => "comp",
            Self::Info => "info",
            Self::Flags => "flags",
        }
    }

    /// The relative tolerance; flags and episode lengths must match exactly.
    #[must_use]
    pub fn tolerance(self) -> f64 {
        match self {
            Self::Observation | Self::Qpos | Self::Qvel => STATE_TOLERANCE,
            Self::Reward | Self::Components | Self::Info => REWARD_TOLERANCE,
            Self::Flags => 0.0,
        }
    }
}

/// One value that differs by more than its tolerance. Step 0 is the reset.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    pub episode: usize,
    pub step: usize,
    pub column: String,
    pub ours: f64,
    pub reference: f64,
}

/// The worst relative error in a column group, and where it first exceeded the tolerance.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroupResult {
    pub worst: f64,
    pub first_failure: Option<Mismatch>,
}

/// The outcome of replaying one variant.
#[derive(Debug, Clone)]
pub struct VariantReport {
    pub name: String,
    pub episodes: usize,
    pub steps_checked: usize,
    pub groups: Vec<(ColumnGroup, GroupResult)>,
    /// Simulator warnings raised during the replay (none are expected).
    pub warnings: Vec<String>,
}

impl VariantReport {
    #[must_use]
    pub fn passed(&self) -> bool {
        self.groups.iter().all(|(_, g)| g.first_failure.is_none())
    }

    /// The earliest failure over all groups, by (episode, step).
    #[must_use]
    pub fn first_failure(&self) -> Option<(ColumnGroup, &Mismatch)> {
        self.groups
            .iter()
            .filter_map(|(group, g)| g.first_failure.as_ref().map(|m| (*group, m)))
            .min_by_key(|(_, m)| (m.episode, m.step))
    }

    /// The header line matching [`fmt::Display`]'s columns.
    #[must_use]
    pub fn header() -> String {
        let groups = ColumnGroup::ALL.iter().fold(String::new(), |mut line, g| {
            let _ = write!(line, " {:>8}", g.label());
            line
        });
        format!("{:<16} {:>5} {:>6}{groups}  result", "variant", "eps", "steps")
    }
}

impl fmt::Display for VariantReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:<16} {:>5} {:>6}", self.name, self.episodes, self.steps_checked)?;
        for (group, result) in &self.groups {
            if *group == ColumnGroup::Flags {
                write!(f, " {:>8}", if result.first_failure.is_none() { "exact" } else { "DIFFER" })?;
            } else {
                write!(f, " {:>8.1e}", result.worst)?;
            }
        }
        write!(f, "  {}", if self.passed() { "PASS" } else { "FAIL" })?;
        if let Some((group, m)) = self.first_failure() {
            write!(
                f,
                "\n  first failure: episode {} step {} column {}: ours {:?}, reference {:?} (tolerance {:e})",
                m.episode,
                m.step,
                m.column,
                m.ours,
                m.reference,
                group.tolerance()
            )?;
        }
        for warning in &self.warnings {
            write!(f, "\n  {warning}")?;
        }
        Ok(())
    }
}

/// Replays every variant of the folder `dir` with the models in `assets_dir`.
pub fn check_folder(dir: &Path, assets_dir: &Path) -> Result<Vec<VariantReport>, ConformanceError> {
    let manifest = Manifest::read(dir)?;
    manifest.variants.iter().map(|variant| check_variant(dir, assets_dir, variant)).collect()
}

/// Accumulates the comparisons of one variant.
struct Comparison {
    groups: Vec<(ColumnGroup, GroupResult)>,
}

impl Comparison {
    fn new() -> Self {
        Self { groups: ColumnGroup::ALL.iter().map(|&g| (g, GroupResult::default())).collect() }
    }

    fn record(&mut self, group: ColumnGroup, at: (usize, usize), column: &str, ours: f64, reference: f64) {
        let error = relative_error(ours, reference);
        let result =
            &mut self.groups.iter_mut().find(|(g, _)| *g == group).expect("every group is tracked").1;
        result.worst = result.worst.max(error);
        if error > group.tolerance() && result.first_failure.is_none() {
            result.first_failure =
                Some(Mismatch { episode: at.0, step: at.1, column: column.to_owned(), ours, reference });
        }
    }

    fn vector(
        &mut self,
        group: ColumnGroup,
        at: (usize, usize),
        prefix: &str,
        ours: &[f64],
        row: &[f64],
        columns: &[usize],
    ) {
        for (i, (&value, &column)) in ours.iter().zip(columns).enumerate() {
            self.record(group, at, &format!("{prefix}{i}"), value, row[column]);
        }
    }
}

/// `|Δ| / max(1, |ref|)`; a NaN on either side is an infinite error.
pub(super) fn relative_error(ours: f64, reference: f64) -> f64 {
    let error = (ours - reference).abs() / reference.abs().max(1.0);
    if error.is_nan() { f64::INFINITY } else { error }
}

fn check_variant(
    dir: &Path,
    assets_dir: &Path,
    variant: &Variant,
) -> Result<VariantReport, ConformanceError> {
    let mut env = open_env(assets_dir, variant)?;
    let init = Table::read(dir.join(format!("{}.init.csv", variant.name)))?;
    let steps = Table::read(dir.join(format!("{}.steps.csv", variant.name)))?;
    let init_cols = InitColumns::find(&init, variant)?;
    let step_cols = StepColumns::find(&steps, variant)?;

    let mut comparison = Comparison::new();
    let mut steps_checked = 0;
    let mut rows = steps.rows.iter().peekable();
    for init_row in &init.rows {
        let episode = init_row[init_cols.episode] as usize;
        let qpos: Vec<f64> = init_cols.qpos.iter().map(|&c| init_row[c]).collect();
        let qvel: Vec<f64> = init_cols.qvel.iter().map(|&c| init_row[c]).collect();
        env.reset_to(&qpos, &qvel).map_err(|e| variant_error(variant, e.to_string()))?;
        let at = (episode, 0);
        comparison.vector(ColumnGroup::Observation, at, "obs_", env.observation(), init_row, &init_cols.obs);
        comparison.vector(
            ColumnGroup::Qpos,
            at,
            "qpos_after_forward_",
            env.qpos(),
            init_row,
            &init_cols.qpos_after_forward,
        );

        let mut episode_steps = 0;
        while let Some(row) = rows.next_if(|row| row[step_cols.episode] as usize == episode) {
            let at = (episode, row[step_cols.step] as usize);
            let action: Vec<f64> = step_cols.action.iter().map(|&c| row[c]).collect();
            match env.step(&action) {
                Ok(outcome) => compare_step(&mut comparison, &env, variant, &step_cols, row, at, outcome),
                Err(error) => {
                    // Our episode ended before the reference's did: a flag difference.
                    comparison.record(
                        ColumnGroup::Flags,
                        at,
                        &format!("episode continues ({error})"),
                        0.0,
                        1.0,
                    );
                    while rows.next_if(|r| r[step_cols.episode] as usize == episode).is_some() {}
                    break;
                }
            }
            episode_steps += 1;
        }
        steps_checked += episode_steps;
        if let Some(record) = variant.episodes.iter().find(|e| e.episode == episode)
            && record.steps != episode_steps
        {
            let column = format!("episode length (manifest: {} steps, ended {})", record.steps, record.end);
            comparison.record(
                ColumnGroup::Flags,
                (episode, episode_steps),
                &column,
                episode_steps as f64,
                record.steps as f64,
            );
        }
    }
    if rows.next().is_some() {
        let message = "the steps file has rows for an episode missing from the init file, or out of order";
        return Err(variant_error(variant, message.into()));
    }
    Ok(VariantReport {
        name: variant.name.clone(),
        episodes: init.rows.len(),
        steps_checked,
        groups: comparison.groups,
        warnings: env.warnings(),
    })
}

fn variant_error(variant: &Variant, message: String) -> ConformanceError {
    ConformanceError::Variant { variant: variant.name.clone(), message }
}

/// Makes the environment a variant was recorded with, and checks its dimensions.
fn open_env(assets_dir: &Path, variant: &Variant) -> Result<LocomotionEnv, ConformanceError> {
    let task_error = |source| ConformanceError::Task { variant: variant.name.clone(), source };
    let task = TaskId::from_str(&variant.env_id).map_err(task_error)?;
    let ours = task.spec().xml_sha256;
    if variant.xml_sha256 != ours {
        let message = format!("recorded with a model of sha256 {}, ours is {ours}", variant.xml_sha256);
        return Err(variant_error(variant, message));
    }
    let options = TaskOptions {
        terminate_when_unhealthy: variant.make_kwargs.terminate_when_unhealthy.unwrap_or(true),
        use_contact_forces: variant.make_kwargs.use_contact_forces.unwrap_or(false),
        max_episode_steps: variant.max_episode_steps,
        ..TaskOptions::default()
    };
    let model = tasks::load_model(task, assets_dir).map_err(task_error)?;
    let env = LocomotionEnv::new(task, options, model).map_err(task_error)?;
    let dims = (env.observation_dim(), env.qpos().len(), env.qvel().len(), env.action_dim());
    let recorded = (variant.obs_dim, variant.nq, variant.nv, variant.nu);
    if dims != recorded {
        let message =
            format!("dimensions (obs, nq, nv, nu) are {dims:?} here but {recorded:?} in the manifest");
        return Err(variant_error(variant, message));
    }
    Ok(env)
}

/// Compares every column of one recorded step with what our step produced.
fn compare_step(
    comparison: &mut Comparison,
    env: &LocomotionEnv,
    variant: &Variant,
    cols: &StepColumns,
    row: &[f64],
    at: (usize, usize),
    outcome: StepOutcome,
) {
    comparison.vector(ColumnGroup::Observation, at, "obs_", env.observation(), row, &cols.obs);
    comparison.vector(ColumnGroup::Qpos, at, "qpos_", env.qpos(), row, &cols.qpos);
    comparison.vector(ColumnGroup::Qvel, at, "qvel_", env.qvel(), row, &cols.qvel);
    comparison.record(ColumnGroup::Reward, at, "reward", outcome.reward, row[cols.reward]);
    let c = outcome.components;
    let components = [
        ("comp_forward", c.forward),
        ("comp_healthy", c.healthy),
        ("comp_ctrl_cost", c.ctrl_cost),
        ("comp_contact_cost", c.contact_cost),
    ];
    for ((name, ours), &column) in components.into_iter().zip(&cols.components) {
        comparison.record(ColumnGroup::Components, at, name, ours, row[column]);
    }
    for (key, &column) in variant.info_keys.iter().zip(&cols.info) {
        let ours = env.info_value(key).unwrap_or(f64::NAN);
        comparison.record(ColumnGroup::Info, at, &format!("info_{key}"), ours, row[column]);
    }
    let flags = [
        ("terminated", outcome.terminated, cols.terminated),
        ("truncated", outcome.truncated, cols.truncated),
    ];
    for (name, ours, column) in flags {
        comparison.record(ColumnGroup::Flags, at, name, f64::from(u8::from(ours)), row[column]);
    }
}

pub(super) struct InitColumns {
    pub(super) episode: usize,
    pub(super) qpos: Vec<usize>,
    pub(super) qvel: Vec<usize>,
    pub(super) obs: Vec<usize>,
    qpos_after_forward: Vec<usize>,
}

impl InitColumns {
    pub(super) fn find(table: &Table, v: &Variant) -> Result<Self, ConformanceError> {
        Ok(Self {
            episode: table.column("episode")?,
            qpos: table.vector_columns("qpos_", v.nq)?,
            qvel: table.vector_columns("qvel_", v.nv)?,
            obs: table.vector_columns("obs_", v.obs_dim)?,
            qpos_after_forward: table.vector_columns("qpos_after_forward_", v.nq)?,
        })
    }
}

pub(super) struct StepColumns {
    pub(super) episode: usize,
    step: usize,
    pub(super) action: Vec<usize>,
    pub(super) obs: Vec<usize>,
    qpos: Vec<usize>,
    qvel: Vec<usize>,
    pub(super) reward: usize,
    terminated: usize,
    truncated: usize,
    components: [usize; 4],
    info: Vec<usize>,
}

impl StepColumns {
    pub(super) fn find(table: &Table, v: &Variant) -> Result<Self, ConformanceError> {
        Ok(Self {
            episode: table.column("episode")?,
            step: table.column("step")?,
            action: table.vector_columns("action_", v.nu)?,
            obs: table.vector_columns("obs_", v.obs_dim)?,
            qpos: table.vector_columns("qpos_", v.nq)?,
            qvel: table.vector_columns("qvel_", v.nv)?,
            reward: table.column("reward")?,
            terminated: table.column("terminated")?,
            truncated: table.column("truncated")?,
            components: [
                table.column("comp_forward")?,
                table.column("comp_healthy")?,
                table.column("comp_ctrl_cost")?,
                table.column("comp_contact_cost")?,
            ],
            info: v.info_keys.iter().map(|k| table.column(&format!("info_{k}"))).collect::<Result<_, _>>()?,
        })
    }
}
