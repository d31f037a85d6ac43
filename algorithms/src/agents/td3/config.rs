//! TD3's presets and hyper-parameters (`td3.*` keys, ALGORITHM.md §3 and §12), each
//! default with its source.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::agents::TrainSchedule;
use crate::named::{Named, parse_named};

/// The published TD3 hyper-parameter sets (`td3.preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Td3Preset {
    Paper2018,
    Repo2019,
    Repo2023,
}

impl Named for Td3Preset {
    const ALL: &'static [Self] = &[Self::Paper2018, Self::Repo2019, Self::Repo2023];
    const KIND: &'static str = "TD3 preset";
    const FIRST_IS_DEFAULT: bool = true;
    fn name(self) -> &'static str {
        match self {
            Self::Paper2018 => "paper2018",
            Self::Repo2019 => "repo2019",
            Self::Repo2023 => "repo2023",
        }
    }
}

impl FromStr for Td3Preset {
    type Err = crate::named::UnknownName;
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        parse_named(name)
    }
}

/// Which TD3: Fujimoto's (§3), or the one inside CERL's portfolio (§6.1–6.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Td3Style {
    /// ReLU networks with PyTorch's init; a = m·tanh(u) in environment units.
    Fujimoto,
    /// CERL's learners: `linear → ELU → LN-STD` networks with INIT-KAIMING-CERL, a = sigmoid(u)
    /// in [0, 1] (sent to the env as low + a·(high − low); memories hold [0, 1] actions),
    /// critic targets soft-updated after every critic step, the actor every second.
    Cerl,
}

/// How the actor's delay counts iterations (`td3.delay_counter`, §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DelayCounter {
    /// Within each training call: the actor and targets update on k = 0, d, 2d, … of the
    /// call's iterations (paper2018's loop over the episode's length).
    PerCall,
    /// One counter over the agent's life, incremented before each iteration; the actor
    /// updates when it is a multiple of d (the repositories' `total_it`).
    Global,
}

/// When TD3 trains (`td3.schedule`, §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Td3Schedule {
    /// At every episode end, as many iterations as the episode had steps (paper2018).
    EndOfEpisode,
    /// One iteration after every step from step index `start_steps` on (the repositories).
    EveryStep,
}

/// TD3's hyper-parameters. Build one with [`Td3Config::preset`]; every field can then be
/// overridden (`td3.*` keys of ALGORITHM.md §12). The preset only chooses these defaults:
/// no code reads it to decide what to do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Td3Config {
    /// The published version the defaults came from (a label for records and reports).
    pub preset: Td3Preset,
    /// Fujimoto's TD3 or CERL's (networks, action units, target updates).
    pub style: Td3Style,
    /// Hidden sizes of the actor and of each critic head. paper2018: 400, 300; repo: 256, 256.
    pub hidden: Vec<usize>,
    /// Actor Adam learning rate. paper2018: 1e-3 (Adam's default); repo: 3e-4.
    pub actor_lr: f64,
    /// Critic Adam learning rate (both heads). paper2018: 1e-3; repo: 3e-4.
    pub critic_lr: f64,
    /// Minibatch size. paper2018: 100; repo: 256.
    pub batch_size: usize,
    /// Uniform random actions for the agent's first `start_steps` steps. paper2018: 1,000
    /// (Hopper, Walker2d) or 10,000 (§2 table); repo2019: 10,000; repo2023: 25,000.
    pub start_steps: usize,
    /// Exploration noise σ (N(0, σ²) added to μ(s)). 0.1.
    pub expl_noise: f64,
    /// Target policy smoothing σ and its clip c. 0.2, 0.5.
    pub policy_noise: f64,
    pub noise_clip: f64,
    /// Noises in units of max_action (repo presets) instead of absolute (paper2018). Only
    /// Humanoid (m = 0.4) tells them apart.
    pub noise_scaled_by_max_action: bool,
    /// Actor and target update every `policy_delay` iterations. 2.
    pub policy_delay: usize,
    /// How that delay counts. paper2018: per call; repo: global.
    pub delay_counter: DelayCounter,
    /// When the agent trains. paper2018: at episode ends; repo: every step after warm-up.
    pub schedule: Td3Schedule,
    /// Polyak τ. 0.005.
    pub tau: f64,
    /// Discount γ. 0.99.
    pub gamma: f64,
    /// Replay capacity of the standalone method. 1e6.
    pub buffer: usize,
}

impl Td3Config {
    /// The preset's values for `task` (our task names; the warm-up of paper2018 depends on it).
    #[must_use]
    pub fn preset(preset: Td3Preset, task: &str) -> Self {
        let paper = Self {
            preset,
            style: Td3Style::Fujimoto,
            hidden: vec![400, 300],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            batch_size: 100,
            start_steps: paper2018_start_steps(task),
            expl_noise: 0.1,
            policy_noise: 0.2,
            noise_clip: 0.5,
            noise_scaled_by_max_action: false,
            policy_delay: 2,
            delay_counter: DelayCounter::PerCall,
            schedule: Td3Schedule::EndOfEpisode,
            tau: 0.005,
            gamma: 0.99,
            buffer: 1_000_000,
        };
        let repo = |start_steps| Self {
            delay_counter: DelayCounter::Global,
            schedule: Td3Schedule::EveryStep,
            hidden: vec![256, 256],
            actor_lr: 3e-4,
            critic_lr: 3e-4,
            batch_size: 256,
            start_steps,
            noise_scaled_by_max_action: true,
            ..paper.clone()
        };
        match preset {
            Td3Preset::Paper2018 => paper,
            Td3Preset::Repo2019 => repo(10_000),
            Td3Preset::Repo2023 => repo(25_000),
        }
    }

    /// A learner of CERL's portfolio with discount `gamma` (§6.1–6.2, intel/cerl @ 3f6909f):
    /// 400-300, lr 1e-3, batch 256, τ = 5e-3, target noise 0.2 clipped to 0.5 in [0, 1] units,
    /// delay 2 with a global counter. Its training calls come from the CERL method, not from
    /// its schedule. Labelled `repo2019`, whose counter it shares, as its cells were first
    /// hashed.
    #[must_use]
    pub fn cerl(gamma: f64) -> Self {
        Self {
            preset: Td3Preset::Repo2019,
            style: Td3Style::Cerl,
            hidden: vec![400, 300],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            batch_size: 256,
            start_steps: 0,
            expl_noise: 0.1,
            policy_noise: 0.2,
            noise_clip: 0.5,
            noise_scaled_by_max_action: false,
            policy_delay: 2,
            delay_counter: DelayCounter::Global,
            schedule: Td3Schedule::EveryStep,
            tau: 5e-3,
            gamma,
            buffer: 1_000_000,
        }
    }

    /// The training schedule (§3.1).
    #[must_use]
    pub fn train_schedule(&self) -> TrainSchedule {
        match self.schedule {
            Td3Schedule::EndOfEpisode => TrainSchedule::EndOfEpisode,
            Td3Schedule::EveryStep => TrainSchedule::EveryStep { after: self.start_steps },
        }
    }

    /// The keys, among those added after cells were first hashed, whose value is the
    /// preset's: a cell's canonical record leaves them out, so that its hash is the one it
    /// had before they existed.
    #[must_use]
    pub fn keys_as_preset(&self) -> Vec<&'static str> {
        // The task changes only paper2018's warm-up, not these keys.
        let preset = Self::preset(self.preset, "");
        [
            ("delay_counter", self.delay_counter == preset.delay_counter),
            ("schedule", self.schedule == preset.schedule),
        ]
        .into_iter()
        .filter_map(|(key, same)| same.then_some(key))
        .collect()
    }
}

/// paper2018's warm-up per task: 1,000 for Hopper and Walker2d, 10,000 otherwise (the TD3
/// paper's run_experiments.sh; its argument default for tasks it did not run, D-31).
#[must_use]
pub fn paper2018_start_steps(task: &str) -> usize {
    match task {
        "hopper" | "walker2d" => 1_000,
        _ => 10_000,
    }
}

impl Td3Config {
    /// Every number in its range (keys relative to `td3`).
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        use crate::check::{
            MAX_COUNT, MAX_MEMORY, MAX_STEPS, count, learning_rate, non_negative, open_unit, unit,
        };
        crate::check::widths("hidden", &self.hidden)?;
        learning_rate("actor_lr", self.actor_lr)?;
        learning_rate("critic_lr", self.critic_lr)?;
        count("batch_size", self.batch_size, 1, MAX_MEMORY)?;
        count("buffer", self.buffer, 1, MAX_MEMORY)?;
        crate::check::batch_fits(self.batch_size, self.buffer)?;
        count("start_steps", self.start_steps, 0, MAX_STEPS)?;
        non_negative("expl_noise", self.expl_noise)?;
        non_negative("policy_noise", self.policy_noise)?;
        non_negative("noise_clip", self.noise_clip)?;
        count("policy_delay", self.policy_delay, 1, MAX_COUNT)?;
        open_unit("tau", self.tau)?;
        unit("gamma", self.gamma)
    }
}
