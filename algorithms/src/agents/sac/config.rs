//! SAC's presets and hyper-parameters (`sac.*` keys, ALGORITHM.md §4 and §12), each
//! default with its source.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::agents::TrainSchedule;
pub use crate::agents::squashed_gaussian::{LogStd, Squash};
use crate::named::{Named, parse_named};
use crate::nn::Init;

/// The SpinningUp versions (`sac.preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SacPreset {
    Spinup2018,
    Spinup2020,
}

impl Named for SacPreset {
    const ALL: &'static [Self] = &[Self::Spinup2018, Self::Spinup2020];
    const KIND: &'static str = "SAC preset";
    const FIRST_IS_DEFAULT: bool = true;
    fn name(self) -> &'static str {
        match self {
            Self::Spinup2018 => "spinup2018",
            Self::Spinup2020 => "spinup2020",
        }
    }
}

impl FromStr for SacPreset {
    type Err = crate::named::UnknownName;
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        parse_named(name)
    }
}

/// SAC's critics, and with them its update (`sac.critics`, §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SacCritics {
    /// Q1, Q2, a state value V and its Polyak target: Q regresses on r + γ(1 − d)V_targ(s'),
    /// V on min Q(s, ã) − α log π(ã|s), the policy minimises α log π − Q1 (spinup2018).
    ValueNetwork,
    /// Q1, Q2 and their Polyak targets: Q regresses on r + γ(1 − d)(min Q_targ(s', ã') −
    /// α log π(ã'|s')), the policy minimises α log π − min Q (spinup2020).
    TwinQTargets,
}

/// When SAC trains (`sac.schedule`, §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SacSchedule {
    /// At every episode end, as many iterations as the episode had steps (spinup2018).
    EndOfEpisode,
    /// `update_every` iterations every `update_every` steps from `update_after` on (spinup2020).
    Blocks,
}

/// SAC's hyper-parameters (`sac.*` keys of ALGORITHM.md §12). Build one with
/// [`SacConfig::preset`]; every field can then be overridden. The preset only chooses these
/// defaults: no code reads it to decide what to do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SacConfig {
    /// The SpinningUp version the defaults came from (a label for records and reports).
    pub preset: SacPreset,
    /// Hidden sizes of the policy trunk and every critic. spinup2018: 400, 300; spinup2020: 256, 256.
    pub hidden: Vec<usize>,
    /// Every network's initialisation. spinup2018: Glorot (TF1's dense default); spinup2020:
    /// Torch (`nn.Linear`'s).
    pub init: Init,
    /// The critics and the update. spinup2018: value_network; spinup2020: twin_q_targets.
    pub critics: SacCritics,
    /// How the log-σ head's output maps into [log_std_min, log_std_max]. spinup2018:
    /// tanh_rescale; spinup2020: clamp.
    pub log_std: LogStd,
    /// The tanh correction of log π. spinup2018: epsilon; spinup2020: softplus.
    pub squash: Squash,
    /// When the agent trains. spinup2018: end_of_episode; spinup2020: blocks.
    pub schedule: SacSchedule,
    /// Adam learning rate of policy and critics. 1e-3 (both versions).
    pub lr: f64,
    /// Entropy coefficient, fixed. 0.2.
    pub alpha: f64,
    /// Minibatch size. 100.
    pub batch_size: usize,
    /// Uniform random actions while the step index t ≤ `start_steps`. 10,000.
    pub start_steps: usize,
    /// spinup2020 only: first update at step index `update_after`, then `update_every`
    /// updates every `update_every` steps. 1,000 and 50.
    pub update_after: usize,
    pub update_every: usize,
    /// Polyak τ = 1 − SpinningUp's ρ (0.995). 0.005.
    pub tau: f64,
    /// Discount γ. 0.99.
    pub gamma: f64,
    /// Replay capacity of the standalone method. 1e6.
    pub buffer: usize,
    /// Bounds of log σ. −20, 2.
    pub log_std_min: f64,
    pub log_std_max: f64,
}

impl SacConfig {
    /// The preset's values.
    #[must_use]
    pub fn preset(preset: SacPreset) -> Self {
        let (hidden, init, critics, log_std, squash, schedule) = match preset {
            SacPreset::Spinup2018 => (
                vec![400, 300],
                Init::Glorot,
                SacCritics::ValueNetwork,
                LogStd::TanhRescale,
                Squash::Epsilon,
                SacSchedule::EndOfEpisode,
            ),
            SacPreset::Spinup2020 => (
                vec![256, 256],
                Init::Torch,
                SacCritics::TwinQTargets,
                LogStd::Clamp,
                Squash::Softplus,
                SacSchedule::Blocks,
            ),
        };
        Self {
            preset,
            hidden,
            init,
            critics,
            log_std,
            squash,
            schedule,
            lr: 1e-3,
            alpha: 0.2,
            batch_size: 100,
            start_steps: 10_000,
            update_after: 1_000,
            update_every: 50,
            tau: 0.005,
            gamma: 0.99,
            buffer: 1_000_000,
            log_std_min: -20.0,
            log_std_max: 2.0,
        }
    }

    /// The training schedule (§4).
    #[must_use]
    pub fn train_schedule(&self) -> TrainSchedule {
        match self.schedule {
            SacSchedule::EndOfEpisode => TrainSchedule::EndOfEpisode,
            SacSchedule::Blocks => {
                TrainSchedule::Blocks { after: self.update_after, every: self.update_every.max(1) }
            }
        }
    }

    /// The keys, among those added after cells were first hashed, whose value is the
    /// preset's: a cell's canonical record leaves them out, so that its hash is the one it
    /// had before they existed.
    #[must_use]
    pub fn keys_as_preset(&self) -> Vec<&'static str> {
        let preset = Self::preset(self.preset);
        [
            ("init", self.init == preset.init),
            ("critics", self.critics == preset.critics),
            ("log_std", self.log_std == preset.log_std),
            ("squash", self.squash == preset.squash),
            ("schedule", self.schedule == preset.schedule),
        ]
        .into_iter()
        .filter_map(|(key, same)| same.then_some(key))
        .collect()
    }
}

impl SacConfig {
    /// Every number in its range (keys relative to `sac`).
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{
            MAX_COUNT, MAX_MEMORY, MAX_STEPS, ParamError, count, finite, learning_rate, non_negative,
            open_unit, unit,
        };
        crate::check::widths("hidden", &self.hidden)?;
        learning_rate("lr", self.lr)?;
        non_negative("alpha", self.alpha)?;
        count("batch_size", self.batch_size, 1, MAX_MEMORY)?;
        count("buffer", self.buffer, 1, MAX_MEMORY)?;
        crate::check::batch_fits(self.batch_size, self.buffer)?;
        count("start_steps", self.start_steps, 0, MAX_STEPS)?;
        count("update_after", self.update_after, 0, MAX_STEPS)?;
        count("update_every", self.update_every, 1, MAX_COUNT)?;
        open_unit("tau", self.tau)?;
        unit("gamma", self.gamma)?;
        finite("log_std_min", self.log_std_min)?;
        finite("log_std_max", self.log_std_max)?;
        if self.log_std_min >= self.log_std_max {
            return Err(ParamError {
                key: "log_std_min".into(),
                problem: format!("is {}, not below log_std_max = {}", self.log_std_min, self.log_std_max),
            });
        }
        Ok(())
    }
}
