//! The checkpoint contract at the level of the methods: a run paused at arbitrary steps, its
//! state serialised and read back each time, ends exactly like the uninterrupted run — same
//! curve, same C2HRL and CERL logs, same final state (every weight, moment, memory and stream
//! position), for all seven methods. (The harness's tests add the environment's MuJoCo state
//! and real processes killed mid-run.)

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::{Env, Pendulum};
use algorithms::evaluation::{EvalPoint, Evaluator};
use algorithms::methods::c2hrl::{C2hrl, C2hrlConfig, C2hrlResult, PoolAgent, Variant};
use algorithms::methods::cerl::{Cerl, CerlConfig, CerlResult, CerlStreams};
use algorithms::methods::{Advance, Every, Evolution, Never, Pause, Resumable, Silent, Standalone};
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
    Evaluator::new(Box::new(Pendulum::new()), 2, false, seed)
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
        || Standalone::new(td3("td3"), memory(), stream(1, "env/reset"), 1_500, 500),
        137,
        "td3",
        same,
        whole,
    );
    check(
        || Standalone::new(sac("sac"), memory(), stream(1, "env/reset"), 1_500, 500),
        137,
        "sac",
        same,
        whole,
    );
}

#[test]
fn the_ea_resumes_bit_identically() {
    let make =
        || Evolution::new(ea(&EaConfig::for_task("pendulum"), "ea"), stream(1, "env/reset"), 3_000, 500);
    check(make, 311, "ea", |curve| curve, whole);
}

#[test]
fn cerl_resumes_bit_identically() {
    let config =
        CerlConfig { burn_in: 500, migration_period: 2, total_steps: 10_000, ..CerlConfig::default() };
    let make = || {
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
        Cerl::new(&config, learners, population, (3, 1), streams, 500)
    };
    // Pauses fall inside population and learner-slot episodes of several generations.
    check(make, 1_733, "cerl", |r: CerlResult| (r.curve, format!("{:?}", r.generations)), whole);
}

#[test]
fn c2hrl_and_its_ablations_resume_bit_identically() {
    for variant in [Variant::Full, Variant::NoHighValueMemory, Variant::ClassicUcb] {
        let mut config = C2hrlConfig::for_variant(variant);
        config.total_steps = 4_000;
        // Pendulum episodes are 200 steps: an iteration is three, its budget is reached mid-episode.
        config.iteration_steps = 500;
        config.hm.capacity = 2_000;
        config.hm.min_size = 200;
        config.fitness_eval_episodes = 2;
        let make = || {
            let agents = vec![
                PoolAgent::Learner { learner: td3("c2hrl/0/td3").into(), hm_prob: 0.4 },
                PoolAgent::Learner { learner: sac("c2hrl/1/sac").into(), hm_prob: 0.3 },
                PoolAgent::Ea(Box::new(ea(&EaConfig::for_task("pendulum"), "c2hrl/2/ea"))),
            ];
            C2hrl::new(&config, agents, (3, 1), stream(1, "env/reset"), stream(1, "c2hrl/hm-coins"))
        };
        // The state holds the log, whose wall-clock seconds differ: compare the agents.
        let compare = |mut r: C2hrlResult| {
            r.iterations.iter_mut().for_each(|record| record.wall_seconds = 0.0);
            (r.curve, format!("{:?}", r.iterations))
        };
        let agents = |state: &C2hrl| encode(&state.agents());
        check(make, 389, &format!("{variant:?}"), compare, agents);
        // Pauses exactly at the iterations' budgets, inside their last episodes.
        check(make, 500, &format!("{variant:?}, pausing at the budget"), compare, agents);
    }
}
