//! C2HRL's selection loop (§7.5, §7.9–7.10): the forced generation, then one iteration per
//! generation of the agent with the largest UCB score, and the per-iteration log (§7.13) that
//! Table 3 is computed from. It runs over any [`Competitors`], so it is tested on scripted
//! fitness as well as on real agents.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{C2hrlConfig, C2hrlResult};
use crate::evaluation::EvalPoint;
use crate::methods::{Advance, MethodError, Observer, Pause, Record};
use rand_chacha::ChaCha8Rng;

use super::config::{FitnessSource, InitFitness, ReportedPolicy};
use super::ucb::{AgentStatus, VisitUnit, select, update_status};

/// One iteration of one agent (§7.13): the record Table 3 is computed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    pub generation: usize,
    pub agent: usize,
    pub agent_name: String,
    pub forced: bool,
    pub steps: usize,
    pub episodes: usize,
    /// T_total after the iteration.
    pub total_steps: usize,
    /// t_i and y_i after the iteration.
    pub agent_steps: usize,
    pub agent_visits: usize,
    /// f, ĝ_i, p_i and v_i after the iteration.
    pub fitness: f64,
    pub scaled_growth: f64,
    pub growth: f64,
    pub classic: f64,
    /// U_j of every agent and the choice, from the SELECT after this iteration's generation.
    pub scores: Vec<f64>,
    pub chosen: usize,
    pub shared_len: usize,
    pub high_value_len: usize,
    pub admitted_to_high_value: usize,
    /// Fraction of this iteration's minibatch samples drawn from HM (of its minibatches,
    /// under the default `hm.mix = whole_batch`).
    pub high_value_batch_fraction: f64,
    /// Wall-clock seconds (informational: the only field that differs between reruns; an
    /// iteration resumed from a checkpoint counts its time since the resume).
    pub wall_seconds: f64,
}

/// What one iteration of one agent produced.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationOutcome {
    pub steps: usize,
    pub episodes: usize,
    /// FITNESS after the iteration (§7.8).
    pub fitness: EvalPoint,
    /// The mean and the best return of the iteration's own episodes (D-5's alternatives).
    pub train_mean_return: f64,
    pub train_max_return: f64,
    pub shared_len: usize,
    pub high_value_len: usize,
    pub admitted_to_high_value: usize,
    pub high_value_batch_fraction: f64,
}

/// What the selection loop needs of the pool.
pub trait Competitors {
    /// Pool size.
    fn agents(&self) -> usize;
    /// Agent `index`'s name.
    fn name(&self, index: usize) -> &str;
    /// Runs (or, after a pause, continues) one iteration of agent `index`: complete episodes
    /// until `budget` steps (D-3), then its evaluation. `status` is the pool's state before the
    /// iteration (HM threshold, D-16). `None` if `pause` stopped it.
    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        status: &[AgentStatus],
        pause: &mut dyn Pause,
    ) -> Result<Option<IterationOutcome>, MethodError>;
}

/// The selection loop's state (§7.5): statuses, the curve and log so far, and where in the
/// current generation it is.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Selection {
    status: Vec<AgentStatus>,
    latest: Vec<EvalPoint>,
    curve: Vec<EvalPoint>,
    records: Vec<IterationRecord>,
    total: usize,
    generation: usize,
    chosen: Option<usize>,
    /// The generation in progress: its first record, and the next agent to consider.
    in_generation: Option<(usize, usize)>,
    /// Draws for `ucb.tie_break = random` (used only on a tie).
    tie_break: ChaCha8Rng,
    /// Whose score the curve reports (D-24).
    reported: ReportedPolicy,
}

impl Selection {
    /// The loop before its first generation, from the untrained agents' evaluations (the
    /// initial F_i as `c2hrl.init_fitness` says, D-6), drawing tie breaks from `tie_break`.
    pub fn new(
        config: &C2hrlConfig,
        initial: Vec<EvalPoint>,
        tie_break: ChaCha8Rng,
        observer: &mut dyn Observer,
    ) -> Self {
        let status = initial
            .iter()
            .map(|p| {
                AgentStatus::new(match config.init_fitness {
                    InitFitness::EvalUntrained => p.mean_return,
                    InitFitness::Zero => 0.0,
                    InitFitness::Undefined => f64::NAN,
                })
            })
            .collect();
        let curve = vec![best_point(&initial, 0)];
        if !config.measured() {
            observer.evaluation(&curve[0]);
        }
        Self {
            status,
            latest: initial,
            curve,
            records: Vec::new(),
            total: 0,
            generation: config.generation_counter_start,
            chosen: None,
            in_generation: None,
            tie_break,
            reported: config.eval_policy,
        }
    }

    /// A forced generation, then one iteration per generation of the agent SELECT chose,
    /// until T_m steps are spent or `pause` says stop.
    pub fn advance(
        &mut self,
        config: &C2hrlConfig,
        competitors: &mut dyn Competitors,
        observer: &mut dyn Observer,
        pause: &mut dyn Pause,
    ) -> Result<Advance<C2hrlResult>, MethodError> {
        // Measured (`eval_policy = deployed`), the run never ends by itself: the measurement
        // stops it at the budget, mid-iteration if need be, and no iteration is cut short.
        let measured = config.measured();
        let open = |total: usize| measured || total < config.total_steps;
        while open(self.total) || self.in_generation.is_some() {
            let (first_record, mut index) = self.in_generation.unwrap_or((self.records.len(), 0));
            while index < competitors.agents() {
                self.in_generation = Some((first_record, index));
                let forced = self.generation < config.fair_generations;
                if open(self.total) && (forced || self.chosen == Some(index)) {
                    let started = Instant::now();
                    let budget = if measured {
                        config.iteration_steps
                    } else {
                        config.iteration_steps.min(config.total_steps - self.total)
                    };
                    let Some(outcome) = competitors.iteration(index, budget, &self.status, pause)? else {
                        return Ok(Advance::Paused);
                    };
                    let record =
                        self.record(config, index, forced, competitors.name(index), &outcome, started);
                    self.records.push(record);
                    self.latest[index] = outcome.fitness;
                    if !measured {
                        let point =
                            EvalPoint { env_steps: self.total, ..self.latest[self.reported_agent()].clone() };
                        observer.evaluation(&point);
                        self.curve.push(point);
                    }
                }
                index += 1;
            }
            // SELECT after every generation (§7.10); its scores go into the generation's records.
            let (scores, next) = select(&self.status, &config.selection, &mut self.tie_break);
            for record in &mut self.records[first_record..] {
                record.scores.clone_from(&scores);
                record.chosen = next;
                observer.record(Record::C2hrlIteration(record));
            }
            self.chosen = Some(next);
            self.generation += 1;
            self.in_generation = None;
        }
        Ok(Advance::Done(C2hrlResult { curve: self.curve.clone(), iterations: self.records.clone() }))
    }

    /// UPDATE_STATUS after agent `index`'s iteration, and its record (scores come at SELECT).
    fn record(
        &mut self,
        config: &C2hrlConfig,
        index: usize,
        forced: bool,
        name: &str,
        outcome: &IterationOutcome,
        started: Instant,
    ) -> IterationRecord {
        self.total += outcome.steps;
        let status = &mut self.status[index];
        status.env_steps += outcome.steps;
        status.visits += match config.selection.visit_unit {
            VisitUnit::Episodes => outcome.episodes,
            VisitUnit::Iterations => 1,
        };
        let fitness = match config.fitness_source {
            FitnessSource::Eval => outcome.fitness.mean_return,
            FitnessSource::TrainMean => outcome.train_mean_return,
            FitnessSource::TrainMax => outcome.train_max_return,
        };
        let terms = update_status(status, fitness, config.growth_horizon(), &config.selection);
        let s = *status;
        IterationRecord {
            generation: self.generation,
            agent: index,
            agent_name: name.to_owned(),
            forced,
            steps: outcome.steps,
            episodes: outcome.episodes,
            total_steps: self.total,
            agent_steps: s.env_steps,
            agent_visits: s.visits,
            fitness: s.fitness,
            scaled_growth: terms.scaled_growth,
            growth: s.growth,
            classic: s.classic.unwrap_or(f64::NAN),
            scores: Vec::new(),
            chosen: index,
            shared_len: outcome.shared_len,
            high_value_len: outcome.high_value_len,
            admitted_to_high_value: outcome.admitted_to_high_value,
            high_value_batch_fraction: outcome.high_value_batch_fraction,
            wall_seconds: started.elapsed().as_secs_f64(),
        }
    }
}

/// The pool's reported score: the best agent's latest evaluation (D-24).
fn best_point(latest: &[EvalPoint], env_steps: usize) -> EvalPoint {
    EvalPoint { env_steps, ..latest[best_agent(latest)].clone() }
}

/// The agent whose latest evaluation is the pool's reported score: the largest, the last in
/// pool order on ties (`Iterator::max_by`).
fn best_agent(latest: &[EvalPoint]) -> usize {
    latest
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.mean_return.total_cmp(&b.1.mean_return))
        .map(|(i, _)| i)
        .expect("the pool is not empty")
}

impl Selection {
    /// The iteration records of the generations that are complete (a generation in
    /// progress has no SELECT yet, so its records have no scores).
    #[must_use]
    pub fn complete_records(&self) -> &[IterationRecord] {
        let end = self.in_generation.map_or(self.records.len(), |(first, _)| first);
        &self.records[..end]
    }

    /// The agent whose policy gave the latest reported score (D-24): the best agent, or the
    /// agent that ran the latest iteration (the best untrained one before any).
    #[must_use]
    pub fn reported_agent(&self) -> usize {
        match (self.reported, self.records.last()) {
            (ReportedPolicy::ChosenAgent, Some(last)) => last.agent,
            _ => best_agent(&self.latest),
        }
    }
}
