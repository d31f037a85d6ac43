//! SAC's tests: presets, the squashed Gaussian, α and determinism.

use super::*;
use crate::replay::ReplayMemory;

fn policy_net(sac: &mut Sac, net: usize) -> &mut Mlp<f32> {
    match net {
        0 => &mut sac.policy.trunk,
        1 => &mut sac.policy.mean,
        _ => &mut sac.policy.log_std,
    }
}

/// The spinup2018 policy gradient (trunk → both heads → squashed Gaussian → Q1 and
/// log π) against central finite differences with the noise held fixed, compared as whole
/// vectors (f32 and ReLU kinks make single entries noisy; see TD3's test).
#[test]
fn the_spinup2018_policy_gradient_matches_finite_differences() {
    let config = SacConfig { hidden: vec![8, 8], batch_size: 4, ..SacConfig::preset(SacPreset::Spinup2018) };
    let bounds = ActionBounds { low: vec![-0.4; 2], high: vec![0.4; 2] };
    let mut sac = Sac::new(config, 3, bounds, AgentStreams::new(2, "sac"));
    let mut memory = ReplayMemory::new(3, 2, 16);
    for i in 0..8 {
        let obs = [f64::from(i) * 0.3, 0.5, -0.5];
        memory.push(&obs, &[0.1, -0.1], 1.0, &[f64::from(i + 1) * 0.3, 0.5, -0.5], false);
    }
    memory.sample(&mut sac.streams.sample, true, &mut sac.batch);
    sac.policy.sample(sac.batch.obs(), &mut sac.streams.update);
    sac.policy_gradient_on_q1();
    let analytic: Vec<f64> = sac.policy.grads.iter().flatten().map(|&g| f64::from(g)).collect();
    let h = 1e-2_f32;
    let mut numeric = Vec::new();
    for net in 0..3 {
        for i in 0..sac.policy.grads[net].len() {
            let loss_at = |sac: &mut Sac, delta: f32| {
                policy_net(sac, net).params_mut()[i] += delta;
                let obs = sac.batch.obs().clone_owned();
                sac.policy.evaluate(obs.as_view());
                let loss = sac.policy_objective_on_q1();
                policy_net(sac, net).params_mut()[i] -= delta;
                loss
            };
            let plus = loss_at(&mut sac, h);
            let minus = loss_at(&mut sac, -h);
            numeric.push((plus - minus) / (2.0 * f64::from(h)));
        }
    }
    let dot: f64 = analytic.iter().zip(&numeric).map(|(a, n)| a * n).sum();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cosine = dot / (norm(&analytic) * norm(&numeric));
    let ratio = norm(&analytic) / norm(&numeric);
    assert!(cosine > 0.99 && (ratio - 1.0).abs() < 0.05, "cosine {cosine}, norm ratio {ratio}");
}

/// The behaviour keys override their preset one by one: spinup2018's settings with the
/// twin-Q critics build no value network and train on the target Q copies.
#[test]
fn the_critics_key_alone_chooses_the_update() {
    let config = SacConfig {
        hidden: vec![8, 8],
        batch_size: 4,
        critics: SacCritics::TwinQTargets,
        ..SacConfig::preset(SacPreset::Spinup2018)
    };
    assert_eq!(config.keys_as_preset(), ["init", "log_std", "squash", "schedule"]);
    let bounds = ActionBounds { low: vec![-1.0; 2], high: vec![1.0; 2] };
    let mut sac = Sac::new(config, 3, bounds, AgentStreams::new(2, "sac"));
    assert!(sac.v.is_none() && sac.targets.len() == 2);
    let mut memory = ReplayMemory::new(3, 2, 16);
    for i in 0..8 {
        memory.push(&[f64::from(i), 0.5, -0.5], &[0.1, -0.1], 1.0, &[f64::from(i + 1), 0.5, -0.5], false);
    }
    let before = sac.targets[1].params().to_vec();
    sac.train(2, &mut &memory).unwrap();
    assert_ne!(sac.targets[1].params(), before.as_slice(), "the second Q target moved");
    assert_eq!(sac.schedule(), TrainSchedule::EndOfEpisode, "spinup2018's schedule stays");
}
