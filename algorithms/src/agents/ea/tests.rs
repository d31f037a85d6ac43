//! The EA agent's tests: SSNE's invariants, the epoch, and determinism.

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

/// Appendix A: the best individual survives unchanged in the champion slot; f′ is the
/// generation's best fitness.
#[test]
fn the_best_individual_survives_unchanged_as_champion() {
    let mut ea = ea("hopper");
    let scores = [5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0, 0.0, 4.0, 6.0];
    let best_before = ea.population[2].params().to_vec();
    let summary = complete_generation(&mut ea, &scores);
    assert_eq!(summary.max_fitness, 9.0);
    assert_eq!(ea.previous_max(), 9.0);
    assert_eq!(ea.population[ea.champion()].params(), best_before.as_slice());
    assert_eq!(ea.generations(), 1);
}

/// Appendix A: the population stays N across epochs, as the generations see it: every
/// generation after an epoch takes exactly N × num_evals fitness episodes, one fitness per
/// individual, and acts through N networks of the original shape.
#[test]
fn every_generation_after_an_epoch_evaluates_all_n_individuals() {
    let mut ea = ea("walker2d"); // 3 fitness episodes per individual
    let n = ea.config.pop_size;
    let shape = ea.population[0].params().len();
    for generation in 0..3 {
        let mut episodes = 0;
        let summary = loop {
            episodes += 1;
            if let Some(summary) = ea.finish_episode((generation * 100 + episodes) as f64) {
                break summary;
            }
            assert!(episodes <= n * ea.config.num_evals, "the generation does not end after N individuals");
        };
        assert_eq!(episodes, n * ea.config.num_evals, "generation {generation}");
        assert_eq!(summary.fitness.len(), n);
        assert!(summary.fitness.iter().all(|f| f.is_finite()), "every individual was evaluated");
        assert!(ea.population.iter().all(|p| p.params().len() == shape));
    }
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
    // one (Appendix A), however many pairs the tournaments select.
    let fitness: Vec<f64> = (0..10).map(f64::from).collect();
    let mut erl = ea("hopper");
    assert_eq!(erl.config.crossover_prob, 0.0, "ERL's default");
    let mut pairs = 0;
    for _ in 0..20 {
        erl.evolve(&fitness, &[]);
        pairs += erl.last_epoch().selected_pairs;
        assert_eq!(erl.last_epoch().selected_pairs_crossed, 0, "ERL crossed a selected pair");
    }
    assert!(pairs > 0, "the tournaments selected no pair to test with");
    let mut cerl = cerl_ea();
    cerl.config.crossover_prob = 1.0;
    cerl.evolve(&fitness, &[]);
    let counts = cerl.last_epoch();
    assert!(
        counts.selected_pairs > 0 && counts.selected_pairs_crossed == counts.selected_pairs,
        "{counts:?}"
    );
}
