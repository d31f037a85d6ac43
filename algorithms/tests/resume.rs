//! The checkpoint contract at the level of the methods: a run paused at arbitrary steps, its
//! state serialised and read back each time, ends exactly like the uninterrupted run — same
//! curve, same C2HRL and CERL logs, same final state (every weight, moment, memory and stream
//! position), for all seven methods. (The harness's tests add the environment's MuJoCo state
//! and real processes killed mid-run.)

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::{Env, Pendulum};
use algorithms::evaluation::{BudgetRule, EvalPoint, Evaluator, StartStates};
use algorithms::methods::c2hrl::{C2hrl, C2hrlConfig, C2hrlResult, PoolAgent, ReportedPolicy, Variant};
use algorithms::methods::cerl::{Cerl, CerlConfig, CerlResult, CerlStreams};
use algorithms::methods::{Advance, Every, Evolution, Measured, Never, Pause, Resumable, Silent, Standalone};
use algorithms::replay::ReplayMemory;
use algorithms::seeding::stream;
use serde::Serialize;
use serde::de::DeserializeOwned;

fn encode<S: Serialize>(state: &S) -> Vec<u8> {
    bincode::serde::encode_to_vec(state, bincode::config::standard()).unwrap()
}

fn decode<S: DeserializeOwned>(bytes: &[u8]) -> S {
    bincode::serde::decode_from_slice(bytes, bincode::config::standard()).unwrap().0
}

fn evaluator(seed: u64) -> Evaluator {
    Evaluator::new(Box::new(Pendulum::new()), 2, StartStates::FreshEachEvaluation, seed)
}

/// Runs `state` to the end; with `every`, pauses at each multiple of it and replaces the state
/// by its serialised round trip. Returns the output, the final state and the pauses.
fn drive<S: Resumable + Serialize + DeserializeOwned>(
    mut state: S,
    every: Option<usize>,
) -> (S::Output, S, usize) {
    let (mut env, mut evaluator) = (Pendulum::new(), evaluator(7));
    let mut pauses = 0;
    let mut pause: Box<dyn Pause> = match every {
        Some(every) => Box::new(Every::new(every, 0)),
        None => Box::new(Never),
    };
    loop {
        match state.advance(&mut env, &mut evaluator, &mut Silent, pause.as_mut()).unwrap() {
            Advance::Done(output) => return (output, state, pauses),
            Advance::Paused => {
                pauses += 1;
                state = decode(&encode(&state));
            }
        }
    }
}

/// Checks that `make()`'s run paused every `every` steps ends as the uninterrupted one:
/// outputs equal after `compare`, final states equal after `fingerprint`.
fn check<S, O>(
    make: impl Fn() -> S,
    every: usize,
    name: &str,
    compare: impl Fn(S::Output) -> O,
    fingerprint: impl Fn(&S) -> Vec<u8>,
) where
    S: Resumable + Serialize + DeserializeOwned,
    O: PartialEq + std::fmt::Debug,
{
    let (expected, expected_state, _) = drive(make(), None);
    let (resumed, resumed_state, pauses) = drive(make(), Some(every));
    assert!(pauses >= 3, "{name}: only {pauses} pauses");
    assert_eq!(compare(resumed), compare(expected), "{name}: the resumed run's results differ");
    assert!(
        fingerprint(&resumed_state) == fingerprint(&expected_state),
        "{name}: the resumed run's final state differs"
    );
}

/// The whole state, as bytes.
fn whole<S: Serialize>(state: &S) -> Vec<u8> {
    encode(state)
}

fn bounds() -> algorithms::env::ActionBounds {
    Pendulum::new().action_bounds().clone()
}

fn td3(name: &str) -> Td3 {
    let config = Td3Config {
        hidden: vec![16, 16],
        start_steps: 300,
        batch_size: 32,
        ..Td3Config::preset(Td3Preset::Paper2018, "pendulum")
    };
    Td3::new(config, 3, bounds(), AgentStreams::new(1, name))
}

fn sac(name: &str) -> Sac {
    let config = SacConfig {
        hidden: vec![16, 16],
        start_steps: 300,
        update_after: 300,
        batch_size: 32,
        ..SacConfig::preset(SacPreset::Spinup2018)
    };
    Sac::new(config, 3, bounds(), AgentStreams::new(1, name))
}

fn ea(config: &EaConfig, name: &str) -> Ea {
    let config = EaConfig { hidden: vec![8, 8], ..config.clone() };
    Ea::new(
        config,
        3,
        bounds(),
        &mut stream(1, &format!("{name}/init")),
        stream(1, &format!("{name}/operators")),
    )
}

fn memory() -> ReplayMemory {
    ReplayMemory::new(3, 1, 10_000)
}

#[test]
fn td3_and_sac_resume_bit_identically() {
    // 137 is prime: pauses land mid-episode, mid-warm-up and between training calls.
    let same = |curve: Vec<EvalPoint>| curve;
    check(
        || Measured::new(Standalone::new(td3("td3"), memory(), stream(1, "env/reset")), 1_500, 500),
        137,
        "td3",
        same,
        whole,
    );
    check(
        || Measured::new(Standalone::new(sac("sac"), memory(), stream(1, "env/reset")), 1_500, 500),
        137,
        "sac",
        same,
        whole,
    );
}

#[test]
fn the_ea_resumes_bit_identically() {
    for rule in [BudgetRule::FinishUnit, BudgetRule::Hard] {
        let ea = || ea(&EaConfig::for_task("pendulum"), "ea");
        // 2,950: the budget falls inside an episode, which the hard rule cuts.
        let make = || Evolution::new(ea(), stream(1, "env/reset"), (2_950, rule), 500);
        check(make, 311, &format!("ea, {rule:?}"), |curve| curve, whole);
    }
}

#[test]
fn cerl_resumes_bit_identically() {
    for rule in [BudgetRule::FinishUnit, BudgetRule::Hard] {
        let make = || match rule {
            BudgetRule::FinishUnit => Measured::by_itself(cerl(rule)),
            BudgetRule::Hard => Measured::new(cerl(rule), 9_950, 500),
        };
        // Pauses fall inside population and learner-slot episodes of several generations.
        let compare = |r: CerlResult| (r.curve, format!("{:?}", r.generations));
        check(make, 1_733, &format!("cerl, {rule:?}"), compare, whole);
    }
}

/// A small CERL on the pendulum under `rule`.
fn cerl(rule: BudgetRule) -> Cerl {
    let config =
        CerlConfig { burn_in: 500, migration_period: 2, total_steps: 10_000, ..CerlConfig::default() };
    let learners = config
        .gammas
        .iter()
        .enumerate()
        .map(|(k, &gamma)| {
            let small = Td3Config { hidden: vec![8, 8], batch_size: 32, ..Td3Config::cerl(gamma) };
            Td3::new(small, 3, bounds(), AgentStreams::new(1, &format!("cerl/learner{k}")))
        })
        .collect();
    let population = ea(&EaConfig::cerl(), "cerl/population");
    let streams = CerlStreams {
        reset: stream(1, "env/reset"),
        noise: stream(1, "cerl/noise"),
        allocation: stream(1, "cerl/allocation"),
    };
    Cerl::new(&config, learners, population, (3, 1), streams, (500, rule))
}

/// A small C2HRL pool (TD3, SAC, EA) of `variant` on the pendulum, read as `reading` says
/// (`deployed`: measured by the one rule, with a growth horizon of its own).
fn small_c2hrl(variant: Variant, reading: ReportedPolicy) -> C2hrl {
    let mut config = C2hrlConfig::for_variant(variant);
    config.total_steps = 4_000;
    config.eval_policy = reading;
    if reading == ReportedPolicy::Deployed {
        config.growth_horizon_steps = 10_000;
    }
    // Pendulum episodes are 200 steps: an iteration is three, its budget is reached mid-episode.
    config.iteration_steps = 500;
    config.hm.capacity = 2_000;
    config.hm.min_size = 200;
    config.fitness_eval_episodes = 2;
    let agents = vec![
        PoolAgent::Learner { learner: td3("c2hrl/0/td3").into(), hm_prob: 0.4 },
        PoolAgent::Learner { learner: sac("c2hrl/1/sac").into(), hm_prob: 0.3 },
        PoolAgent::Ea(Box::new(ea(&EaConfig::for_task("pendulum"), "c2hrl/2/ea"))),
    ];
    C2hrl::new(&config, agents, (3, 1), stream(1, "env/reset"), stream(1, "c2hrl/hm-coins"))
}

#[test]
fn c2hrl_and_its_ablations_resume_bit_identically() {
    for variant in [Variant::Full, Variant::NoHighValueMemory, Variant::ClassicUcb] {
        for reading in [ReportedPolicy::BestAgent, ReportedPolicy::Deployed] {
            let make = || match reading {
                ReportedPolicy::Deployed => Measured::new(small_c2hrl(variant, reading), 3_950, 500),
                _ => Measured::by_itself(small_c2hrl(variant, reading)),
            };
            // The state holds the log, whose wall-clock seconds differ: compare the agents.
            let compare = |mut r: C2hrlResult| {
                r.iterations.iter_mut().for_each(|record| record.wall_seconds = 0.0);
                (r.curve, format!("{:?}", r.iterations))
            };
            let agents = |state: &Measured<C2hrl>| encode(&state.run.agents());
            let name = format!("{variant:?}, {reading:?}");
            check(make, 389, &name, compare, agents);
            // Pauses exactly at the iterations' budgets, inside their last episodes.
            check(make, 500, &format!("{name}, pausing at the budget"), compare, agents);
        }
    }
}

/// Runs a measured run to its end, then round-trips its state as the kept final checkpoint
/// does, raises its budget to `long` and runs it on: the extension.
fn extend<S>(mut short: Measured<S>, long: usize) -> (S::Output, Measured<S>)
where
    S: algorithms::methods::Deployable + Serialize + DeserializeOwned,
{
    let (mut env, mut evaluator) = (Pendulum::new(), evaluator(7));
    let stopped = short.advance(&mut env, &mut evaluator, &mut Silent, &mut Never).unwrap();
    assert!(matches!(stopped, Advance::Done(_)), "the short run ends at its budget");
    let mut state: Measured<S> = decode(&encode(&short));
    state.extend_to(long).unwrap();
    let Advance::Done(output) = state.advance(&mut env, &mut evaluator, &mut Silent, &mut Never).unwrap()
    else {
        panic!("an uninterrupted run does not pause");
    };
    (output, state)
}

/// Cells that extend: a run to 2,150 steps (inside an episode, a generation and an
/// iteration) continued to 4,000 is the run to 4,000, to the last bit of its curve, its logs
/// and its state, for every method whose schedule does not depend on its budget.
#[test]
fn a_run_stopped_at_its_budget_and_extended_is_the_longer_run() {
    fn check_extension<S, O>(
        make: impl Fn(usize) -> Measured<S>,
        name: &str,
        compare: impl Fn(S::Output) -> O,
        fingerprint: impl Fn(&Measured<S>) -> Vec<u8>,
    ) where
        S: algorithms::methods::Deployable + Serialize + DeserializeOwned,
        O: PartialEq + std::fmt::Debug,
    {
        let (long, long_state, _) = drive(make(4_000), None);
        let (extended, extended_state) = extend(make(2_150), 4_000);
        assert_eq!(compare(extended), compare(long), "{name}: the extended run's results differ");
        let same_state = fingerprint(&extended_state) == fingerprint(&long_state);
        assert!(same_state, "{name}: the extended run's state differs");
    }
    let same = |curve: Vec<EvalPoint>| curve;
    check_extension(
        |b| Measured::new(Standalone::new(td3("td3"), memory(), stream(1, "env/reset")), b, 500),
        "td3",
        same,
        whole,
    );
    check_extension(
        |b| Measured::new(Standalone::new(sac("sac"), memory(), stream(1, "env/reset")), b, 500),
        "sac",
        same,
        whole,
    );
    let compare = |r: CerlResult| (r.curve, format!("{:?}", r.generations));
    check_extension(|b| Measured::new(cerl(BudgetRule::Hard), b, 500), "cerl", compare, whole);
    for variant in [Variant::Full, Variant::NoHighValueMemory, Variant::ClassicUcb] {
        let compare = |mut r: C2hrlResult| {
            r.iterations.iter_mut().for_each(|record| record.wall_seconds = 0.0);
            (r.curve, format!("{:?}", r.iterations))
        };
        let make = |b| Measured::new(small_c2hrl(variant, ReportedPolicy::Deployed), b, 500);
        // The state holds the log, whose wall-clock seconds differ: compare the agents.
        let agents = |state: &Measured<C2hrl>| encode(&state.run.agents());
        check_extension(make, &format!("{variant:?}"), compare, agents);
    }
}

/// The hard budget and the one measurement rule: no step past the budget, points at step 0,
/// at every multiple of the frequency and at the budget, and no other; C2HRL's points are
/// fresh evaluations with the curve's episodes (3 here), not its 2-episode FITNESS.
#[test]
fn a_measured_run_takes_no_step_past_its_budget_and_is_measured_at_exact_steps() {
    fn steps_of(curve: &[EvalPoint]) -> Vec<usize> {
        curve.iter().map(|p| p.env_steps).collect()
    }
    let expected: Vec<usize> = (0..=2_000).step_by(500).chain([2_150]).collect();
    let run = |mut measured: Measured<Cerl>| {
        let (mut env, mut evaluator) = (Pendulum::new(), evaluator(7));
        let out = measured.advance(&mut env, &mut evaluator, &mut Silent, &mut Never).unwrap().done();
        (out, measured.env_steps())
    };
    let (cerl, steps) = run(Measured::new(cerl(BudgetRule::Hard), 2_150, 500));
    assert_eq!(steps, 2_150, "cerl: stopped inside a generation, at the budget");
    assert_eq!(steps_of(&cerl.curve), expected, "cerl");
    assert!(cerl.generations.iter().all(|g| g.total_steps <= 2_150), "cerl: a generation past the budget");
    let mut c2hrl = Measured::new(small_c2hrl(Variant::Full, ReportedPolicy::Deployed), 2_150, 500);
    let (mut env, mut evaluator) =
        (Pendulum::new(), Evaluator::new(Box::new(Pendulum::new()), 3, StartStates::SameEachEvaluation, 7));
    let out = c2hrl.advance(&mut env, &mut evaluator, &mut Silent, &mut Never).unwrap().done();
    assert_eq!(c2hrl.env_steps(), 2_150, "c2hrl: stopped inside an iteration, at the budget");
    assert_eq!(steps_of(&out.curve), expected, "c2hrl");
    assert!(
        out.curve.iter().all(|p| p.episode_returns.len() == 3),
        "c2hrl: a point is not a fresh evaluation"
    );
    assert!(out.iterations.iter().all(|r| r.total_steps <= 2_150), "c2hrl: an iteration past the budget");
    // The iteration stopped by the budget is not in the log: its agent's FITNESS was never measured.
    let logged: usize = out.iterations.iter().map(|r| r.steps).sum();
    assert!(logged < 2_150, "c2hrl: the cut iteration was logged as complete");
}

/// The EA cannot pause inside its side-by-side episodes, so under the hard rule the episode
/// that crosses the budget is cut there: the run ends at the budget, evaluated there.
#[test]
fn the_ea_under_a_hard_budget_cuts_its_last_episode_at_the_budget() {
    let ea = ea(&EaConfig::for_task("pendulum"), "ea");
    let run = Evolution::new(ea, stream(1, "env/reset"), (2_950, BudgetRule::Hard), 500);
    let (curve, state, _) = drive(run, None);
    assert_eq!(state.env_steps(), 2_950);
    assert_eq!(curve.last().map(|p| p.env_steps), Some(2_950));
    assert!(curve.iter().all(|p| p.env_steps <= 2_950));
}
