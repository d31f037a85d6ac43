//! CERL (Khadka et al., ICML 2019) as the baseline `cerl`, ALGORITHM.md §6, run as the
//! sequential emulation of §6.6 so that it is deterministic (D-33).
//!
//! Per generation: the population's 10 noise-free episodes (their returns are the fitness) and
//! 10 learner-slot episodes, each slot running one of the four TD3 learners (γ ∈ {0.9, 0.99,
//! 0.997, 0.9995}) with N(0, 0.1²) noise in [0, 1] action units; then, once the shared buffer
//! holds more than 2,560 transitions, every learner trains as many iterations as frames came
//! in since its last training (minibatches of 256 drawn without replacement); the generation's
//! transitions join the buffer; the learners' UCB statistics take the slot returns; SSNE makes
//! the next population, every 5th generation with the learners' actors migrating in; and UCB
//! plus roulette assigns the next generation's 10 learner slots (§6.4).
//!
//! Source: intel/cerl @ 3f6909f (main.py, core/ucb.py, core/neuroevolution.py, core/runner.py).

use rand::Rng;
use rand::RngCore;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod config;

pub use config::{CerlConfig, EaConstants};

use super::diagnostics::Diagnostics;
use super::{
    Advance, Deployable, Every, MethodError, Observer, Pause, Record, Resumable, Trajectory,
    evaluate_and_report,
};
use crate::agents::ea::Ea;
use crate::agents::{AgentError, BatchSource, Learner, Td3};
use crate::env::Env;
use crate::evaluation::{BudgetRule, EvalPoint, Evaluator};
use crate::policy::DeterministicPolicy;
use crate::replay::{Batch, ReplayMemory};
use crate::select::{Normalize, roulette_probabilities, ucb_scores};

/// A bound on one generation's environment steps with the default sizes (the population's 10
/// episodes and the 10 learner rollout slots, of at most 1,000 steps each, with room to spare):
/// how far a generation that finishes can pass the budget.
const LONGEST_GENERATION: usize = 50_000;

/// A learner's exploring action in [0, 1] units: `u + noise`, clipped to [0, 1], or to the
/// environment's bounds `(low, high)` as the reference does (`cerl.noise_clip_env_bounds`,
/// D-32).
#[must_use]
pub fn noisy_unit(u: f64, noise: f64, env_bounds: Option<(f64, f64)>) -> f64 {
    let (low, high) = env_bounds.unwrap_or((0.0, 1.0));
    (u + noise).clamp(low, high)
}

/// What one generation did (for logs and tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    pub generation: usize,
    /// Environment steps after the generation.
    pub total_steps: usize,
    /// Learner of each rollout slot, and each slot's return.
    pub allocation: Vec<usize>,
    pub slot_returns: Vec<f64>,
    /// Population fitness, by slot.
    pub fitness: Vec<f64>,
    /// Gradient iterations each learner ran this generation.
    pub iterations: usize,
    pub migrated: bool,
    /// UCB scores after the generation, and the roulette probabilities they gave.
    pub scores: Vec<f64>,
    pub probabilities: Vec<f64>,
}

/// What a CERL run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CerlResult {
    pub curve: Vec<EvalPoint>,
    pub generations: Vec<GenerationRecord>,
}

/// CERL's random streams besides its agents' own.
#[derive(Debug, Clone)]
pub struct CerlStreams {
    /// Start states of training episodes (the run's `env/reset`).
    pub reset: ChaCha8Rng,
    /// Rollout noise of the learners' episodes.
    pub noise: ChaCha8Rng,
    /// The roulette's draws of rollout slots.
    pub allocation: ChaCha8Rng,
}

/// Minibatches drawn without replacement (CERL's buffer, §1.6).
struct WithoutReplacement<'a>(&'a ReplayMemory);

impl BatchSource for WithoutReplacement<'_> {
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch) {
        self.0.sample(rng, false, batch);
    }
    fn len(&self) -> usize {
        self.0.len()
    }
}

/// Who acts in a rollout.
enum Actor<'a> {
    /// A population member, noise-free.
    Individual(&'a mut Ea, usize),
    /// A learner, with exploration noise.
    Learner(&'a mut Td3),
}

/// A learner's UCB statistics (§6.4).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct LearnerStats {
    visits: usize,
    value: Option<f64>,
}

/// The generation in progress: its rollouts so far.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Generation {
    /// The learners' actors as this generation's rollouts see them (for migration).
    snapshots: Vec<Vec<f32>>,
    /// Its transitions ([0, 1] action units), staged until after its training.
    staged: Trajectory,
    /// Returns of the population's episodes, then of the learner slots' episodes.
    fitness: Vec<f64>,
    slot_returns: Vec<f64>,
    /// The return so far of the episode in progress, and its steps.
    episode_return: Option<f64>,
    episode_len: usize,
}

/// A CERL run's whole state between two environment steps (what a checkpoint holds).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cerl {
    config: CerlConfig,
    /// The portfolio: TD3 learners of `Td3Style::Cerl`, one per γ.
    pub learners: Vec<Td3>,
    /// The population: an EA of `SsneVariant::Cerl`.
    pub population: Ea,
    reset_rng: ChaCha8Rng,
    noise: ChaCha8Rng,
    roulette: ChaCha8Rng,
    buffer: ReplayMemory,
    curve: Vec<EvalPoint>,
    stats: Vec<LearnerStats>,
    /// The learner of each rollout slot of the next (or current) generation.
    slots: Vec<usize>,
    total: usize,
    frames_since_update: usize,
    /// When to evaluate: at the first generation end at or after each multiple of
    /// `eval.freq_steps` (under `eval.budget = finish_unit`; under `hard` the run is measured
    /// and stopped by [`super::Measured`], and never ends or evaluates by itself).
    eval_at: Every,
    budget_rule: BudgetRule,
    records: Vec<GenerationRecord>,
    generation: usize,
    current: Option<Generation>,
    pub diagnostics: Diagnostics,
}

impl Cerl {
    /// A run of `learners` (TD3 learners of `Td3Style::Cerl`, one per γ) and `population`
    /// (an EA of `SsneVariant::Cerl`) on an environment of `dims`, evaluating after each
    /// `eval_freq_steps` frames under `budget_rule`; the environment and evaluator are passed
    /// to [`Cerl::advance`].
    #[must_use]
    pub fn new(
        config: &CerlConfig,
        learners: Vec<Td3>,
        population: Ea,
        dims: (usize, usize),
        streams: CerlStreams,
        eval: (usize, BudgetRule),
    ) -> Self {
        let CerlStreams { reset: reset_rng, noise, allocation } = streams;
        let (eval_freq_steps, budget_rule) = eval;
        // A run that finishes its generation may pass the budget by one generation; a hard
        // budget's run may be extended, so its buffer is the configured one (the capacity only
        // allocates as it fills, and no transition is evicted before either is full).
        let capacity = match budget_rule {
            BudgetRule::FinishUnit => config.buffer.min(config.total_steps + LONGEST_GENERATION),
            BudgetRule::Hard => config.buffer,
        };
        Self {
            stats: vec![LearnerStats::default(); learners.len()],
            slots: (0..config.rollout_slots).map(|i| i % learners.len()).collect(),
            config: config.clone(),
            learners,
            population,
            reset_rng,
            noise,
            roulette: allocation,
            buffer: ReplayMemory::new(dims.0, dims.1, capacity.max(1)),
            curve: Vec::new(),
            total: 0,
            frames_since_update: 0,
            eval_at: Every::new(eval_freq_steps, 0),
            budget_rule,
            records: Vec::new(),
            generation: 0,
            current: None,
            diagnostics: Diagnostics::default(),
        }
    }

    /// The same run, closing a window of the learners' update diagnostics at the first
    /// generation end after every `every_steps` frames.
    #[must_use]
    pub fn with_diagnostics(self, every_steps: usize) -> Self {
        Self { diagnostics: Diagnostics::every(every_steps), ..self }
    }

    /// Closes every learner's window of update diagnostics at the current frame count.
    fn close_update_windows(&mut self) {
        for (k, learner) in self.learners.iter_mut().enumerate() {
            self.diagnostics.take(self.total, &format!("learner{k}"), learner);
        }
    }

    /// Step 2: the population's episodes, then the learner slots' episodes, staged; `false`
    /// if `pause` stopped them.
    fn rollouts(
        &mut self,
        env: &mut dyn Env,
        generation: &mut Generation,
        pause: &mut dyn Pause,
    ) -> Result<bool, MethodError> {
        let individuals = self.population.population().len();
        loop {
            let done = generation.fitness.len() + generation.slot_returns.len();
            let actor = if done < individuals {
                Actor::Individual(&mut self.population, done)
            } else if let Some(&k) = self.slots.get(done - individuals) {
                Actor::Learner(&mut self.learners[k])
            } else {
                return Ok(true);
            };
            let mut rollout = Rollout {
                env: &mut *env,
                reset_rng: &mut self.reset_rng,
                noise: &mut self.noise,
                config: &self.config,
                steps_before: self.total,
            };
            let Some((episode_return, length)) = rollout.episode(actor, generation, pause)? else {
                return Ok(false);
            };
            let agent = if done < individuals {
                generation.fitness.push(episode_return);
                "population".to_owned()
            } else {
                generation.slot_returns.push(episode_return);
                format!("learner{}", self.slots[done - individuals])
            };
            let ended_at = self.total + generation.staged.len();
            self.diagnostics.episode(ended_at, &agent, episode_return, length);
        }
    }

    /// Steps 3–8 of a generation whose rollouts are done.
    fn finish_generation(
        &mut self,
        config: &CerlConfig,
        generation: Generation,
        observer: &mut dyn Observer,
    ) -> Result<(), MethodError> {
        let Generation { snapshots, staged, fitness, slot_returns, .. } = generation;
        let buffer = &mut self.buffer;
        // 3. Training on the buffer as it was before this generation (D-33).
        let mut iterations = 0;
        if buffer.len() > config.burn_in {
            iterations = (self.frames_since_update as f64 * config.grad_per_step).floor() as usize;
            // The learners are independent (each samples with its own stream from the same
            // read-only buffer), so they train side by side on the cell's threads; errors are
            // taken in learner order, so the outcome does not depend on the thread count.
            let buffer = &*buffer;
            let outcomes: Vec<Result<(), AgentError>> = self
                .learners
                .par_iter_mut()
                .map(|learner| learner.train(iterations, &mut WithoutReplacement(buffer)))
                .collect();
            outcomes.into_iter().collect::<Result<(), AgentError>>()?;
            self.frames_since_update = 0;
        }
        // 4. The generation's frames join the buffer and the counts.
        staged.push_into(buffer);
        self.frames_since_update += staged.len();
        self.total += staged.len();
        // 5. Learner statistics from the slot returns.
        for (&k, &r) in self.slots.iter().zip(&slot_returns) {
            let stats = &mut self.stats[k];
            stats.visits += 1;
            stats.value =
                Some(stats.value.map_or(r, |v| config.value_alpha * r + (1.0 - config.value_alpha) * v));
        }
        // 6–7. SSNE, with migration every `migration_period` generations; the champion
        // (this generation's best) becomes the evaluated policy.
        let migrated = self.generation % config.migration_period.max(1) == 0;
        self.population.evolve(&fitness, if migrated { &snapshots } else { &[] });
        self.diagnostics.fitness(self.total, "population", self.generation as u64, &fitness);
        if self.diagnostics.window_ends(self.total) {
            self.close_update_windows();
        }
        // 8. UCB + roulette over the learners for the next generation's slots.
        let values: Vec<f64> = self.stats.iter().map(|s| s.value.unwrap_or(0.0)).collect();
        let visits: Vec<usize> = self.stats.iter().map(|s| s.visits).collect();
        let scores = ucb_scores(&values, &visits, config.ucb_c, Normalize::Cerl);
        let probabilities = roulette_probabilities(&scores);
        let allocation = self.slots.clone();
        self.slots = (0..config.rollout_slots).map(|_| draw(&probabilities, &mut self.roulette)).collect();
        self.records.push(GenerationRecord {
            generation: self.generation,
            total_steps: self.total,
            allocation,
            slot_returns,
            fitness,
            iterations,
            migrated,
            scores,
            probabilities,
        });
        if let Some(record) = self.records.last() {
            observer.record(Record::CerlGeneration(record));
        }
        observer.progress(self.total);
        Ok(())
    }
}

/// Runs until `config.total_steps` frames are spent. Evaluates the latest champion per §8 at
/// the first generation end at or after each multiple of the evaluation frequency.
impl Resumable for Cerl {
    type Output = CerlResult;

    /// Frames of the generation in progress included.
    fn env_steps(&self) -> usize {
        self.total + self.current.as_ref().map_or(0, |g| g.staged.len())
    }

    fn advance(
        &mut self,
        env: &mut dyn Env,
        evaluator: &mut Evaluator,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<CerlResult>, MethodError> {
        let config = self.config.clone();
        let measured = self.budget_rule == BudgetRule::Hard;
        if self.curve.is_empty() && !measured {
            let point = evaluate_and_report(evaluator, 0, &self.population.deterministic_policy(), observer)?;
            self.curve.push(point);
        }
        while measured || self.total < config.total_steps || self.current.is_some() {
            let mut generation = if let Some(generation) = self.current.take() {
                generation
            } else {
                self.generation += 1;
                Generation {
                    snapshots: self.learners.iter().map(|l| l.actor().params().to_vec()).collect(),
                    staged: Trajectory::new(env.observation_dim(), env.action_dim()),
                    fitness: Vec::new(),
                    slot_returns: Vec::new(),
                    episode_return: None,
                    episode_len: 0,
                }
            };
            if !self.rollouts(env, &mut generation, pause)? {
                self.current = Some(generation);
                return Ok(Advance::Paused);
            }
            self.finish_generation(&config, generation, observer)?;
            // The schedule is asked first, so that it moves on even at the budget's end.
            if !measured && (self.eval_at.now(self.total) || self.total >= config.total_steps) {
                let point = evaluator.evaluate(self.total, &self.population.deterministic_policy())?;
                observer.evaluation(&point);
                self.curve.push(point);
            }
        }
        self.close_update_windows();
        Ok(Advance::Done(CerlResult { curve: self.curve.clone(), generations: self.records.clone() }))
    }
}

/// Under `eval.budget = hard`: the champion of the latest complete generation (§8), and the
/// generations completed before the budget.
impl Deployable for Cerl {
    fn deployed_policy(&self) -> DeterministicPolicy {
        self.population.deterministic_policy()
    }

    fn stopped_output(&self, curve: Vec<EvalPoint>) -> CerlResult {
        CerlResult { curve, generations: self.records.clone() }
    }

    fn closed_diagnostics(&self) -> Diagnostics {
        let learners = self
            .learners
            .iter()
            .enumerate()
            .map(|(k, learner)| (format!("learner{k}"), learner as &dyn Learner));
        self.diagnostics.closed_at(self.total, learners)
    }
}

/// Runs one of CERL's episodes on the training environment.
struct Rollout<'a> {
    env: &'a mut dyn Env,
    reset_rng: &'a mut ChaCha8Rng,
    noise: &'a mut ChaCha8Rng,
    config: &'a CerlConfig,
    /// Frames of earlier generations (for the pause's step count).
    steps_before: usize,
}

impl Rollout<'_> {
    /// Runs (or continues) the episode of `actor`, staging its transitions ([0, 1] actions)
    /// into `generation`; its return and length, or `None` if `pause` stopped it.
    fn episode(
        &mut self,
        mut actor: Actor<'_>,
        generation: &mut Generation,
        pause: &mut dyn Pause,
    ) -> Result<Option<(f64, usize)>, MethodError> {
        if generation.episode_return.is_none() {
            self.env.reset(self.reset_rng)?;
        }
        let episode_return = generation.episode_return.get_or_insert(0.0);
        let bounds = self.env.action_bounds().clone();
        let action_dim = self.env.action_dim();
        let (mut unit, mut action) = (vec![0.0; action_dim], vec![0.0; action_dim]);
        loop {
            if pause.now(self.steps_before + generation.staged.len()) {
                return Ok(None);
            }
            let obs = self.env.observation().to_vec();
            match &mut actor {
                Actor::Individual(population, slot) => population.raw_action(*slot, &obs, &mut unit),
                Actor::Learner(learner) => {
                    learner.unit_action(&obs, &mut unit);
                    for (i, u) in unit.iter_mut().enumerate() {
                        let n: f64 = self.noise.sample(StandardNormal);
                        let clip = self.config.noise_clip_env_bounds.then(|| (bounds.low[i], bounds.high[i]));
                        *u = noisy_unit(*u, self.config.expl_noise * n, clip);
                    }
                }
            }
            for ((a, &u), (lo, hi)) in action.iter_mut().zip(&unit).zip(bounds.low.iter().zip(&bounds.high)) {
                *a = lo + u * (hi - lo);
            }
            let outcome = self.env.step(&action)?;
            *episode_return += outcome.reward;
            let done = outcome.terminated || (self.config.timelimit_is_terminal && outcome.truncated);
            generation.staged.push(&obs, &unit, outcome.reward, self.env.observation(), done);
            generation.episode_len += 1;
            if outcome.done() {
                let total = *episode_return;
                generation.episode_return = None;
                return Ok(Some((total, std::mem::take(&mut generation.episode_len))));
            }
        }
    }
}

/// One index drawn with the given probabilities.
fn draw(probabilities: &[f64], rng: &mut ChaCha8Rng) -> usize {
    let u: f64 = rng.random();
    let mut cumulative = 0.0;
    for (k, &p) in probabilities.iter().enumerate() {
        cumulative += p;
        if u < cumulative {
            return k;
        }
    }
    probabilities.len() - 1
}
