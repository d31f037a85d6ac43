//! Multi-layer perceptrons on nalgebra with hand-written backward passes
//! (ALGORITHM.md §1.3–1.5).
//!
//! Layout: a batch is a column-major matrix with one **column per sample** (features ×
//! batch), so gathering a minibatch copies contiguous samples and every layer is one GEMM
//! `Z = W·X` (faer's kernel, on nalgebra's storage). Each network keeps all its
//! parameters in one flat vector ([`Mlp::params`]); weight matrices are views into it. That
//! makes Adam, Polyak averaging, serialisation and checkpoints a loop over one slice.
//!
//! Networks are generic over the scalar: agents use `f32`; the gradient checks run the same
//! code in `f64` against central finite differences.

mod activation;
mod adam;
mod elementwise;
pub mod exp;
mod init;
mod layer_norm;
mod mlp;
mod narrow;
pub mod product_census;

use nalgebra::DMatrix;

pub use activation::Activation;
pub use adam::Adam;
pub use init::Init;
pub use layer_norm::Norm;
pub use mlp::{LayerSpec, Mlp, ShapeError, Tape, Tensor, TensorKind};

/// The scalar types networks are built on (`f32` for agents, `f64` for gradient checks).
pub trait Float:
    nalgebra::RealField + Copy + serde::Serialize + serde::de::DeserializeOwned + Send + Sync + 'static
{
    /// Converts an `f64` constant.
    fn lit(value: f64) -> Self;
    /// Converts to `f64` (for diagnostics and losses).
    fn as_f64(self) -> f64;
    /// The smallest positive normal value.
    fn smallest_normal() -> Self;
    /// `eˣ`; for `f32` the crate's own, bit for bit glibc's `expf` on every platform
    /// ([`exp`]).
    #[must_use]
    fn exp_of(self) -> Self;
    /// `values[i] = ELU(values[i])` (α = 1), vectorised for `f32`.
    fn elu_in_place(values: &mut [Self]);
    /// `values[i] = 1 / (1 + e^(−values[i]))`, vectorised for `f32`.
    fn sigmoid_in_place(values: &mut [Self]);
    /// `dst = lhs·rhs`, overwriting `dst`, on one thread: the passes' matrix products.
    fn product(dst: faer::MatMut<'_, Self>, lhs: faer::MatRef<'_, Self>, rhs: faer::MatRef<'_, Self>);
}

/// faer's product, one thread (the cell's threads run whole learners and episodes, not parts
/// of one product). faer picks its kernels by the CPU's instruction sets at run time, as
/// matrixmultiply did: results are identical run to run on one kind of CPU.
macro_rules! faer_product {
    () => {
        fn product(dst: faer::MatMut<'_, Self>, lhs: faer::MatRef<'_, Self>, rhs: faer::MatRef<'_, Self>) {
            product_census::note(&dst, &lhs, &rhs);
            faer::linalg::matmul::matmul(dst, faer::Accum::Replace, lhs, rhs, 1.0, faer::Par::Seq);
        }
    };
}

impl Float for f32 {
    fn lit(value: f64) -> Self {
        value as f32
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
    fn smallest_normal() -> Self {
        f32::MIN_POSITIVE
    }
    fn exp_of(self) -> Self {
        exp::exp(self)
    }
    fn elu_in_place(values: &mut [Self]) {
        exp::elu_in_place(values);
    }
    fn sigmoid_in_place(values: &mut [Self]) {
        exp::sigmoid_in_place(values);
    }
    faer_product!();
}

impl Float for f64 {
    fn lit(value: f64) -> Self {
        value
    }
    fn as_f64(self) -> f64 {
        self
    }
    fn smallest_normal() -> Self {
        f64::MIN_POSITIVE
    }
    fn exp_of(self) -> Self {
        self.exp()
    }
    fn elu_in_place(values: &mut [Self]) {
        for v in values {
            *v = Activation::Elu.apply(*v);
        }
    }
    fn sigmoid_in_place(values: &mut [Self]) {
        for v in values {
            *v = Activation::Sigmoid.apply(*v);
        }
    }
    faer_product!();
}

/// `dst = lhs·rhs` with the product the networks' passes use (for benchmarks that compare a
/// learner with its own kernel).
///
/// # Panics
/// If the shapes do not chain.
pub fn product<T: Float>(dst: &mut DMatrix<T>, lhs: &DMatrix<T>, rhs: &DMatrix<T>) {
    assert!(
        lhs.ncols() == rhs.nrows() && dst.shape() == (lhs.nrows(), rhs.ncols()),
        "product: shapes do not chain"
    );
    T::product(whole_mut(dst), whole(lhs), whole(rhs));
}

/// All of `matrix` as faer's view (no copy).
pub(crate) fn whole<T: Float>(matrix: &DMatrix<T>) -> faer::MatRef<'_, T> {
    use faer_ext::IntoFaer;
    matrix.view((0, 0), matrix.shape()).into_faer()
}

/// All of `matrix` as faer's mutable view (no copy).
pub(crate) fn whole_mut<T: Float>(matrix: &mut DMatrix<T>) -> faer::MatMut<'_, T> {
    use faer_ext::IntoFaer;
    let shape = matrix.shape();
    matrix.view_mut((0, 0), shape).into_faer()
}

/// Soft target update `θ_targ ← τ·θ + (1 − τ)·θ_targ` (§1.5).
///
/// # Panics
/// If the two networks have different parameter counts.
pub fn polyak_update<T: Float>(target: &mut [T], online: &[T], tau: T) {
    assert_eq!(target.len(), online.len(), "polyak: networks of different shapes");
    polyak_loop(target, online, tau, T::one() - tau);
}

/// Sixteen or eight lanes a step where the CPU has AVX-512 or AVX2 (chosen at run time); the
/// same bits either way.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn polyak_loop<T: Float>(target: &mut [T], online: &[T], tau: T, keep: T) {
    for (t, &o) in target.iter_mut().zip(online) {
        *t = tau * o + keep * *t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyak_moves_the_target_a_fraction_tau_towards_the_online_network() {
        let mut target = vec![0.0_f64, 10.0];
        polyak_update(&mut target, &[1.0, 0.0], 0.25);
        assert_eq!(target, vec![0.25, 7.5]);
    }
}
