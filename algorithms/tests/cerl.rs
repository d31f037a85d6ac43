//! CERL's generation loop (ALGORITHM.md §6.6) on the pendulum, with small networks.

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Td3, Td3Config};
use algorithms::env::{Env, Pendulum};
use algorithms::evaluation::{BudgetRule, Evaluator, StartStates};
use algorithms::methods::cerl::{Cerl, CerlConfig, CerlResult, CerlStreams};
use algorithms::methods::{Silent, run_to_end};
use algorithms::seeding::stream;

/// 3 generations of 20 pendulum episodes (200 steps each): 12,000 frames.
fn config() -> CerlConfig {
    CerlConfig { burn_in: 1_000, migration_period: 2, total_steps: 12_000, ..CerlConfig::default() }
}

fn run(config: &CerlConfig, seed: u64) -> CerlResult {
    let mut env = Pendulum::new();
    let bounds = env.action_bounds().clone();
    let learners = config
        .gammas
        .iter()
        .enumerate()
        .map(|(k, &gamma)| {
            let small = Td3Config { hidden: vec![16, 16], batch_size: 32, ..Td3Config::cerl(gamma) };
            Td3::new(small, 3, bounds.clone(), AgentStreams::new(seed, &format!("cerl/learner{k}")))
        })
        .collect();
    let population = Ea::new(
        EaConfig { hidden: vec![16, 16], ..EaConfig::cerl() },
        3,
        bounds,
        &mut stream(seed, "cerl/population/init"),
        stream(seed, "cerl/population/operators"),
    );
    let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 2, StartStates::SameEachEvaluation, seed);
    let streams = CerlStreams {
        reset: stream(seed, "env/reset"),
        noise: stream(seed, "cerl/noise"),
        allocation: stream(seed, "cerl/allocation"),
    };
    let mut run = Cerl::new(config, learners, population, (3, 1), streams, (5_000, BudgetRule::FinishUnit));
    run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).unwrap()
}

#[test]
fn the_generation_loop_follows_section_6_6() {
    let config = config();
    let result = run(&config, 0);
    let g = &result.generations;
    assert_eq!(g.len(), 3);
    // Every frame counts: 20 episodes of 200 steps per generation.
    assert_eq!(g.iter().map(|r| r.total_steps).collect::<Vec<_>>(), vec![4_000, 8_000, 12_000]);
    // Generation 1: slot i → learner i mod 4 (§6.4), and no training yet (the buffer is empty).
    assert_eq!(g[0].allocation, vec![0, 1, 2, 3, 0, 1, 2, 3, 0, 1]);
    assert_eq!(g[0].iterations, 0);
    // Later: as many iterations as frames arrived since the last training (1.0 per frame).
    assert_eq!((g[1].iterations, g[2].iterations), (4_000, 4_000));
    // Migration every `migration_period` generations.
    assert_eq!(g.iter().map(|r| r.migrated).collect::<Vec<_>>(), vec![false, true, false]);
    for record in g {
        assert_eq!(record.fitness.len(), 10);
        assert_eq!(record.slot_returns.len(), 10);
        assert!((record.probabilities.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(record.scores.iter().all(|u| u.is_finite()));
    }
    // Evaluations: step 0, then the first generation end at or after 5k and 10k, and the end.
    assert_eq!(result.curve.iter().map(|p| p.env_steps).collect::<Vec<_>>(), vec![0, 8_000, 12_000]);
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_does_not() {
    let config = CerlConfig { total_steps: 8_000, ..config() };
    let (a, b, c) = (run(&config, 1), run(&config, 1), run(&config, 2));
    assert_eq!(a, b);
    assert_ne!(a.generations[0].fitness, c.generations[0].fitness);
}

/// The four learners train side by side on however many threads the pool has; the run is
/// the same whatever that number.
#[test]
fn the_run_does_not_depend_on_the_threads_its_learners_train_on() {
    let config = CerlConfig { total_steps: 8_000, ..config() };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&config, 3))
    };
    let one = on(1);
    assert!(one.generations[1].iterations > 0, "the learners trained");
    assert_eq!(on(3), one);
    assert_eq!(on(4), one);
}

/// D-32's quirk: the reference clips a learner's noisy [0, 1]-unit action to the
/// environment's bounds ([-1, 1] for the MuJoCo tasks), so a unit action can leave [0, 1];
/// the default clips it to [0, 1].
#[test]
fn noisy_unit_actions_are_clipped_to_0_1_or_to_the_env_bounds() {
    use algorithms::methods::cerl::noisy_unit;
    assert_eq!(noisy_unit(0.95, 0.2, None), 1.0);
    assert_eq!(noisy_unit(0.05, -0.2, None), 0.0);
    assert!((noisy_unit(0.95, 0.2, Some((-1.0, 1.0))) - 1.0).abs() < 1e-15);
    assert!(
        (noisy_unit(0.05, -0.2, Some((-1.0, 1.0))) + 0.15).abs() < 1e-12,
        "below 0 inside the env bounds"
    );
    assert_eq!(noisy_unit(0.5, -3.0, Some((-1.0, 1.0))), -1.0);
    assert_eq!(noisy_unit(0.5, 0.1, None), noisy_unit(0.5, 0.1, Some((-1.0, 1.0))), "inside both: unchanged");
}
