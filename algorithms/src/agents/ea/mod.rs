//! The EA agent: ERL's neuroevolution (SSNE), ALGORITHM.md §5, without ERL's DDPG
//! learner and without RL-to-population injection (D-21).
//!
//! A population of N actors `Linear(S,128) → LN-ERL → tanh → Linear(128,128) → LN-ERL →
//! tanh → Linear(128,A) → tanh`, outputs mapped affinely to the action bounds. Fitness is the
//! mean return of `num_evals` noise-free episodes. When every individual has its fitness, one
//! SSNE epoch (§5.4) makes the next generation: elitism, tournament selection, crossover
//! (§5.5) and mutation (§5.6). The agent is driven episode by episode: [`Ea::act`] acts with
//! the individual whose fitness episode is pending, [`Ea::finish_episode`] records its return,
//! so a generation can span C2HRL iterations (D-2).
//!
//! Source: ShawK91/Evolutionary-Reinforcement-Learning @ 14d04a1 (run_erl.py,
//! core/mod_neuro_evo.py).

mod config;
pub mod ssne;
#[cfg(test)]
mod tests;

use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{AgentError, ensure_finite_action};
use crate::env::ActionBounds;
use crate::nn::{Activation, Init, Mlp, Norm};
pub use config::{EaConfig, IterationMode};
use ssne::SsneVariant;

/// What the last SSNE epoch's step 7 did (§5.4): the selected pairs, and how many of them
/// were crossed. Diagnostics only; nothing reads it back.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EpochCounts {
    pub selected_pairs: usize,
    pub selected_pairs_crossed: usize,
}

/// What a completed generation produced.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationSummary {
    pub generation: u64,
    /// Fitness of every individual, by slot.
    pub fitness: Vec<f64>,
    /// The best fitness (f′ for the next generation's HM test, D-17).
    pub max_fitness: f64,
}

/// What acting for a slot needs besides the network: one per episode acting at once.
#[derive(Debug, Clone, Default)]
pub struct ActScratch {
    obs32: Vec<f32>,
    layers: Vec<Vec<f32>>,
}

/// `network`'s output for `obs`, computed in f32 through `obs32` (one slot per observation
/// entry) and `layers`.
fn forward_slot(
    network: &Mlp<f32>,
    obs: &[f64],
    output: &mut [f64],
    obs32: &mut [f32],
    layers: &mut Vec<Vec<f32>>,
) {
    for (o32, &o) in obs32.iter_mut().zip(obs) {
        *o32 = o as f32;
    }
    let out = network.forward_one(obs32, layers);
    for (a, &y) in output.iter_mut().zip(out) {
        *a = f64::from(y);
    }
}

/// The EA agent; serialises with its population, the generation in progress and its
/// operator stream's position.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Ea {
    config: EaConfig,
    bounds: ActionBounds,
    population: Vec<Mlp<f32>>,
    /// Fitness of the current generation so far.
    fitness: Vec<f64>,
    /// The individual whose fitness episodes are running, its episodes so far and their sum.
    pending: usize,
    pending_episodes: usize,
    pending_return: f64,
    /// The slot holding the champion of the last completed generation (slot 0 before).
    champion: usize,
    previous_max: f64,
    generations: u64,
    env_steps: usize,
    operators: ChaCha8Rng,
    #[serde(with = "crate::scratch::vec")]
    obs32: Vec<f32>,
    #[serde(skip)]
    scratch: Vec<Vec<f32>>,
    /// Step 7 of the last epoch (diagnostics; a resumed run starts it afresh).
    #[serde(skip)]
    last_epoch: EpochCounts,
}

impl Ea {
    /// A fresh population; networks from `init`, SSNE's random choices from `operators`.
    #[must_use]
    pub fn new(
        config: EaConfig,
        obs_dim: usize,
        bounds: ActionBounds,
        init: &mut ChaCha8Rng,
        operators: ChaCha8Rng,
    ) -> Self {
        let sizes: Vec<usize> =
            std::iter::once(obs_dim).chain(config.hidden.iter().copied()).chain([bounds.low.len()]).collect();
        let population = (0..config.pop_size)
            .map(|_| match config.variant {
                SsneVariant::Erl => {
                    Mlp::with_sizes(&sizes, Activation::Tanh, Norm::Erl, Activation::Tanh, Init::Torch, init)
                }
                SsneVariant::Cerl => Mlp::with_sizes(
                    &sizes,
                    Activation::Elu,
                    Norm::Std,
                    Activation::Sigmoid,
                    Init::Torch,
                    init,
                )
                .with_norm_after_activation(),
            })
            .collect();
        Self {
            fitness: vec![0.0; config.pop_size],
            config,
            bounds,
            population,
            pending: 0,
            pending_episodes: 0,
            pending_return: 0.0,
            champion: 0,
            previous_max: f64::NEG_INFINITY,
            generations: 0,
            env_steps: 0,
            operators,
            obs32: vec![0.0; obs_dim],
            scratch: Vec::new(),
            last_epoch: EpochCounts::default(),
        }
    }

    #[must_use]
    pub fn config(&self) -> &EaConfig {
        &self.config
    }

    #[must_use]
    pub fn population(&self) -> &[Mlp<f32>] {
        &self.population
    }

    /// Environment steps taken by fitness episodes.
    #[must_use]
    pub fn env_steps(&self) -> usize {
        self.env_steps
    }

    /// Completed generations.
    #[must_use]
    pub fn generations(&self) -> u64 {
        self.generations
    }

    /// f′: the best fitness of the previous completed generation (−∞ before the first).
    #[must_use]
    pub fn previous_max(&self) -> f64 {
        self.previous_max
    }

    /// What the last epoch's selected-pair crossover did.
    #[must_use]
    pub fn last_epoch(&self) -> EpochCounts {
        self.last_epoch
    }

    /// The slot of the representative policy (champion of the last completed generation).
    #[must_use]
    pub fn champion(&self) -> usize {
        self.champion
    }

    /// Slot `slot`'s raw output: tanh in [−1, 1] (ERL) or sigmoid in [0, 1] (CERL, whose
    /// memory stores these unit actions).
    pub fn raw_action(&mut self, slot: usize, obs: &[f64], output: &mut [f64]) {
        forward_slot(&self.population[slot], obs, output, &mut self.obs32, &mut self.scratch);
    }

    /// Slot `slot`'s noise-free action in environment units: the output mapped affinely onto
    /// [low, high] (D-36).
    pub fn act_with(&mut self, slot: usize, obs: &[f64], action: &mut [f64]) {
        self.raw_action(slot, obs, action);
        self.to_bounds(action);
    }

    /// [`Self::act_with`], computed in `scratch` instead of the agent's own buffers, so that
    /// episodes of several slots can act at once (each with its own scratch).
    pub fn act_in(&self, slot: usize, obs: &[f64], action: &mut [f64], scratch: &mut ActScratch) {
        scratch.obs32.resize(obs.len(), 0.0);
        forward_slot(&self.population[slot], obs, action, &mut scratch.obs32, &mut scratch.layers);
        self.to_bounds(action);
    }

    /// Raw outputs to environment units (D-36).
    fn to_bounds(&self, action: &mut [f64]) {
        let erl = self.config.variant == SsneVariant::Erl;
        for (a, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
            let unit = if erl { (*a + 1.0) * 0.5 } else { *a };
            *a = lo + unit * (hi - lo);
        }
    }

    /// The slot of each fitness episode the current generation has still to run, in order.
    #[must_use]
    pub fn episodes_left(&self) -> Vec<usize> {
        let evals = self.config.num_evals;
        let mut slots = vec![self.pending; evals.saturating_sub(self.pending_episodes)];
        for slot in self.pending + 1..self.config.pop_size {
            slots.extend(std::iter::repeat_n(slot, evals));
        }
        slots
    }

    /// Counts `steps` fitness-episode steps acted elsewhere (by [`Self::act_in`]).
    pub fn count_steps(&mut self, steps: usize) {
        self.env_steps += steps;
    }

    /// The pending individual's noise-free action (a fitness-episode step); counts the step.
    pub fn act(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.act_with(self.pending, obs, action);
        ensure_finite_action("ea", self.env_steps, action)?;
        self.env_steps += 1;
        Ok(())
    }

    /// The representative as a stand-alone policy, computing what [`Self::policy_action`] does.
    #[must_use]
    pub fn deterministic_policy(&self) -> crate::policy::DeterministicPolicy {
        crate::policy::DeterministicPolicy {
            agent: "ea".into(),
            networks: vec![self.population[self.champion].clone()],
            map: crate::policy::ActionMap::Affine {
                bounds: self.bounds.clone(),
                symmetric_output: self.config.variant == SsneVariant::Erl,
            },
        }
    }

    /// The representative's action: what evaluation computes with [`Self::deterministic_policy`].
    pub fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.act_with(self.champion, obs, action);
        ensure_finite_action("ea", self.env_steps, action)
    }

    /// Whether a generation's fitness episodes have started and not all finished.
    #[must_use]
    pub fn mid_generation(&self) -> bool {
        self.pending > 0 || self.pending_episodes > 0
    }

    /// Records the return of the fitness episode just finished. When it completes a
    /// generation, runs the SSNE epoch and returns the generation's summary.
    pub fn finish_episode(&mut self, episode_return: f64) -> Option<GenerationSummary> {
        self.pending_return += episode_return;
        self.pending_episodes += 1;
        if self.pending_episodes < self.config.num_evals {
            return None;
        }
        self.fitness[self.pending] = self.pending_return / self.pending_episodes as f64;
        self.pending += 1;
        self.pending_episodes = 0;
        self.pending_return = 0.0;
        if self.pending < self.config.pop_size {
            return None;
        }
        let fitness = self.fitness.clone();
        let max_fitness = self.evolve(&fitness, &[]);
        self.pending = 0;
        Some(GenerationSummary { generation: self.generations, fitness, max_fitness })
    }

    /// Ends a generation with the given fitness of every slot: one SSNE epoch, with CERL's
    /// `migrants` (learner actors' parameters) if any. Returns the generation's best fitness.
    ///
    /// # Panics
    /// If `fitness` does not have one value per slot.
    pub fn evolve(&mut self, fitness: &[f64], migrants: &[Vec<f32>]) -> f64 {
        assert_eq!(fitness.len(), self.config.pop_size, "one fitness per individual");
        let max_fitness = fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.champion = self.epoch(fitness, migrants);
        self.previous_max = max_fitness;
        self.generations += 1;
        max_fitness
    }

    /// One SSNE epoch (§5.4; CERL's differences §6.5) given every slot's fitness; returns
    /// the champion's new slot.
    fn epoch(&mut self, fitness: &[f64], migrants: &[Vec<f32>]) -> usize {
        let n = self.config.pop_size;
        let elites = self.config.elites().min(n);
        // 1–2. Rank slots best first (ties by slot); the top e are the elites.
        let mut ranked: Vec<usize> = (0..n).collect();
        ranked.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
        // 3. Tournament selection (CERL: as many fewer draws as there are migrants);
        //    duplicates removed (`list(set(…))`: ascending order for small integers); an odd
        //    list gets one random member again (CERL: the last one).
        let mut selected: Vec<usize> = (0..n.saturating_sub(elites + migrants.len()))
            .map(|_| {
                let best_rank = (0..self.config.tournament_size)
                    .map(|_| self.operators.random_range(0..n))
                    .min()
                    .unwrap_or(0);
                ranked[best_rank]
            })
            .collect();
        selected.sort_unstable();
        selected.dedup();
        if selected.len() % 2 == 1 {
            let extra = match self.config.variant {
                SsneVariant::Erl => selected[self.operators.random_range(0..selected.len())],
                SsneVariant::Cerl => selected[selected.len() - 1],
            };
            selected.push(extra);
        }
        // 4. Unselected: neither elite nor selected, shuffled.
        let mut unselected: Vec<usize> =
            (0..n).filter(|slot| !ranked[..elites].contains(slot) && !selected.contains(slot)).collect();
        unselected.shuffle(&mut self.operators);
        // CERL's migration, before elitism: each learner actor overwrites the next unselected slot.
        for migrant in migrants {
            if unselected.is_empty() {
                break;
            }
            let slot = unselected.remove(0);
            self.population[slot].params_mut().copy_from_slice(migrant);
        }
        // 5. Elitism: each elite, best first, is copied into the next unselected slot (or
        //    the first selected one when none is left).
        let mut new_elites = Vec::with_capacity(elites);
        for &elite in &ranked[..elites] {
            let replacee = if unselected.is_empty() { selected.remove(0) } else { unselected.remove(0) };
            self.copy(elite, replacee);
            new_elites.push(replacee);
        }
        // 6. Remaining unselected slots, in pairs: a new elite's copy crossed with a selected one's.
        if unselected.len() % 2 == 1 {
            let extra = unselected[self.operators.random_range(0..unselected.len())];
            unselected.push(extra);
        }
        for pair in unselected.chunks_exact(2) {
            let from_elite = new_elites[self.operators.random_range(0..new_elites.len())];
            let parents = if selected.is_empty() { &new_elites } else { &selected };
            let from_selected = parents[self.operators.random_range(0..parents.len())];
            self.copy(from_elite, pair[0]);
            self.copy(from_selected, pair[1]);
            self.crossover(pair[0], pair[1]);
        }
        // 7. Selected pairs are crossed with probability crossover_prob (0 by default).
        self.last_epoch = EpochCounts { selected_pairs: selected.len() / 2, selected_pairs_crossed: 0 };
        for pair in selected.chunks_exact(2) {
            if self.operators.random::<f64>() < self.config.crossover_prob {
                self.crossover(pair[0], pair[1]);
                self.last_epoch.selected_pairs_crossed += 1;
            }
        }
        // 8. Every slot but the new elites is mutated with probability mutation_prob.
        for slot in 0..n {
            if !new_elites.contains(&slot) && self.operators.random::<f64>() < self.config.mutation_prob {
                self.mutate(slot);
            }
        }
        // 9. The champion is the new-elite slot that received the best individual.
        new_elites[0]
    }

    fn copy(&mut self, from: usize, to: usize) {
        if from != to {
            let source = self.population[from].params().to_vec();
            self.population[to].params_mut().copy_from_slice(&source);
        }
    }

    /// Crossover (§5.5 / §6.5), in place on slots `i` and `j`.
    fn crossover(&mut self, i: usize, j: usize) {
        if i == j {
            return;
        }
        let (a, b) = if i < j {
            let (head, tail) = self.population.split_at_mut(j);
            (&mut head[i], &mut tail[0])
        } else {
            let (head, tail) = self.population.split_at_mut(i);
            (&mut tail[0], &mut head[j])
        };
        ssne::crossover(self.config.variant, a, b, &mut self.operators);
    }

    /// Mutation (§5.6 / §6.5) of slot `slot`.
    fn mutate(&mut self, slot: usize) {
        ssne::mutate(&self.config, &mut self.population[slot], &mut self.operators);
    }
}
