//! The MLP's passes: forward on batches into a tape, backward from a tape into parameter
//! gradients and input gradients, and the matrix–vector path for one observation.

use faer_ext::IntoFaer;
use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut, DVectorView, DVectorViewMut, Dyn};

use super::{Layer, LayerSpec, LayerTape, Mlp, Tape, is_narrow};
use crate::nn::elementwise::{
    accumulate_gain_and_shift_gradients, columns_with, keep_and_scale_shift, sum_columns,
};
use crate::nn::layer_norm::LANES;
use crate::nn::{Float, Norm, narrow, whole, whole_mut};

/// A tape holds every column of a layer's activated output when its norm follows the
/// activation (`Mlp::tape`).
const KEEPS_ACTIVATED: &str = "the tape keeps the activated output of a layer whose norm follows it";

impl<T: Float> Mlp<T> {
    /// A tape for batches of `batch` samples.
    #[must_use]
    pub fn tape(&self, batch: usize) -> Tape<T> {
        let layers = self
            .layers
            .iter()
            .map(|layer| {
                let n = layer.spec.outputs;
                let normed = if layer.spec.norm == Norm::None { 0 } else { batch };
                let activated = if layer.spec.norm_after_activation { normed } else { 0 };
                LayerTape {
                    out: DMatrix::zeros(n, batch),
                    normalised: DMatrix::zeros(n, normed),
                    stats: Vec::with_capacity(normed),
                    grad: DMatrix::zeros(n, batch),
                    activated: DMatrix::zeros(n, activated),
                }
            })
            .collect();
        Tape { batch, layers, row: Vec::new() }
    }

    /// Forward pass on a batch `x` (`input_dim × batch`), keeping what `backward` needs in
    /// `tape`. Returns the output (`output_dim × batch`).
    ///
    /// # Panics
    /// If `x` has the wrong number of rows, or the tape was made for another batch size.
    pub fn forward<'t>(&self, x: DMatrixView<'_, T>, tape: &'t mut Tape<T>) -> &'t DMatrix<T> {
        assert_eq!(x.nrows(), self.input_dim(), "forward: input has the wrong dimension");
        assert_eq!(x.ncols(), tape.batch, "forward: tape was made for another batch size");
        for (index, layer) in self.layers.iter().enumerate() {
            let (done, rest) = tape.layers.split_at_mut(index);
            let here = &mut rest[0];
            let input = done.last().map_or(x, |previous| previous.out.as_view());
            if is_narrow(layer.spec.outputs) {
                narrow::forward(
                    self.weight_slice(layer),
                    layer.spec.outputs,
                    input,
                    &mut here.out,
                    &mut tape.row,
                );
            } else {
                T::product(whole_mut(&mut here.out), self.weight(layer).into_faer(), input.into_faer());
            }
            self.finish_layer(layer, here);
        }
        &tape.layers[self.layers.len() - 1].out
    }

    /// Bias, norm and activation on `here.out` (which holds `W·x`).
    fn finish_layer(&self, layer: &Layer, here: &mut LayerTape<T>) {
        let LayerSpec { outputs, norm, activation, .. } = layer.spec;
        let bias = &self.params[layer.bias..layer.bias + outputs];
        if norm == Norm::None {
            activation.apply_with_bias(here.out.as_mut_slice(), bias);
            return;
        }
        let gain = &self.params[layer.gain..layer.gain + outputs];
        let shift = &self.params[layer.shift..layer.shift + outputs];
        here.stats.clear();
        // Blocks of LANES columns, each taken from W·x to the layer's output while in cache: the
        // same operations on each element as whole-matrix passes, in one sweep over memory.
        let block_len = outputs * LANES;
        let after = layer.spec.norm_after_activation;
        let blocks = here.out.as_mut_slice().chunks_mut(block_len);
        let normalised = here.normalised.as_mut_slice().chunks_mut(block_len);
        // No columns unless the norm follows the activation.
        let mut activated = here.activated.as_mut_slice().chunks_mut(block_len);
        for (block, normalised) in blocks.zip(normalised) {
            if after {
                activation.apply_with_bias(block, bias);
                activated.next().expect(KEEPS_ACTIVATED).copy_from_slice(block);
            } else {
                columns_with(block, bias, |v, b| v + b);
            }
            norm.normalise_block(block, outputs, &mut here.stats);
            keep_and_scale_shift(block, normalised, gain, shift);
            if !after {
                activation.apply_in_place(block);
            }
        }
    }

    /// The gradient buffer of the output: write `dL/d(output)` here before `backward`.
    pub fn output_grad<'t>(&self, tape: &'t mut Tape<T>) -> &'t mut DMatrix<T> {
        tape.output_and_grad().1
    }

    /// Backward pass for the last `forward` on the same `x` and `tape`, from the gradient
    /// written into [`Mlp::output_grad`]. Writes (overwrites) parameter gradients into
    /// `param_grads` when given (same layout as [`Mlp::params`]) and `dL/dx` into `d_input`
    /// when given (`input_dim × batch`); skipping either skips its arithmetic.
    ///
    /// # Panics
    /// If a buffer has the wrong shape.
    pub fn backward(
        &self,
        x: DMatrixView<'_, T>,
        tape: &mut Tape<T>,
        mut param_grads: Option<&mut [T]>,
        mut d_input: Option<&mut DMatrix<T>>,
    ) {
        if let Some(grads) = &param_grads {
            assert_eq!(grads.len(), self.params.len(), "backward: gradient buffer of the wrong size");
        }
        let batch = tape.batch;
        for (index, layer) in self.layers.iter().enumerate().rev() {
            let (done, rest) = tape.layers.split_at_mut(index);
            let here = &mut rest[0];
            self.activation_and_norm_backward(layer, here, param_grads.as_deref_mut());
            let LayerSpec { inputs, outputs, .. } = layer.spec;
            // dZᵀ as a strided view of the contiguous gradient (no copy).
            let dz_t = DMatrixView::from_slice_with_strides_generic(
                here.grad.as_slice(),
                Dyn(batch),
                Dyn(outputs),
                Dyn(outputs),
                Dyn(1),
            );
            let input = done.last().map_or(x, |previous| previous.out.as_view());
            if let Some(grads) = param_grads.as_deref_mut() {
                let dw = &mut grads[layer.weight..layer.weight + inputs * outputs];
                if is_narrow(outputs) {
                    narrow::weight_grad(&here.grad, input, dw, &mut tape.row);
                } else {
                    // dW = dZ·Xᵀ, computed as dWᵀ = X·dZᵀ into a transposed view of dW's storage.
                    let dw_t = DMatrixViewMut::from_slice_with_strides_generic(
                        dw,
                        Dyn(inputs),
                        Dyn(outputs),
                        Dyn(outputs),
                        Dyn(1),
                    );
                    T::product(dw_t.into_faer(), input.into_faer(), dz_t.into_faer());
                }
                sum_columns(&mut grads[layer.bias..layer.bias + outputs], here.grad.as_slice(), T::zero());
            }
            // dX = Wᵀ·dZ: into the previous layer's gradient, or the caller's buffer.
            let target = match (done.last_mut(), d_input.as_deref_mut()) {
                (Some(previous), _) => Some(&mut previous.grad),
                (None, d) => d,
            };
            if let Some(d) = target {
                if is_narrow(outputs) {
                    narrow::input_grad(self.weight_slice(layer), outputs, &here.grad, d, &mut tape.row);
                } else {
                    let w_t = self.weight(layer).into_faer().transpose();
                    T::product(whole_mut(d), w_t, whole(&here.grad));
                }
            }
        }
    }

    /// Turns `here.grad` from `dL/d(out)` into `dL/d(Wx + b)`; accumulates norm gradients.
    fn activation_and_norm_backward(&self, layer: &Layer, here: &mut LayerTape<T>, grads: Option<&mut [T]>) {
        let LayerSpec { outputs, norm, activation, norm_after_activation, .. } = layer.spec;
        if norm == Norm::None {
            activation.backpropagate(here.grad.as_mut_slice(), here.out.as_slice());
            return;
        }
        if !norm_after_activation {
            activation.backpropagate(here.grad.as_mut_slice(), here.out.as_slice());
        }
        // Per block of LANES columns, while in cache: the gain and shift gradients (summed
        // column by column, so in the same order as one pass over the matrix), the norm's
        // backward pass, and the activation's when it came before the norm.
        let mut gain_and_shift = grads.map(|grads| {
            let (d_gain, d_shift) = grads[layer.gain..layer.shift + outputs].split_at_mut(outputs);
            d_gain.fill(T::zero());
            d_shift.fill(T::zero());
            (d_gain, d_shift)
        });
        let gain = &self.params[layer.gain..layer.gain + outputs];
        let block_len = outputs * LANES;
        let blocks = here.grad.as_mut_slice().chunks_mut(block_len);
        let normalised = here.normalised.as_slice().chunks(block_len);
        let mut activated = here.activated.as_slice().chunks(block_len);
        for ((block, normalised), stats) in blocks.zip(normalised).zip(here.stats.chunks(LANES)) {
            if let Some((d_gain, d_shift)) = gain_and_shift.as_mut() {
                accumulate_gain_and_shift_gradients(d_gain, d_shift, block, normalised);
            }
            columns_with(block, gain, |g, gamma| g * gamma);
            Norm::backward_block(stats, normalised, block, outputs);
            if norm_after_activation {
                activation.backpropagate(block, activated.next().expect(KEEPS_ACTIVATED));
            }
        }
    }

    /// Forward pass on one sample as matrix–vector products (acting), into `scratch`.
    /// Returns the output.
    ///
    /// # Panics
    /// If `x` has the wrong length.
    pub fn forward_one<'s>(&self, x: &[T], scratch: &'s mut Vec<Vec<T>>) -> &'s [T] {
        assert_eq!(x.len(), self.input_dim(), "forward_one: input has the wrong dimension");
        scratch.resize_with(self.layers.len(), Vec::new);
        for (index, layer) in self.layers.iter().enumerate() {
            let (done, rest) = scratch.split_at_mut(index);
            let out = &mut rest[0];
            let LayerSpec { outputs, norm, activation, .. } = layer.spec;
            out.resize(outputs, T::zero());
            let input = done.last().map_or(x, Vec::as_slice);
            let mut y = DVectorViewMut::from_slice(out, outputs);
            y.gemv(T::one(), &self.weight(layer), &DVectorView::from_slice(input, input.len()), T::zero());
            let bias = &self.params[layer.bias..layer.bias + outputs];
            for (v, &b) in out.iter_mut().zip(bias) {
                *v += b;
            }
            let after = layer.spec.norm_after_activation;
            if after {
                activation.apply_in_place(out);
            }
            if norm != Norm::None {
                norm.normalise(out);
                let gain = &self.params[layer.gain..layer.gain + outputs];
                let shift = &self.params[layer.shift..layer.shift + outputs];
                for ((v, &g), &s) in out.iter_mut().zip(gain).zip(shift) {
                    *v = g * *v + s;
                }
            }
            if !after {
                activation.apply_in_place(out);
            }
        }
        &scratch[self.layers.len() - 1]
    }
}
