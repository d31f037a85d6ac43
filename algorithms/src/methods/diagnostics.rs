//! Training diagnostics: what a run looks like from inside, the first thing to read when it
//! goes wrong (is Q exploding? does Hopper stand still at ~1000?). Every method keeps one
//! [`Diagnostics`] in its state, so it is checkpointed with the run and a resumed run's
//! diagnostics equal an uninterrupted one's. Nothing in it is measured time: it is a function
//! of the configuration, like the curve.
//!
//! - [`UpdateRow`]: every `diagnostics.every_steps` environment steps, each learner that
//!   updated since the last row: its losses, mean Q and target, SAC's entropy and α.
//! - [`EpisodeRow`]: every training episode of every agent (not sampled): return and length.
//! - [`GenerationRow`]: every completed EA generation: best, mean and worst fitness.

use serde::{Deserialize, Serialize};

use super::{Every, Pause};
use crate::agents::Learner;
use crate::agents::ea::GenerationSummary;
use crate::agents::stats::UpdateStats;

/// One window of one learner's gradient updates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UpdateRow {
    /// The run's environment steps at the end of the window.
    pub env_steps: usize,
    /// The learner (`td3`, `sac`, `learner<k>` for CERL's portfolio).
    pub agent: String,
    /// Its gradient iterations so far.
    pub iterations: u64,
    pub stats: UpdateStats,
}

/// One finished training episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// The run's environment steps when it ended.
    pub env_steps: usize,
    /// The agent that acted (`td3`, `sac`, `ea`; CERL: `population` or `learner<k>`).
    pub agent: String,
    pub episode_return: f64,
    pub length: usize,
}

/// One completed generation of an EA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRow {
    /// The run's environment steps when it completed.
    pub env_steps: usize,
    pub agent: String,
    pub generation: u64,
    pub best: f64,
    pub mean: f64,
    pub worst: f64,
}

/// A run's diagnostics so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    due: Every,
    pub updates: Vec<UpdateRow>,
    pub episodes: Vec<EpisodeRow>,
    pub generations: Vec<GenerationRow>,
}

impl Default for Diagnostics {
    /// Episodes and generations only: no update windows.
    fn default() -> Self {
        Self::every(0)
    }
}

impl Diagnostics {
    /// Update windows of `every_steps` environment steps (0: none).
    #[must_use]
    pub fn every(every_steps: usize) -> Self {
        Self {
            due: Every::new(every_steps, 0),
            updates: Vec::new(),
            episodes: Vec::new(),
            generations: Vec::new(),
        }
    }

    /// After the run's step `env_steps`: whether an update window ends here.
    pub fn window_ends(&mut self, env_steps: usize) -> bool {
        self.due.now(env_steps)
    }

    /// Closes `learner`'s window at `env_steps` (no row if it did not update).
    pub fn take(&mut self, env_steps: usize, agent: &str, learner: &mut dyn Learner) {
        let iterations = learner.iterations();
        self.push_window(env_steps, agent, iterations, learner.take_stats());
    }

    /// These diagnostics with the open windows of `learners` closed at `env_steps`, as
    /// [`Self::take`] would close them, leaving the learners' windows open: what a run stopped
    /// at its budget reports, while its state goes on unchanged if it is extended.
    #[must_use]
    pub fn closed_at<'a>(
        &self,
        env_steps: usize,
        learners: impl IntoIterator<Item = (String, &'a dyn Learner)>,
    ) -> Self {
        let mut closed = self.clone();
        for (agent, learner) in learners {
            closed.push_window(env_steps, &agent, learner.iterations(), *learner.stats());
        }
        closed
    }

    fn push_window(&mut self, env_steps: usize, agent: &str, iterations: u64, stats: UpdateStats) {
        if stats.updates > 0 {
            self.updates.push(UpdateRow { env_steps, agent: agent.to_owned(), iterations, stats });
        }
    }

    /// Records a finished training episode.
    pub fn episode(&mut self, env_steps: usize, agent: &str, episode_return: f64, length: usize) {
        self.episodes.push(EpisodeRow { env_steps, agent: agent.to_owned(), episode_return, length });
    }

    /// Records a completed EA generation.
    pub fn generation(&mut self, env_steps: usize, agent: &str, summary: &GenerationSummary) {
        self.fitness(env_steps, agent, summary.generation, &summary.fitness);
    }

    /// Records a completed generation of a population with these fitness values.
    pub fn fitness(&mut self, env_steps: usize, agent: &str, generation: u64, fitness: &[f64]) {
        let best = fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let worst = fitness.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = fitness.iter().sum::<f64>() / fitness.len().max(1) as f64;
        self.generations.push(GenerationRow {
            env_steps,
            agent: agent.to_owned(),
            generation,
            best,
            mean,
            worst,
        });
    }
}
