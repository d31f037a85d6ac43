//! Every layer's backward pass against central finite differences, in f64.
//!
//! The loss is `L = Σ c ⊙ Y` for a fixed random `c`, so `dL/dY = c`. Each parameter and each
//! input is perturbed by ±h and `(L(+h) − L(−h)) / 2h` is compared with the analytic gradient:
//! `|analytic − numeric| / max(|analytic|, |numeric|, 1e-4) < 1e-4`. (The floor keeps gradients
//! that are nearly zero from turning rounding noise into a large ratio.)

use algorithms::nn::{Activation, Init, LayerSpec, Mlp, Norm};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const H: f64 = 1e-5;
const TOLERANCE: f64 = 1e-4;

fn loss(net: &Mlp<f64>, x: &DMatrix<f64>, c: &DMatrix<f64>) -> f64 {
    let mut tape = net.tape(x.ncols());
    net.forward(x.as_view(), &mut tape).component_mul(c).sum()
}

fn relative_error(analytic: f64, numeric: f64) -> f64 {
    (analytic - numeric).abs() / analytic.abs().max(numeric.abs()).max(1e-4)
}

/// Checks all parameter and input gradients of `net`; returns the worst relative error.
fn check(net: Mlp<f64>, rng: &mut ChaCha8Rng) -> f64 {
    // Layers wider than five outputs take the general product (faer, on strided views), the
    // narrow ones the narrow kernels; both are checked.
    check_with_batch(net, rng, 8)
}

fn check_with_batch(mut net: Mlp<f64>, rng: &mut ChaCha8Rng, batch: usize) -> f64 {
    let x = DMatrix::from_fn(net.input_dim(), batch, |_, _| rng.random_range(-1.5..1.5));
    let c = DMatrix::from_fn(net.output_dim(), batch, |_, _| rng.random_range(-1.0..1.0));
    let mut tape = net.tape(batch);
    net.forward(x.as_view(), &mut tape);
    net.output_grad(&mut tape).copy_from(&c);
    let mut grads = vec![0.0; net.params().len()];
    let mut d_input = DMatrix::zeros(net.input_dim(), batch);
    net.backward(x.as_view(), &mut tape, Some(&mut grads), Some(&mut d_input));

    let mut worst: f64 = 0.0;
    for (i, &analytic) in grads.iter().enumerate() {
        let original = net.params()[i];
        net.params_mut()[i] = original + H;
        let plus = loss(&net, &x, &c);
        net.params_mut()[i] = original - H;
        let minus = loss(&net, &x, &c);
        net.params_mut()[i] = original;
        worst = worst.max(relative_error(analytic, (plus - minus) / (2.0 * H)));
    }
    for i in 0..x.len() {
        let mut shifted = x.clone();
        shifted[i] = x[i] + H;
        let plus = loss(&net, &shifted, &c);
        shifted[i] = x[i] - H;
        let minus = loss(&net, &shifted, &c);
        worst = worst.max(relative_error(d_input[i], (plus - minus) / (2.0 * H)));
    }
    worst
}

#[test]
fn every_activation_and_norm_backpropagates_correctly() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    for hidden in [Activation::Relu, Activation::Tanh, Activation::Elu, Activation::Identity] {
        for norm in [Norm::None, Norm::Erl, Norm::Std] {
            for output in [Activation::Identity, Activation::Tanh] {
                let net = Mlp::with_sizes(&[4, 7, 6, 3], hidden, norm, output, Init::Torch, &mut rng);
                let worst = check(net, &mut rng);
                assert!(
                    worst < TOLERANCE,
                    "{hidden:?} / {norm:?} / {output:?}: worst relative error {worst:e}"
                );
            }
        }
    }
}

/// CERL's layers: `linear → ELU → LN-STD`, sigmoid output (ALGORITHM.md §6.1).
#[test]
fn norms_after_the_activation_and_a_sigmoid_output_backpropagate_correctly() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for norm in [Norm::Std, Norm::Erl] {
        for hidden in [Activation::Elu, Activation::Relu, Activation::Tanh] {
            let net = Mlp::with_sizes(
                &[4, 9, 7, 3],
                hidden,
                norm,
                Activation::Sigmoid,
                Init::KaimingCerl,
                &mut rng,
            )
            .with_norm_after_activation();
            let worst = check(net, &mut rng);
            assert!(worst < TOLERANCE, "{hidden:?} then {norm:?}: worst relative error {worst:e}");
        }
    }
}

#[test]
fn a_norm_on_the_output_layer_backpropagates_correctly() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let specs = [
        LayerSpec {
            inputs: 3,
            outputs: 8,
            norm: Norm::Std,
            activation: Activation::Elu,
            norm_after_activation: false,
        },
        LayerSpec {
            inputs: 8,
            outputs: 4,
            norm: Norm::Erl,
            activation: Activation::Tanh,
            norm_after_activation: false,
        },
    ];
    let worst = check(Mlp::new(&specs, Init::KaimingCerl, &mut rng), &mut rng);
    assert!(worst < TOLERANCE, "worst relative error {worst:e}");
}

/// nalgebra 0.34's small-matrix `gemm` fallback writes out of bounds on strided operands
/// (dimforge/nalgebra#1616). Narrow output layers (1 or 3 units) after wide ones, on large
/// batches, are exactly the shapes that hit it; the test profile's debug assertions abort
/// on the out-of-bounds access, and the gradients must still be right.
#[test]
fn r_nalgebra_1616_narrow_output_layers_backpropagate_safely() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for outputs in [1, 3] {
        let net = Mlp::with_sizes(
            &[9, 16, 12, outputs],
            Activation::Relu,
            Norm::None,
            Activation::Identity,
            Init::Torch,
            &mut rng,
        );
        let worst = check_with_batch(net, &mut rng, 32);
        assert!(worst < TOLERANCE, "{outputs} outputs: worst relative error {worst:e}");
    }
}

#[test]
fn the_check_itself_fails_on_a_wrong_gradient() {
    // Guard against a check that cannot fail: perturb one analytic gradient and make sure
    // the comparison notices.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let net: Mlp<f64> = Mlp::with_sizes(
        &[3, 4, 2],
        Activation::Tanh,
        Norm::None,
        Activation::Identity,
        Init::Torch,
        &mut rng,
    );
    let x = DMatrix::from_fn(3, 2, |_, _| rng.random_range(-1.0..1.0));
    let c = DMatrix::from_fn(2, 2, |_, _| rng.random_range(-1.0..1.0));
    let mut tape = net.tape(2);
    net.forward(x.as_view(), &mut tape);
    net.output_grad(&mut tape).copy_from(&c);
    let mut grads = vec![0.0; net.params().len()];
    net.backward(x.as_view(), &mut tape, Some(&mut grads), None);
    let mut shifted = net.clone();
    shifted.params_mut()[0] += H;
    let plus = loss(&shifted, &x, &c);
    shifted.params_mut()[0] -= 2.0 * H;
    let minus = loss(&shifted, &x, &c);
    let numeric = (plus - minus) / (2.0 * H);
    assert!(relative_error(grads[0], numeric) < TOLERANCE);
    assert!(relative_error(grads[0] * 1.001 + 1e-3, numeric) > TOLERANCE);
}

#[test]
fn acting_on_one_sample_matches_the_batch_forward_pass() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (norm, after) in [(Norm::None, false), (Norm::Erl, false), (Norm::Std, false), (Norm::Std, true)] {
        let net: Mlp<f64> = Mlp::with_sizes(
            &[5, 9, 9, 2],
            Activation::Elu,
            norm,
            Activation::Sigmoid,
            Init::Glorot,
            &mut rng,
        );
        let net = if after { net.with_norm_after_activation() } else { net };
        let x = DMatrix::from_fn(5, 4, |_, _| rng.random_range(-2.0..2.0));
        let mut tape = net.tape(4);
        let batch_out = net.forward(x.as_view(), &mut tape).clone();
        let mut scratch = Vec::new();
        for j in 0..4 {
            let column: Vec<f64> = x.column(j).iter().copied().collect();
            let one = net.forward_one(&column, &mut scratch);
            for (a, b) in one.iter().zip(batch_out.column(j).iter()) {
                assert!((a - b).abs() < 1e-12, "{norm:?}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn a_network_round_trips_through_serde_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let net: Mlp<f32> =
        Mlp::with_sizes(&[3, 16, 2], Activation::Relu, Norm::Erl, Activation::Tanh, Init::Torch, &mut rng);
    let text = serde_json::to_string(&net).unwrap();
    let back: Mlp<f32> = serde_json::from_str(&text).unwrap();
    assert_eq!(back, net);
}

#[test]
fn the_initialisation_schemes_have_their_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let torch: Mlp<f64> = Mlp::with_sizes(
        &[100, 50],
        Activation::Identity,
        Norm::None,
        Activation::Identity,
        Init::Torch,
        &mut rng,
    );
    assert!(torch.params().iter().all(|p| p.abs() <= 0.1));
    assert!(torch.params()[5000..].iter().any(|b| *b != 0.0), "torch biases are random");
    let glorot: Mlp<f64> = Mlp::with_sizes(
        &[100, 50],
        Activation::Identity,
        Norm::None,
        Activation::Identity,
        Init::Glorot,
        &mut rng,
    );
    let bound = (6.0_f64 / 150.0).sqrt();
    assert!(glorot.params()[..5000].iter().all(|p| p.abs() <= bound));
    assert!(glorot.params()[..5000].iter().any(|p| p.abs() > 0.9 * bound));
    assert!(glorot.params()[5000..].iter().all(|b| *b == 0.0));
    let cerl: Mlp<f64> = Mlp::with_sizes(
        &[100, 50],
        Activation::Identity,
        Norm::None,
        Activation::Identity,
        Init::KaimingCerl,
        &mut rng,
    );
    assert!(cerl.params()[5000..].iter().all(|b| *b == 0.01));
}

/// The deterministic policy gradient as TD3 composes it, in f64: actor → a = m·tanh →
/// critic on [s; a] → L = −mean Q, backpropagated through the critic's input into the actor.
#[test]
fn the_composed_policy_gradient_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (s, a, b, m) = (3, 2, 4, 0.4);
    let mut actor: Mlp<f64> =
        Mlp::with_sizes(&[s, 8, 8, a], Activation::Relu, Norm::None, Activation::Tanh, Init::Torch, &mut rng);
    let critic: Mlp<f64> = Mlp::with_sizes(
        &[s + a, 8, 8, 1],
        Activation::Relu,
        Norm::None,
        Activation::Identity,
        Init::Torch,
        &mut rng,
    );
    let obs = DMatrix::from_fn(s, b, |_, _| rng.random_range(-1.0..1.0));
    let loss = |actor: &Mlp<f64>| {
        let mut tape = actor.tape(b);
        let out = actor.forward(obs.as_view(), &mut tape).clone();
        let sa = DMatrix::from_fn(s + a, b, |i, j| if i < s { obs[(i, j)] } else { m * out[(i - s, j)] });
        let mut q_tape = critic.tape(b);
        -critic.forward(sa.as_view(), &mut q_tape).sum() / b as f64
    };
    let mut tape = actor.tape(b);
    let out = actor.forward(obs.as_view(), &mut tape).clone();
    let sa = DMatrix::from_fn(s + a, b, |i, j| if i < s { obs[(i, j)] } else { m * out[(i - s, j)] });
    let mut q_tape = critic.tape(b);
    critic.forward(sa.as_view(), &mut q_tape);
    critic.output_grad(&mut q_tape).fill(-1.0 / b as f64);
    let mut d_sa = DMatrix::zeros(s + a, b);
    critic.backward(sa.as_view(), &mut q_tape, None, Some(&mut d_sa));
    let d_out = actor.output_grad(&mut tape);
    for j in 0..b {
        for i in 0..a {
            d_out[(i, j)] = m * d_sa[(s + i, j)];
        }
    }
    let mut grads = vec![0.0; actor.params().len()];
    actor.backward(obs.as_view(), &mut tape, Some(&mut grads), None);
    let mut worst: f64 = 0.0;
    for (i, &analytic) in grads.iter().enumerate() {
        let original = actor.params()[i];
        actor.params_mut()[i] = original + H;
        let plus = loss(&actor);
        actor.params_mut()[i] = original - H;
        let minus = loss(&actor);
        actor.params_mut()[i] = original;
        worst = worst.max(relative_error(analytic, (plus - minus) / (2.0 * H)));
    }
    assert!(worst < TOLERANCE, "worst relative error {worst:e}");
}
