//! The MLP: `linear → [layer norm] → activation` per layer, forward and backward on
//! batches (one column per sample), and a matrix–vector path for acting on one observation.

use nalgebra::{DMatrix, DMatrixView};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::layer_norm::ColumnStats;
use super::{Activation, Float, Init, Norm};

mod passes;

/// The widest layer [`narrow`]'s kernels take (a critic's Q, an actor's few actions). They
/// were written for nalgebra's slow and unsound fallback at these sizes (see [`narrow`]);
/// against faer's product they have not been measured again.
const NARROW_OUTPUTS: usize = 5;

/// Layers this narrow go through [`narrow`]'s kernels instead of a general product.
fn is_narrow(outputs: usize) -> bool {
    outputs <= NARROW_OUTPUTS
}

/// One layer: `outputs` units fed by `inputs`, then an optional norm, then an activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LayerSpec {
    pub inputs: usize,
    pub outputs: usize,
    pub norm: Norm,
    pub activation: Activation,
    /// `linear → activation → norm` (CERL's order) instead of `linear → norm → activation`.
    #[serde(default)]
    pub norm_after_activation: bool,
}

/// What a parameter tensor is (neuroevolution treats weights and vectors differently).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TensorKind {
    Weight,
    Bias,
    NormGain,
    NormShift,
}

/// One parameter tensor inside [`Mlp::params`]: `rows × cols`, column-major from `offset`
/// (a vector has `cols = 1`). A weight matrix has one row per output unit, like PyTorch's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tensor {
    pub kind: TensorKind,
    pub offset: usize,
    pub rows: usize,
    pub cols: usize,
}

impl Tensor {
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index in the flat parameter vector of element (row, col).
    #[must_use]
    pub fn index(&self, row: usize, col: usize) -> usize {
        self.offset + row + col * self.rows
    }
}

/// Where a layer's parameters live in the flat parameter vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct Layer {
    spec: LayerSpec,
    /// `outputs × inputs`, column-major.
    weight: usize,
    bias: usize,
    /// Norm gain γ and shift β (`outputs` each), when the layer has a norm.
    gain: usize,
    shift: usize,
}

/// A multi-layer perceptron whose parameters are one flat vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "T: Float")]
pub struct Mlp<T> {
    layers: Vec<Layer>,
    params: Vec<T>,
}

/// What a forward pass keeps for the backward pass, and the buffers both reuse. Allocated
/// once per batch size, so a training step does not allocate. Every pass overwrites it, so it
/// serialises as its shapes only ([`crate::scratch`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "T: Float")]
pub struct Tape<T: Float> {
    batch: usize,
    layers: Vec<LayerTape<T>>,
    /// A weight row, for the narrow-layer kernels.
    #[serde(skip)]
    row: Vec<T>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "T: Float")]
struct LayerTape<T: Float> {
    /// Post-activation outputs (`outputs × batch`).
    #[serde(with = "crate::scratch::matrix")]
    out: DMatrix<T>,
    /// x̂ before gain and shift, for layers with a norm.
    #[serde(with = "crate::scratch::matrix")]
    normalised: DMatrix<T>,
    /// Filled by each forward pass (cleared first); its capacity is not state.
    #[serde(skip)]
    stats: Vec<ColumnStats<T>>,
    /// Gradient with respect to `out`, turned into the pre-activation gradient in place.
    #[serde(with = "crate::scratch::matrix")]
    grad: DMatrix<T>,
    /// The activation's output before the norm, for layers with the norm after it.
    #[serde(with = "crate::scratch::matrix")]
    activated: DMatrix<T>,
}

impl<T: Float> Tape<T> {
    /// The output of the last forward pass.
    #[must_use]
    pub fn output(&self) -> &DMatrix<T> {
        &self.layers[self.layers.len() - 1].out
    }

    /// The output, and the buffer for `dL/d(output)` that `backward` starts from.
    pub fn output_and_grad(&mut self) -> (&DMatrix<T>, &mut DMatrix<T>) {
        let last = self.layers.len() - 1;
        let layer = &mut self.layers[last];
        (&layer.out, &mut layer.grad)
    }

    /// The batch size this tape was made for.
    #[must_use]
    pub fn batch(&self) -> usize {
        self.batch
    }
}

/// Where each layer's parameters go in the flat vector, and the vector's length.
fn layout(specs: &[LayerSpec]) -> (Vec<Layer>, usize) {
    let mut offset = 0;
    let mut take = |n: usize| {
        offset += n;
        offset - n
    };
    let layers = specs
        .iter()
        .map(|&spec| {
            let weight = take(spec.outputs * spec.inputs);
            let bias = take(spec.outputs);
            let (gain, shift) =
                if spec.norm == Norm::None { (0, 0) } else { (take(spec.outputs), take(spec.outputs)) };
            Layer { spec, weight, bias, gain, shift }
        })
        .collect();
    (layers, offset)
}

/// Why layers and parameters read from a file make no network.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShapeError {
    #[error("a network needs at least one layer")]
    NoLayers,
    #[error("layer sizes do not chain: {outputs} outputs feed {inputs} inputs")]
    Unchained { outputs: usize, inputs: usize },
    #[error("these layers have {expected} parameters, not {found}")]
    ParameterCount { expected: usize, found: usize },
}

impl<T: Float> Mlp<T> {
    /// A network of the given layers with the given parameters (in [`Self::params`]' order):
    /// the inverse of [`Self::layer_specs`] and [`Self::params`], for networks read from a file.
    pub fn from_parts(specs: &[LayerSpec], params: Vec<T>) -> Result<Self, ShapeError> {
        if specs.is_empty() {
            return Err(ShapeError::NoLayers);
        }
        if let Some(pair) = specs.windows(2).find(|p| p[0].outputs != p[1].inputs) {
            return Err(ShapeError::Unchained { outputs: pair[0].outputs, inputs: pair[1].inputs });
        }
        let (layers, len) = layout(specs);
        if params.len() != len {
            return Err(ShapeError::ParameterCount { expected: len, found: params.len() });
        }
        Ok(Self { layers, params })
    }

    /// A network of the given layers with every parameter 0 (to be filled in).
    pub fn zeros(specs: &[LayerSpec]) -> Result<Self, ShapeError> {
        Self::from_parts(specs, vec![T::lit(0.0); layout(specs).1])
    }

    /// The layers, first to last.
    #[must_use]
    pub fn layer_specs(&self) -> Vec<LayerSpec> {
        self.layers.iter().map(|l| l.spec).collect()
    }

    /// A network with the given layers, initialised by `init` from `rng` (norm gains 1,
    /// shifts 0).
    ///
    /// # Panics
    /// If consecutive layers' sizes do not chain or `layers` is empty (a programming error).
    pub fn new(layers: &[LayerSpec], init: Init, rng: &mut dyn RngCore) -> Self {
        assert!(!layers.is_empty(), "an MLP needs at least one layer");
        for pair in layers.windows(2) {
            assert_eq!(pair[0].outputs, pair[1].inputs, "layer sizes do not chain");
        }
        let (layers, offset) = layout(layers);
        let mut params = vec![0.0_f64; offset];
        for layer in &layers {
            let LayerSpec { inputs, outputs, norm, .. } = layer.spec;
            let (head, tail) = params.split_at_mut(layer.bias);
            init.fill(inputs, outputs, &mut head[layer.weight..], &mut tail[..outputs], rng);
            if norm != Norm::None {
                params[layer.gain..layer.gain + outputs].fill(1.0);
            }
        }
        Self { layers, params: params.into_iter().map(T::lit).collect() }
    }

    /// `sizes[0] → sizes[1] → … → sizes[k]`, with `hidden` (and `norm`) after every layer but
    /// the last, and `output` after the last (§1.3's `MLP[n0, …, nk]`).
    pub fn with_sizes(
        sizes: &[usize],
        hidden: Activation,
        norm: Norm,
        output: Activation,
        init: Init,
        rng: &mut dyn RngCore,
    ) -> Self {
        let last = sizes.len() - 2;
        let specs: Vec<LayerSpec> = sizes
            .windows(2)
            .enumerate()
            .map(|(i, pair)| LayerSpec {
                inputs: pair[0],
                outputs: pair[1],
                norm: if i == last { Norm::None } else { norm },
                activation: if i == last { output } else { hidden },
                norm_after_activation: false,
            })
            .collect();
        Self::new(&specs, init, rng)
    }

    /// The same network with every norm placed after its layer's activation
    /// (`linear → activation → norm`, CERL's order); parameters are unchanged.
    #[must_use]
    pub fn with_norm_after_activation(mut self) -> Self {
        for layer in &mut self.layers {
            layer.spec.norm_after_activation = layer.spec.norm != Norm::None;
        }
        self
    }

    #[must_use]
    pub fn input_dim(&self) -> usize {
        self.layers[0].spec.inputs
    }

    #[must_use]
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].spec.outputs
    }

    /// All parameters, layer by layer: weights (column-major), biases, norm gains, shifts.
    #[must_use]
    pub fn params(&self) -> &[T] {
        &self.params
    }

    pub fn params_mut(&mut self) -> &mut [T] {
        &mut self.params
    }

    /// Every parameter tensor, layer by layer: weight, bias, then norm gain and shift.
    #[must_use]
    pub fn tensors(&self) -> Vec<Tensor> {
        let mut tensors = Vec::new();
        for layer in &self.layers {
            let LayerSpec { inputs, outputs, norm, .. } = layer.spec;
            tensors.push(Tensor {
                kind: TensorKind::Weight,
                offset: layer.weight,
                rows: outputs,
                cols: inputs,
            });
            tensors.push(Tensor { kind: TensorKind::Bias, offset: layer.bias, rows: outputs, cols: 1 });
            if norm != Norm::None {
                tensors.push(Tensor {
                    kind: TensorKind::NormGain,
                    offset: layer.gain,
                    rows: outputs,
                    cols: 1,
                });
                tensors.push(Tensor {
                    kind: TensorKind::NormShift,
                    offset: layer.shift,
                    rows: outputs,
                    cols: 1,
                });
            }
        }
        tensors
    }

    /// Floating-point operations of one forward pass per sample, counting a multiply-add as
    /// two (ALGORITHM.md §10's convention: bias, activation and norm work ignored).
    #[must_use]
    pub fn forward_flops_per_sample(&self) -> usize {
        self.layers.iter().map(|l| 2 * l.spec.inputs * l.spec.outputs).sum()
    }

    fn weight_slice(&self, layer: &Layer) -> &[T] {
        &self.params[layer.weight..layer.weight + layer.spec.inputs * layer.spec.outputs]
    }

    fn weight(&self, layer: &Layer) -> DMatrixView<'_, T> {
        let LayerSpec { inputs, outputs, .. } = layer.spec;
        DMatrixView::from_slice(&self.params[layer.weight..layer.weight + inputs * outputs], outputs, inputs)
    }
}
