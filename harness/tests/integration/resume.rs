//! Checkpoint round trips in process, on real MuJoCo, for all seven methods: a session paused
//! every 137 steps (mid-episode, mid-iteration, mid-generation), written to a checkpoint file,
//! and replaced each time by the session read back from it, ends exactly as the uninterrupted
//! session: same curve, same C2HRL log (wall-clock seconds aside), same final agents. The
//! process-level tests (SIGKILL, SIGTERM, corrupt files) are in the c2hrl crate's tests.

use algorithms::methods::{Advance, Every, MethodName, Never, Pause, Silent};
use algorithms::named::Named as _;
use harness::experiment::{Experiment, ResolvedCell};
use harness::run::checkpoint;
use harness::run::session::{Session, TrainResult};

/// 1,500 steps of Hopper with small networks: past every warm-up, through C2HRL's forced
/// phase into UCB selection, and through several CERL generations.
fn spec(method: MethodName) -> ResolvedCell {
    let text = format!(
        r#"
name = "resume"
tasks = ["hopper"]
methods = ["{method}"]
seeds = [3]
total_steps = 1_500
[eval]
episodes = 2
freq_steps = 250
reseed_each_eval = false
[td3]
start_steps = 200
hidden = [32, 32]
batch_size = 32
[sac]
start_steps = 200
update_after = 200
hidden = [32, 32]
batch_size = 32
[ea]
hidden = [16, 16]
[cerl]
burn_in = 256
grad_per_step = 0.25
[c2hrl]
iteration_steps = 100
hm = {{ capacity = 400, min_size = 100 }}
"#,
        method = method.name()
    );
    let experiment = Experiment::parse(&text, std::path::Path::new("resume.toml"), "paper").unwrap();
    experiment.resolved(&experiment.cells[0]).clone()
}

/// Runs `spec` to its end; with `every`, checkpoints at each multiple of it and continues from
/// the file. Returns the result (wall-clock zeroed), the agents' digest and the checkpoints.
fn drive(spec: &ResolvedCell, every: Option<usize>) -> (TrainResult, String, usize) {
    let dir = tempfile::tempdir().unwrap();
    let mut session = Session::new(spec).unwrap();
    let mut pause: Box<dyn Pause> = match every {
        Some(every) => Box::new(Every::new(every, 0)),
        None => Box::new(Never),
    };
    let mut checkpoints = 0;
    loop {
        match session.advance(&mut Silent, pause.as_mut()).unwrap() {
            Advance::Done(mut result) => {
                result.iterations.iter_mut().for_each(|r| r.wall_seconds = 0.0);
                return (result, session.state().agents_sha256(), checkpoints);
            }
            Advance::Paused => {
                checkpoint::save(dir.path(), &session).unwrap();
                checkpoints += 1;
                let mut no_warnings = |w: String| panic!("unexpected warning: {w}");
                session = checkpoint::resume(dir.path(), spec, false, &mut no_warnings).unwrap().unwrap();
                assert_eq!(session.history.resumed_from.len(), checkpoints);
                assert!(session.seconds() > 0.0, "the time before the checkpoint is carried over");
            }
        }
    }
}

#[test]
fn every_method_resumes_from_its_checkpoint_files_bit_identically() {
    for method in [
        MethodName::Td3,
        MethodName::Sac,
        MethodName::Ea,
        MethodName::Cerl,
        MethodName::C2hrl,
        MethodName::C2hrlHm,
        MethodName::C2hrlGc,
    ] {
        let spec = spec(method);
        let (expected, expected_agents, _) = drive(&spec, None);
        let (resumed, resumed_agents, checkpoints) = drive(&spec, Some(137));
        assert!(checkpoints >= 5, "{method}: only {checkpoints} checkpoints");
        assert_eq!(resumed.curve, expected.curve, "{method}: curves differ");
        assert_eq!(resumed.iterations, expected.iterations, "{method}: C2HRL logs differ");
        assert_eq!(resumed_agents, expected_agents, "{method}: final agents differ");
    }
}

#[test]
fn only_the_two_newest_checkpoints_are_kept_and_partial_files_are_cleared() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(MethodName::Td3);
    let mut session = Session::new(&spec).unwrap();
    let mut pause = Every::new(100, 0);
    for k in 0..4 {
        assert_eq!(session.advance(&mut Silent, &mut pause).unwrap(), Advance::Paused);
        if k == 2 {
            // What a process killed while writing leaves behind.
            std::fs::write(dir.path().join(checkpoint::DIR).join(".partial-step-000000000250"), b"x")
                .unwrap();
        }
        checkpoint::save(dir.path(), &session).unwrap();
    }
    let steps: Vec<usize> = checkpoint::list(dir.path()).unwrap().into_iter().map(|(s, _)| s).collect();
    assert_eq!(steps, vec![400, 300]);
    let files = std::fs::read_dir(dir.path().join(checkpoint::DIR)).unwrap().count();
    assert_eq!(files, 2, "no partial file is left");
}
