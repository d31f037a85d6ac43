//! CERL (Khadka et al., ICML 2019) as the baseline `cerl`, spec/ALGORITHMS.md §6, run as the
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
use serde::{Deserialize, Serialize};

use super::{MethodError, Observer, Transition};
use crate::agents::ea::Ea;
use crate::agents::{BatchSource, Learner, Td3};
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::replay::{Batch, ReplayMemory};
use crate::select::{Normalize, roulette_probabilities, ucb_scores};

/// CERL's hyper-parameters (`cerl.*`, §6, §12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CerlConfig {
    /// Discounts of the portfolio's learners (portfolio id 10). 0.9, 0.99, 0.997, 0.9995.
    pub gammas: Vec<f64>,
    /// Learner rollout slots per generation. 10.
    pub rollout_slots: usize,
    /// Learning starts once the buffer holds more than this many transitions (10 × batch). 2,560.
    pub burn_in: usize,
    /// Learners migrate into the population every this many generations. 5.
    pub migration_period: usize,
    /// Exploration noise σ of learner rollouts, in [0, 1] action units. 0.1.
    pub expl_noise: f64,
    /// UCB exploration coefficient. 0.9.
    pub ucb_c: f64,
    /// EMA weight of a learner's value. 0.2.
    pub value_alpha: f64,
    /// Gradient iterations per new frame. 1.0.
    pub grad_per_step: f64,
    /// Store the time-limit end as terminal, as the reference does (D-32).
    pub timelimit_is_terminal: bool,
    /// Shared buffer capacity. 1e6.
    pub buffer: usize,
    /// Environment-step budget (population and learner rollouts both count).
    pub total_steps: usize,
}

impl Default for CerlConfig {
    fn default() -> Self {
        Self {
            gammas: vec![0.9, 0.99, 0.997, 0.9995],
            rollout_slots: 10,
            burn_in: 2_560,
            migration_period: 5,
            expl_noise: 0.1,
            ucb_c: 0.9,
            value_alpha: 0.2,
            grad_per_step: 1.0,
            timelimit_is_terminal: true,
            buffer: 1_000_000,
            total_steps: 1_000_000,
        }
    }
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

/// Everything a CERL run needs besides its configuration.
#[allow(missing_debug_implementations)] // holds a `dyn Env`
pub struct CerlRun<'a> {
    /// The portfolio: TD3 learners of `Td3Style::Cerl`, one per γ.
    pub learners: Vec<Td3>,
    /// The population: an EA of `SsneVariant::Cerl`.
    pub population: Ea,
    pub env: &'a mut dyn Env,
    pub reset_rng: &'a mut ChaCha8Rng,
    pub evaluator: &'a mut Evaluator,
    /// Rollout noise, and the roulette's draws.
    pub noise: ChaCha8Rng,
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

/// Runs CERL's episodes on the training environment.
struct Rollouts<'a> {
    env: &'a mut dyn Env,
    reset_rng: &'a mut ChaCha8Rng,
    noise: &'a mut ChaCha8Rng,
    bounds: crate::env::ActionBounds,
    config: &'a CerlConfig,
}

impl Rollouts<'_> {
    /// One episode of `actor`; its transitions ([0, 1] actions) go to `staged`.
    fn episode(&mut self, mut actor: Actor<'_>, staged: &mut Staged) -> Result<f64, MethodError> {
        self.env.reset(self.reset_rng)?;
        let action_dim = self.env.action_dim();
        let (mut unit, mut action) = (vec![0.0; action_dim], vec![0.0; action_dim]);
        let mut episode_return = 0.0;
        loop {
            let obs = self.env.observation().to_vec();
            match &mut actor {
                Actor::Individual(population, slot) => population.raw_action(*slot, &obs, &mut unit),
                Actor::Learner(learner) => {
                    learner.unit_action(&obs, &mut unit);
                    for u in &mut unit {
                        let n: f64 = self.noise.sample(StandardNormal);
                        // Clipped to [0, 1], not to the env bounds (D-32, `cerl.noise_clip_env_bounds = false`).
                        *u = (*u + self.config.expl_noise * n).clamp(0.0, 1.0);
                    }
                }
            }
            for ((a, &u), (lo, hi)) in
                action.iter_mut().zip(&unit).zip(self.bounds.low.iter().zip(&self.bounds.high))
            {
                *a = lo + u * (hi - lo);
            }
            let outcome = self.env.step(&action)?;
            episode_return += outcome.reward;
            let done = outcome.terminated || (self.config.timelimit_is_terminal && outcome.truncated);
            staged.push(Transition {
                obs,
                action: unit.clone(),
                reward: outcome.reward,
                next_obs: self.env.observation().to_vec(),
                terminal: done,
            });
            if outcome.done() {
                return Ok(episode_return);
            }
        }
    }
}

/// A learner's UCB statistics (§6.4).
#[derive(Debug, Clone, Copy, Default)]
struct LearnerStats {
    visits: usize,
    value: Option<f64>,
}

/// A generation's transitions ([0, 1] action units), staged until after its training.
type Staged = Vec<Transition>;

/// Runs CERL until `config.total_steps` frames are spent; evaluates the latest champion per §8
/// at the first generation end at or after each multiple of the evaluation frequency.
pub fn run_cerl(
    config: &CerlConfig,
    run: CerlRun<'_>,
    observer: &mut dyn Observer,
) -> Result<CerlResult, MethodError> {
    let CerlRun {
        mut learners,
        mut population,
        env,
        reset_rng,
        evaluator,
        mut noise,
        allocation: mut roulette,
    } = run;
    let freq = evaluator.config().freq_steps.max(1);
    let (obs_dim, action_dim) = (env.observation_dim(), env.action_dim());
    let bounds = env.action_bounds().clone();
    let mut rollouts = Rollouts { env, reset_rng, noise: &mut noise, bounds, config };
    let mut buffer =
        ReplayMemory::new(obs_dim, action_dim, config.buffer.min(config.total_steps + 50_000).max(1));
    let mut curve = vec![evaluator.evaluate(0, &mut |o, a| population.policy_action(o, a))?];
    observer.evaluation(&curve[0]);
    let mut stats = vec![LearnerStats::default(); learners.len()];
    let mut slots: Vec<usize> = (0..config.rollout_slots).map(|i| i % learners.len()).collect();
    let (mut total, mut frames_since_update, mut next_eval) = (0, 0, freq);
    let mut records = Vec::new();
    let mut generation = 0;
    while total < config.total_steps {
        generation += 1;
        // 1. The learners' actors as this generation's rollouts see them (for migration).
        let snapshots: Vec<Vec<f32>> = learners.iter().map(|l| l.actor().params().to_vec()).collect();
        // 2. Population and learner-slot episodes, staged.
        let mut staged: Staged = Vec::new();
        let mut fitness = Vec::new();
        for slot in 0..population.population().len() {
            fitness.push(rollouts.episode(Actor::Individual(&mut population, slot), &mut staged)?);
        }
        let mut slot_returns = Vec::with_capacity(slots.len());
        for &k in &slots {
            slot_returns.push(rollouts.episode(Actor::Learner(&mut learners[k]), &mut staged)?);
        }
        // 3. Training on the buffer as it was before this generation (D-33).
        let mut iterations = 0;
        if buffer.len() > config.burn_in {
            iterations = (frames_since_update as f64 * config.grad_per_step).floor() as usize;
            for learner in &mut learners {
                learner.train(iterations, &mut WithoutReplacement(&buffer))?;
            }
            frames_since_update = 0;
        }
        // 4. The generation's frames join the buffer and the counts.
        for transition in &staged {
            transition.push_into(&mut buffer);
        }
        frames_since_update += staged.len();
        total += staged.len();
        // 5. Learner statistics from the slot returns.
        for (&k, &r) in slots.iter().zip(&slot_returns) {
            stats[k].visits += 1;
            stats[k].value =
                Some(stats[k].value.map_or(r, |v| config.value_alpha * r + (1.0 - config.value_alpha) * v));
        }
        // 6–7. SSNE, with migration every `migration_period` generations; the champion
        // (this generation's best) becomes the evaluated policy.
        let migrated = generation % config.migration_period.max(1) == 0;
        population.evolve(&fitness, if migrated { &snapshots } else { &[] });
        // 8. UCB + roulette over the learners for the next generation's slots.
        let values: Vec<f64> = stats.iter().map(|s| s.value.unwrap_or(0.0)).collect();
        let visits: Vec<usize> = stats.iter().map(|s| s.visits).collect();
        let scores = ucb_scores(&values, &visits, config.ucb_c, Normalize::Cerl);
        let probabilities = roulette_probabilities(&scores);
        let allocation = slots.clone();
        slots = (0..config.rollout_slots).map(|_| draw(&probabilities, &mut roulette)).collect();
        records.push(GenerationRecord {
            generation,
            total_steps: total,
            allocation,
            slot_returns,
            fitness,
            iterations,
            migrated,
            scores,
            probabilities,
        });
        observer.progress(total);
        if total >= next_eval || total >= config.total_steps {
            let point = evaluator.evaluate(total, &mut |o, a| population.policy_action(o, a))?;
            observer.evaluation(&point);
            curve.push(point);
            next_eval = (total / freq + 1) * freq;
        }
    }
    Ok(CerlResult { curve, generations: records })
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
