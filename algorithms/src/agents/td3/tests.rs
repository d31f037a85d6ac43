//! TD3's tests: presets against their sources, the clipped double-Q target, the delayed
//! actor update, schedules and determinism.

use super::*;
use crate::replay::ReplayMemory;

fn agent(preset: Td3Preset) -> Td3 {
    let config = Td3Config { hidden: vec![8, 8], batch_size: 4, ..Td3Config::preset(preset, "hopper") };
    let bounds = ActionBounds { low: vec![-1.0; 2], high: vec![1.0; 2] };
    Td3::new(config, 3, bounds, AgentStreams::new(0, "td3"))
}

fn memory(reward: f64) -> ReplayMemory {
    let mut memory = ReplayMemory::new(3, 2, 16);
    for i in 0..8 {
        let obs = [f64::from(i), 0.5, -0.5];
        memory.push(&obs, &[0.1, -0.1], reward, &[f64::from(i + 1), 0.5, -0.5], i == 7);
    }
    memory
}

/// Appendix A: in a paper2018 training call of N iterations the actor is updated
/// ⌈N/2⌉ times (k = 0, 2, …); the repo presets update it ⌊n/2⌋ times overall.
/// The composed actor gradient (actor → m·tanh → Q1 → −mean) against central finite
/// differences, compared as whole vectors: f32 and ReLU kinks (one hidden unit near its
/// kink skews all its incoming weights) make single entries noisy, but a wrong sign, a
/// missing factor m or a dropped tanh derivative changes the direction or the norm by
/// O(1). The exact element-wise check of the same composition runs in f64 in
/// tests/gradient_checks.rs.
#[test]
fn the_actor_gradient_matches_finite_differences() {
    for config in [Td3Config::preset(Td3Preset::Paper2018, "hopper"), Td3Config::cerl(0.99)] {
        check_actor_gradient(Td3Config { hidden: vec![8, 8], batch_size: 4, ..config });
    }
}

fn check_actor_gradient(config: Td3Config) {
    let bounds = ActionBounds { low: vec![-0.4; 2], high: vec![0.4; 2] };
    let mut td3 = Td3::new(config, 3, bounds, AgentStreams::new(1, "td3"));
    let memory = memory(1.0);
    (&memory).fill(&mut td3.streams.sample, &mut td3.work.batch);
    td3.actor_gradient();
    let analytic: Vec<f64> = td3.work.actor_grads.iter().map(|&g| f64::from(g)).collect();
    let h = 1e-2_f32;
    let numeric: Vec<f64> = (0..analytic.len())
        .map(|i| {
            let original = td3.actor.params()[i];
            td3.actor.params_mut()[i] = original + h;
            let plus = td3.actor_loss();
            td3.actor.params_mut()[i] = original - h;
            let minus = td3.actor_loss();
            td3.actor.params_mut()[i] = original;
            (plus - minus) / (2.0 * f64::from(h))
        })
        .collect();
    let dot: f64 = analytic.iter().zip(&numeric).map(|(a, n)| a * n).sum();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cosine = dot / (norm(&analytic) * norm(&numeric));
    let ratio = norm(&analytic) / norm(&numeric);
    assert!(cosine > 0.99 && (ratio - 1.0).abs() < 0.05, "cosine {cosine}, norm ratio {ratio}");
}

/// CERL's learners act in [0, 1] (env: low + a·(high − low)) and move their critic
/// targets after every critic step, the actor and its target every second (§6.2).
#[test]
fn cerl_style_acts_in_the_unit_box_and_updates_critic_targets_every_step() {
    let bounds = ActionBounds { low: vec![-1.0, 0.0], high: vec![1.0, 4.0] };
    let config = Td3Config { hidden: vec![8, 8], batch_size: 4, ..Td3Config::cerl(0.9) };
    let mut td3 = Td3::new(config, 3, bounds, AgentStreams::new(0, "cerl"));
    let (mut unit, mut env) = ([0.0; 2], [0.0; 2]);
    td3.unit_action(&[0.2, -0.1, 0.4], &mut unit);
    td3.policy_action(&[0.2, -0.1, 0.4], &mut env).unwrap();
    assert!(unit.iter().all(|u| (0.0..=1.0).contains(u)), "{unit:?}");
    assert!((env[0] - (-1.0 + 2.0 * unit[0])).abs() < 1e-12 && (env[1] - 4.0 * unit[1]).abs() < 1e-12);
    let memory = memory(1.0);
    let (critic_target, actor_target) = (td3.q1_target.params().to_vec(), td3.actor_target.params().to_vec());
    td3.train(1, &mut &memory).unwrap(); // global counter 1: critic only
    assert_ne!(td3.q1_target.params(), critic_target.as_slice());
    assert_eq!(td3.actor_target.params(), actor_target.as_slice());
    td3.train(1, &mut &memory).unwrap(); // counter 2: the actor too
    assert_ne!(td3.actor_target.params(), actor_target.as_slice());
    assert_eq!(td3.actor_updates(), 1);
}

#[test]
fn the_delay_counters_follow_each_preset() {
    let memory = memory(1.0);
    let mut paper = agent(Td3Preset::Paper2018);
    paper.train(5, &mut &memory).unwrap();
    paper.train(3, &mut &memory).unwrap();
    assert_eq!((paper.iterations(), paper.actor_updates()), (8, 3 + 2));
    let mut repo = agent(Td3Preset::Repo2019);
    repo.train(5, &mut &memory).unwrap();
    repo.train(4, &mut &memory).unwrap();
    assert_eq!((repo.iterations(), repo.actor_updates()), (9, 4));
}

/// The counter is a key of its own: paper2018's settings with the global counter count as
/// the repositories do, and the schedule key alone decides when the agent trains.
#[test]
fn the_delay_counter_and_schedule_keys_override_their_preset() {
    let memory = memory(1.0);
    let config = Td3Config {
        hidden: vec![8, 8],
        batch_size: 4,
        delay_counter: DelayCounter::Global,
        schedule: Td3Schedule::EveryStep,
        ..Td3Config::preset(Td3Preset::Paper2018, "hopper")
    };
    let bounds = ActionBounds { low: vec![-1.0; 2], high: vec![1.0; 2] };
    let mut td3 = Td3::new(config, 3, bounds, AgentStreams::new(0, "td3"));
    td3.train(5, &mut &memory).unwrap();
    td3.train(4, &mut &memory).unwrap();
    assert_eq!((td3.iterations(), td3.actor_updates()), (9, 4));
    assert_eq!(td3.schedule(), TrainSchedule::EveryStep { after: 1_000 });
    assert_eq!(td3.config().keys_as_preset(), Vec::<&str>::new(), "both keys differ from paper2018's");
    assert_eq!(agent(Td3Preset::Repo2023).config().keys_as_preset(), ["delay_counter", "schedule"]);
}

#[test]
fn a_diverging_critic_stops_training_with_an_error_naming_agent_step_and_quantity() {
    let memory = memory(1e38);
    let mut td3 = agent(Td3Preset::Paper2018);
    let err = (0..50).find_map(|_| td3.train(1, &mut &memory).err()).expect("the loss overflows f32");
    let AgentError::NonFinite { agent, quantity, step, .. } = &err else { panic!("{err}") };
    assert_eq!((*agent, *quantity), ("td3", "critic loss"));
    assert!(*step >= 1);
    assert!(err.to_string().contains("diverged"), "{err}");
}

#[test]
fn warm_up_actions_are_uniform_in_the_bounds_then_the_policy_takes_over() {
    let mut td3 = agent(Td3Preset::Paper2018);
    let mut action = [0.0; 2];
    for _ in 0..1_000 {
        td3.behaviour_action(&[0.0; 3], &mut action).unwrap();
        assert!(action.iter().all(|a| (-1.0..1.0).contains(a)));
    }
    // After warm-up the action is μ(s) plus N(0, 0.1²): close to the deterministic one.
    let mut mu = [0.0; 2];
    td3.policy_action(&[0.3; 3], &mut mu).unwrap();
    td3.behaviour_action(&[0.3; 3], &mut action).unwrap();
    assert!(action.iter().zip(&mu).all(|(a, m)| (a - m).abs() < 0.6), "{action:?} vs {mu:?}");
    assert_eq!(td3.env_steps(), 1_001);
}
