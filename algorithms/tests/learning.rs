//! TD3 and SAC must learn: on the pure-Rust pendulum, with small networks, each reaches a
//! swing-up policy within a few thousand steps, deterministically for a given seed.

use algorithms::agents::{AgentStreams, Learner, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::{Env, Pendulum};
use algorithms::evaluation::{EvalPoint, Evaluator, StartStates};
use algorithms::methods::{Measured, Silent, Standalone, run_to_end};
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;

const STEPS: usize = 6_000;

/// A random policy scores about −1,200 per 200-step episode; swinging up and balancing
/// scores above about −400 on every start state.
const SOLVED: f64 = -400.0;

fn small_td3(preset: Td3Preset) -> Td3Config {
    Td3Config {
        hidden: vec![64, 64],
        start_steps: 1_000,
        batch_size: 100,
        ..Td3Config::preset(preset, "pendulum")
    }
}

fn small_sac(preset: SacPreset) -> SacConfig {
    SacConfig { hidden: vec![64, 64], start_steps: 1_000, update_after: 1_000, ..SacConfig::preset(preset) }
}

fn run(learner: &mut dyn Learner, seed: u64) -> Vec<EvalPoint> {
    run_for(learner, seed, STEPS)
}

fn run_for(learner: &mut dyn Learner, seed: u64, total_steps: usize) -> Vec<EvalPoint> {
    let mut env = Pendulum::new();
    let memory = ReplayMemory::new(env.observation_dim(), env.action_dim(), 100_000);
    let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 5, StartStates::SameEachEvaluation, seed);
    let mut run =
        Measured::new(Standalone::new(learner, memory, stream(seed, "env/reset")), total_steps, 2_000);
    run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).expect("the run completes")
}

fn td3(preset: Td3Preset, seed: u64) -> Td3 {
    let env = Pendulum::new();
    Td3::new(small_td3(preset), 3, env.action_bounds().clone(), AgentStreams::new(seed, "td3"))
}

fn sac(preset: SacPreset, seed: u64) -> Sac {
    let env = Pendulum::new();
    Sac::new(small_sac(preset), 3, env.action_bounds().clone(), AgentStreams::new(seed, "sac"))
}

fn assert_learns(name: &str, curve: &[EvalPoint], total_steps: usize) {
    let steps: Vec<usize> = curve.iter().map(|p| p.env_steps).collect();
    let expected: Vec<usize> = (0..=total_steps).step_by(2_000).collect();
    assert_eq!(steps, expected, "{name}");
    let first = curve[0].mean_return;
    let last = curve[curve.len() - 1].mean_return;
    assert!(first < -900.0, "{name}: the untrained policy should fail, got {first:.0}");
    assert!(last > SOLVED, "{name}: final evaluation {last:.0} should exceed {SOLVED} ({curve:?})");
}

#[test]
fn td3_paper2018_swings_the_pendulum_up() {
    assert_learns("td3 paper2018", &run(&mut td3(Td3Preset::Paper2018, 0), 0), STEPS);
}

/// The repo presets' own code path (one iteration per step after warm-up, global delay
/// counter, noise scaled by m), at the paper's learning rate: 3e-4 needs far more steps on
/// the pendulum. It also needs more steps than paper2018, which trains during warm-up too.
#[test]
fn td3_repo2019_swings_the_pendulum_up() {
    let config =
        Td3Config { actor_lr: 1e-3, critic_lr: 1e-3, batch_size: 100, ..small_td3(Td3Preset::Repo2019) };
    let env = Pendulum::new();
    let mut agent = Td3::new(config, 3, env.action_bounds().clone(), AgentStreams::new(0, "td3"));
    let curve = run_for(&mut agent, 0, 10_000);
    assert_learns("td3 repo2019", &curve, 10_000);
    // One iteration per step from index 1,000 on.
    assert_eq!(agent.iterations(), 9_000);
}

#[test]
fn sac_spinup2018_swings_the_pendulum_up() {
    assert_learns("sac spinup2018", &run(&mut sac(SacPreset::Spinup2018, 0), 0), STEPS);
}

#[test]
fn sac_spinup2020_swings_the_pendulum_up() {
    assert_learns("sac spinup2020", &run(&mut sac(SacPreset::Spinup2020, 0), 0), STEPS);
}

#[test]
fn the_same_seed_gives_bit_identical_curves_and_another_seed_does_not() {
    // 2,000 steps: 1,000 of warm-up, then 1,000 of training that the curve depends on.
    let bits = |curve: &[EvalPoint]| -> Vec<u64> { curve.iter().map(|p| p.mean_return.to_bits()).collect() };
    let a = run_for(&mut td3(Td3Preset::Paper2018, 3), 3, 2_000);
    let b = run_for(&mut td3(Td3Preset::Paper2018, 3), 3, 2_000);
    let c = run_for(&mut td3(Td3Preset::Paper2018, 4), 4, 2_000);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
    let a = run_for(&mut sac(SacPreset::Spinup2018, 3), 3, 2_000);
    let b = run_for(&mut sac(SacPreset::Spinup2018, 3), 3, 2_000);
    let c = run_for(&mut sac(SacPreset::Spinup2018, 4), 4, 2_000);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}
