//! Behaviour of the task layer beyond the conformance vectors: seeding, episode limits,
//! bad input, and MuJoCo's errors and warnings.

use std::path::Path;
use std::sync::Arc;

use algorithms::env::{Env, EnvError};
use harness::world::mujoco::{Data, Model, MujocoError, WarningKind};
use harness::world::tasks::{self, LocomotionEnv, TaskError, TaskId, TaskOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn make(task: TaskId) -> LocomotionEnv {
    tasks::make(task, TaskOptions::default()).unwrap()
}

#[test]
fn the_same_seed_gives_the_same_start_state_and_another_seed_does_not() {
    for task in TaskId::ALL {
        let mut env = make(task);
        env.reset(&mut ChaCha8Rng::seed_from_u64(7)).unwrap();
        let first = env.observation().to_vec();
        env.reset(&mut ChaCha8Rng::seed_from_u64(7)).unwrap();
        assert_eq!(env.observation(), first.as_slice(), "{task}");
        env.reset(&mut ChaCha8Rng::seed_from_u64(8)).unwrap();
        assert_ne!(env.observation(), first.as_slice(), "{task}");
    }
}

#[test]
fn reset_noise_stays_within_the_task_scale_around_qpos0() {
    for task in TaskId::ALL {
        let mut env = make(task);
        let scale = env.spec().reset_noise_scale;
        let qpos0 = env.model().qpos0().to_vec();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..50 {
            env.reset(&mut rng).unwrap();
            let (start_qpos, _) = env.start_state();
            for (q, q0) in start_qpos.iter().zip(&qpos0) {
                assert!((q - q0).abs() < scale, "{task}: {q} vs {q0} ± {scale}");
            }
        }
    }
}

#[test]
fn dimensions_match_gymnasium_v4() {
    let expected = [
        (TaskId::Hopper, 11, 3),
        (TaskId::Walker2d, 17, 6),
        (TaskId::HalfCheetah, 17, 6),
        (TaskId::Ant, 27, 8),
        (TaskId::Humanoid, 376, 17),
        (TaskId::Swimmer, 8, 2),
    ];
    for (task, obs, act) in expected {
        let env = make(task);
        assert_eq!((env.observation_dim(), env.action_dim()), (obs, act), "{task}");
    }
    let ant =
        tasks::make(TaskId::Ant, TaskOptions { use_contact_forces: true, ..TaskOptions::default() }).unwrap();
    assert_eq!(ant.observation_dim(), 111);
    let hopper = tasks::make(
        TaskId::Hopper,
        TaskOptions { exclude_current_positions: false, ..TaskOptions::default() },
    )
    .unwrap();
    assert_eq!(hopper.observation_dim(), 12);
    assert_eq!(make(TaskId::Humanoid).action_bounds().max_abs(), f64::from(0.4_f32));
}

#[test]
fn an_episode_is_truncated_at_exactly_1000_steps_and_then_refuses_to_step() {
    let mut env = make(TaskId::HalfCheetah);
    env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    let zeros = vec![0.0; env.action_dim()];
    for step in 1..=1000 {
        let outcome = env.step(&zeros).unwrap();
        assert!(!outcome.terminated);
        assert_eq!(outcome.truncated, step == 1000, "step {step}");
        assert_eq!(env.observation().len(), env.observation_dim());
    }
    assert!(matches!(env.step(&zeros), Err(EnvError::EpisodeOver { .. })));
    env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    assert!(env.step(&zeros).is_ok());
}

#[test]
fn an_unhealthy_hopper_terminates_but_is_paid_the_healthy_bonus_on_that_step() {
    let mut env = make(TaskId::Hopper);
    env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    let mut qpos = env.model().qpos0().to_vec();
    qpos[1] = 0.5; // below the healthy height 0.7
    env.reset_to(&qpos, &[0.0; 6]).unwrap();
    let outcome = env.step(&[0.0; 3]).unwrap();
    assert!(outcome.terminated && !outcome.truncated);
    assert_eq!(outcome.components.healthy, 1.0);

    let options = TaskOptions { terminate_when_unhealthy: false, ..TaskOptions::default() };
    let mut lenient = tasks::make(TaskId::Hopper, options).unwrap();
    lenient.reset_to(&qpos, &[0.0; 6]).unwrap();
    let outcome = lenient.step(&[0.0; 3]).unwrap();
    assert!(!outcome.terminated);
    assert_eq!(outcome.components.healthy, 0.0);
}

#[test]
fn bad_actions_are_errors_not_physics() {
    let mut env = make(TaskId::Hopper);
    assert!(matches!(env.step(&[0.0; 3]), Err(EnvError::NotReset { .. })));
    env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
    let err = env.step(&[0.0; 2]).unwrap_err();
    assert_eq!(err, EnvError::ActionLength { env: "hopper".into(), expected: 3, got: 2 });
    let err = env.step(&[0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(err.to_string().contains("action[1] is NaN"), "{err}");
    // The episode is still usable after a rejected action.
    assert!(env.step(&[0.0; 3]).is_ok());
}

#[test]
fn out_of_range_actions_act_clamped_but_are_penalised_unclamped() {
    let mut clamped = make(TaskId::Swimmer);
    let mut raw = make(TaskId::Swimmer);
    for env in [&mut clamped, &mut raw] {
        env.reset(&mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    }
    let a = clamped.step(&[1.0, -1.0]).unwrap();
    let b = raw.step(&[5.0, -5.0]).unwrap();
    assert_eq!(clamped.qpos(), raw.qpos());
    assert_eq!(a.components.forward, b.components.forward);
    assert_eq!(b.components.ctrl_cost, 1e-4 * 50.0);
}

#[test]
fn options_a_task_does_not_have_are_refused() {
    let options = TaskOptions { use_contact_forces: true, ..TaskOptions::default() };
    let err = tasks::make(TaskId::Hopper, options).unwrap_err();
    assert!(matches!(err, TaskError::UnsupportedOption { task: "hopper", .. }), "{err}");
}

#[test]
fn a_missing_assets_folder_names_the_file_and_just_setup() {
    let err = tasks::load_model(TaskId::Ant, Path::new("/nonexistent/assets")).unwrap_err().to_string();
    assert!(err.contains("/nonexistent/assets/ant.xml") && err.contains("just setup"), "{err}");
}

fn write_model(xml: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.xml");
    std::fs::write(&path, xml).unwrap();
    (dir, path)
}

#[test]
fn a_malformed_model_reports_mujocos_own_message() {
    let (_dir, path) = write_model("<mujoco><worldbody><body><geom type='sphere'/></body></worldbody>");
    let err = Model::load(&path).unwrap_err();
    let MujocoError::Load { message, .. } = &err else { panic!("expected a load error, got {err}") };
    assert!(message.to_lowercase().contains("xml"), "{message}");
    assert!(err.to_string().contains("model.xml"), "{err}");
}

#[test]
fn a_mujoco_error_inside_the_pipeline_is_a_result_not_an_abort() {
    // A 200-number stack compiles (no contact at the start) but cannot hold the solver's
    // scratch space once the falling box touches the plane: MuJoCo raises mju_error.
    let (_dir, path) = write_model(
        "<mujoco><size nstack='200'/><worldbody><geom type='plane' size='5 5 .1'/>\
         <body pos='0 0 .3'><freejoint/><geom type='box' size='.1 .1 .1'/></body></worldbody></mujoco>",
    );
    let model = Arc::new(Model::load(&path).unwrap());
    let mut data = Data::new(model).unwrap();
    let err = (0..500).find_map(|_| data.step().err()).expect("the stack overflows once the box lands");
    assert!(matches!(&err, MujocoError::Engine { call: "mj_step", .. }), "{err}");
    assert!(err.to_string().contains("Stack overflow"), "{err}");
    // The process goes on, and the data can be reset and used again.
    data.reset().unwrap();
    data.step().unwrap();
}

#[test]
fn a_full_contact_buffer_is_surfaced_as_a_warning() {
    // A box resting on a plane makes four contacts; nconmax = 1 holds one.
    let (_dir, path) = write_model(
        "<mujoco><size nconmax='1'/><worldbody><geom type='plane' size='5 5 .1'/>\
         <body pos='0 0 .1'><freejoint/><geom type='box' size='.1 .1 .1'/></body></worldbody></mujoco>",
    );
    let model = Arc::new(Model::load(&path).unwrap());
    let mut data = Data::new(model).unwrap();
    data.step().unwrap();
    let warnings = data.warnings();
    assert!(warnings.iter().any(|w| w.kind == WarningKind::ContactFull && w.count >= 1), "{warnings:?}");
    assert!(warnings[0].to_string().contains("contact buffer"), "{}", warnings[0]);
}

#[test]
fn environments_can_be_stepped_on_other_threads() {
    let handles: Vec<_> = TaskId::ALL
        .into_iter()
        .map(|task| {
            let mut env = make(task);
            std::thread::spawn(move || {
                env.reset(&mut ChaCha8Rng::seed_from_u64(0)).unwrap();
                env.step(&vec![0.0; env.action_dim()]).unwrap().reward
            })
        })
        .collect();
    for handle in handles {
        assert!(handle.join().unwrap().is_finite());
    }
}
