//! The EA agent: ERL's neuroevolution (SSNE), spec/ALGORITHMS.md §5, without ERL's DDPG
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

use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::ssne::{self, SsneVariant};
use super::{AgentError, ensure_finite_action};
use crate::env::ActionBounds;
use crate::nn::{Activation, Init, Mlp, Norm};

/// SSNE's hyper-parameters (`ea.*` keys, §5.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EaConfig {
    /// Population size N. 10.
    pub pop_size: usize,
    /// Elite fraction; elites e = max(1, ⌊fraction·N⌋). Per task (§2): Hopper 0.3, Walker2d
    /// 0.2, Ant 0.3, others 0.1.
    pub elite_fraction: f64,
    /// Fitness episodes per individual. Per task (§2): Hopper 5, Walker2d 3, others 1.
    pub num_evals: usize,
    /// Tournament size. 3.
    pub tournament_size: usize,
    /// Crossover probability of selected pairs. 0.0.
    pub crossover_prob: f64,
    /// Probability that a non-elite individual is mutated. 0.9.
    pub mutation_prob: f64,
    /// Fraction of a matrix's entries perturbed at most. 0.1.
    pub mut_frac: f64,
    /// Relative noise of an ordinary mutation. 0.1.
    pub mut_strength: f64,
    /// Probability and relative noise of a super-mutation. 0.05 and 10.
    pub super_mut_prob: f64,
    pub super_mut_strength: f64,
    /// Probability of a reset to N(0, 1) (after the super-mutation window). 0.05.
    pub reset_prob: f64,
    /// Weights are clamped to ±weight_limit. 1e6.
    pub weight_limit: f64,
    /// Hidden sizes. 128, 128 (CERL: 400, 300).
    pub hidden: Vec<usize>,
    /// At least this many elites. 1 (CERL: 2).
    pub min_elites: usize,
    /// ERL's SSNE, or CERL's (architecture, operators, migration; §6.5).
    pub variant: SsneVariant,
}

impl EaConfig {
    /// ERL's values for `task` (our task names; ERL's default branch for the others, D-31).
    #[must_use]
    pub fn for_task(task: &str) -> Self {
        let (elite_fraction, num_evals) = match task {
            "hopper" => (0.3, 5),
            "walker2d" => (0.2, 3),
            "ant" => (0.3, 1),
            _ => (0.1, 1),
        };
        Self {
            pop_size: 10,
            elite_fraction,
            num_evals,
            tournament_size: 3,
            crossover_prob: 0.0,
            mutation_prob: 0.9,
            mut_frac: 0.1,
            mut_strength: 0.1,
            super_mut_prob: 0.05,
            super_mut_strength: 10.0,
            reset_prob: 0.05,
            weight_limit: 1e6,
            hidden: vec![128, 128],
            min_elites: 1,
            variant: SsneVariant::Erl,
        }
    }

    /// CERL's population (§6.1, §6.5; intel/cerl @ 3f6909f, `cerl.ea_constants = icml2019`):
    /// 10 actors `linear → ELU → LN-STD` (400, 300) with a sigmoid output, 2 elites, selected
    /// pairs crossed with probability 0.15, mutation fraction 0.05, reset window 0.02, clamp ±1e7.
    #[must_use]
    pub fn cerl() -> Self {
        Self {
            pop_size: 10,
            elite_fraction: 0.2,
            num_evals: 1,
            tournament_size: 3,
            crossover_prob: 0.15,
            mutation_prob: 0.9,
            mut_frac: 0.05,
            mut_strength: 0.1,
            super_mut_prob: 0.05,
            super_mut_strength: 10.0,
            reset_prob: 0.02,
            weight_limit: 1e7,
            hidden: vec![400, 300],
            min_elites: 2,
            variant: SsneVariant::Cerl,
        }
    }

    /// Number of elites e = max(min_elites, ⌊elite_fraction · N⌋).
    #[must_use]
    pub fn elites(&self) -> usize {
        ((self.elite_fraction * self.pop_size as f64).floor() as usize).max(self.min_elites)
    }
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

    /// The slot of the representative policy (champion of the last completed generation).
    #[must_use]
    pub fn champion(&self) -> usize {
        self.champion
    }

    /// Slot `slot`'s raw output: tanh in [−1, 1] (ERL) or sigmoid in [0, 1] (CERL, whose
    /// memory stores these unit actions).
    pub fn raw_action(&mut self, slot: usize, obs: &[f64], output: &mut [f64]) {
        for (o32, &o) in self.obs32.iter_mut().zip(obs) {
            *o32 = o as f32;
        }
        let out = self.population[slot].forward_one(&self.obs32, &mut self.scratch);
        for (a, &y) in output.iter_mut().zip(out) {
            *a = f64::from(y);
        }
    }

    /// Slot `slot`'s noise-free action in environment units: the output mapped affinely onto
    /// [low, high] (D-36).
    pub fn act_with(&mut self, slot: usize, obs: &[f64], action: &mut [f64]) {
        self.raw_action(slot, obs, action);
        let erl = self.config.variant == SsneVariant::Erl;
        for (a, (lo, hi)) in action.iter_mut().zip(self.bounds.low.iter().zip(&self.bounds.high)) {
            let unit = if erl { (*a + 1.0) * 0.5 } else { *a };
            *a = lo + unit * (hi - lo);
        }
    }

    /// The pending individual's noise-free action (a fitness-episode step); counts the step.
    pub fn act(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.act_with(self.pending, obs, action);
        ensure_finite_action("ea", self.env_steps, action)?;
        self.env_steps += 1;
        Ok(())
    }

    /// The representative's action, for evaluation (not counted).
    pub fn policy_action(&mut self, obs: &[f64], action: &mut [f64]) -> Result<(), AgentError> {
        self.act_with(self.champion, obs, action);
        ensure_finite_action("ea", self.env_steps, action)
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
        for pair in selected.chunks_exact(2) {
            if self.operators.random::<f64>() < self.config.crossover_prob {
                self.crossover(pair[0], pair[1]);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::TensorKind;
    use crate::seeding::stream;

    fn ea(task: &str) -> Ea {
        let bounds = ActionBounds { low: vec![-1.0; 2], high: vec![1.0; 2] };
        let config = EaConfig { hidden: vec![16, 16], ..EaConfig::for_task(task) };
        Ea::new(config, 3, bounds, &mut stream(0, "ea/init"), stream(0, "ea/operators"))
    }

    /// Runs a generation in which slot k scores `scores[k]` on every episode.
    fn complete_generation(ea: &mut Ea, scores: &[f64]) -> GenerationSummary {
        for &score in scores {
            for episode in 0..ea.config.num_evals {
                let summary = ea.finish_episode(score);
                if let Some(summary) = summary {
                    assert_eq!(episode + 1, ea.config.num_evals);
                    return summary;
                }
            }
        }
        panic!("the generation did not complete");
    }

    #[test]
    fn elites_per_task_follow_erl() {
        let elites: Vec<usize> = ["hopper", "ant", "walker2d", "halfcheetah", "humanoid", "swimmer"]
            .iter()
            .map(|t| EaConfig::for_task(t).elites())
            .collect();
        assert_eq!(elites, vec![3, 3, 2, 1, 1, 1]);
    }

    /// Appendix A: the best individual survives unchanged in the champion slot; the
    /// population keeps its size; f′ is the generation's best fitness.
    #[test]
    fn the_best_individual_survives_unchanged_as_champion() {
        let mut ea = ea("hopper");
        let scores = [5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0, 0.0, 4.0, 6.0];
        let best_before = ea.population[2].params().to_vec();
        let summary = complete_generation(&mut ea, &scores);
        assert_eq!(summary.max_fitness, 9.0);
        assert_eq!(ea.previous_max(), 9.0);
        assert_eq!(ea.population.len(), 10);
        assert_eq!(ea.population[ea.champion()].params(), best_before.as_slice());
        assert_eq!(ea.generations(), 1);
    }

    #[test]
    fn fitness_is_the_mean_of_num_evals_episodes() {
        let mut ea = ea("walker2d"); // 3 fitness episodes per individual
        for r in [1.0, 2.0, 6.0] {
            assert!(ea.finish_episode(r).is_none());
        }
        assert_eq!(ea.fitness[0], 3.0);
        assert_eq!(ea.pending, 1);
    }

    #[test]
    fn mutation_changes_weights_only_never_biases_or_norm_parameters() {
        let mut ea = ea("halfcheetah");
        let before = ea.population[0].params().to_vec();
        for _ in 0..20 {
            ea.mutate(0);
        }
        let after = ea.population[0].params();
        let mut weights_changed = false;
        for tensor in ea.population[0].tensors() {
            let changed = (tensor.offset..tensor.offset + tensor.len()).any(|i| before[i] != after[i]);
            if tensor.kind == TensorKind::Weight {
                weights_changed |= changed;
            } else {
                assert!(!changed, "{tensor:?} was mutated");
            }
        }
        assert!(weights_changed);
    }

    #[test]
    fn crossover_only_exchanges_values_between_the_two_parents() {
        let mut ea = ea("halfcheetah");
        let (a, b) = (ea.population[0].params().to_vec(), ea.population[1].params().to_vec());
        ea.crossover(0, 1);
        for (k, (&x, &y)) in ea.population[0].params().iter().zip(ea.population[1].params()).enumerate() {
            assert!(x == a[k] || x == b[k]);
            assert!(y == a[k] || y == b[k]);
        }
    }

    #[test]
    fn the_same_streams_give_the_same_generations() {
        let scores = [5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0, 0.0, 4.0, 6.0];
        let run = || {
            let mut ea = ea("swimmer");
            for _ in 0..3 {
                complete_generation(&mut ea, &scores);
            }
            ea.population.iter().map(|p| p.params().to_vec()).collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn actions_span_the_bounds_affinely() {
        let bounds = ActionBounds { low: vec![-0.4, 0.0], high: vec![0.4, 2.0] };
        let mut ea = Ea::new(EaConfig::for_task("humanoid"), 3, bounds, &mut stream(1, "i"), stream(1, "o"));
        let mut action = [0.0; 2];
        ea.act(&[0.1, -0.2, 0.3], &mut action).unwrap();
        assert!((-0.4..=0.4).contains(&action[0]) && (0.0..=2.0).contains(&action[1]), "{action:?}");
        assert_eq!(ea.env_steps(), 1);
    }

    fn cerl_ea() -> Ea {
        let bounds = ActionBounds { low: vec![-1.0, 0.0], high: vec![1.0, 2.0] };
        let config = EaConfig { hidden: vec![16, 16], ..EaConfig::cerl() };
        Ea::new(config, 3, bounds, &mut stream(0, "cerl/init"), stream(0, "cerl/operators"))
    }

    #[test]
    fn cerl_population_acts_through_a_sigmoid_onto_the_bounds() {
        let mut ea = cerl_ea();
        assert_eq!(ea.config.elites(), 2);
        let (mut raw, mut env) = ([0.0; 2], [0.0; 2]);
        ea.raw_action(3, &[0.5, -0.5, 0.1], &mut raw);
        ea.act_with(3, &[0.5, -0.5, 0.1], &mut env);
        assert!(raw.iter().all(|y| (0.0..=1.0).contains(y)), "{raw:?}");
        assert!((env[0] - (-1.0 + 2.0 * raw[0])).abs() < 1e-12 && (env[1] - 2.0 * raw[1]).abs() < 1e-12);
    }

    /// §6.5: migrants overwrite population slots (they are not elites, so they may be mutated
    /// afterwards — but the champion is still the best individual, unchanged).
    #[test]
    fn cerl_migrants_enter_the_population_and_the_best_survives() {
        let mut ea = cerl_ea();
        let best_before = ea.population[4].params().to_vec();
        let migrant = vec![0.25_f32; best_before.len()];
        let fitness = [1.0, 2.0, 3.0, 4.0, 10.0, 5.0, 6.0, 7.0, 8.0, 0.0];
        let max = ea.evolve(&fitness, &[migrant.clone(), migrant.clone()]);
        assert_eq!(max, 10.0);
        assert_eq!(ea.population[ea.champion()].params(), best_before.as_slice());
        // Each migrant lands in a slot; a mutation changes at most a few entries of it.
        let near_migrant = ea
            .population
            .iter()
            .filter(|p| p.params().iter().filter(|&&w| w == 0.25).count() > best_before.len() / 2)
            .count();
        assert!(near_migrant >= 1, "a migrant should be in the population");
    }

    #[test]
    fn cerl_mutation_also_reaches_vectors_erl_never_does() {
        let mut ea = cerl_ea();
        let tensors = ea.population[0].tensors();
        let vectors_changed = |before: &[f32], after: &[f32]| {
            tensors
                .iter()
                .filter(|t| t.kind != TensorKind::Weight)
                .any(|t| (t.offset..t.offset + t.len()).any(|i| before[i] != after[i]))
        };
        let before = ea.population[0].params().to_vec();
        for _ in 0..300 {
            ea.mutate(0);
        }
        assert!(vectors_changed(&before, ea.population[0].params()));
    }

    #[test]
    fn cerl_crosses_selected_pairs_and_erl_with_probability_zero_does_not() {
        // With crossover_prob 1 every selected pair is crossed; ERL's default 0 never crosses
        // one (Appendix A) — checked through the operator count on a fixed generation.
        let fitness: Vec<f64> = (0..10).map(f64::from).collect();
        let run = |crossover_prob: f64| {
            let mut ea = cerl_ea();
            ea.config.crossover_prob = crossover_prob;
            ea.config.mutation_prob = 0.0;
            let before: Vec<Vec<f32>> = ea.population.iter().map(|p| p.params().to_vec()).collect();
            ea.evolve(&fitness, &[]);
            ea.population.iter().zip(&before).filter(|(p, b)| p.params() != b.as_slice()).count()
        };
        assert!(run(1.0) > run(0.0));
    }
}
