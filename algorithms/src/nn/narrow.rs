//! Products for layers with at most five outputs (action heads, Q and V outputs).
//!
//! nalgebra sends a product with a dimension ≤ 5 to a fallback that calls a tiny `axpy` per
//! input column per sample (about 14% of a TD3 update on Hopper), and that fallback is
//! unsound on strided operands (dimforge/nalgebra#1616). These three loops work on slices
//! instead: dot products with sixteen running sums, and `axpy`s, which the compiler turns
//! into vector code. Every sum runs in a fixed order, so results are deterministic; AVX-512
//! and AVX2 copies are chosen at run time, which hold more lanes of the same sums (the same
//! bits).

use nalgebra::{DMatrix, DMatrixView};

use super::Float;

/// Lanes of the running sums in [`dot`].
const LANES: usize = 16;

/// `Σ a_i·b_i` with `LANES` interleaved partial sums, combined in order.
#[allow(clippy::inline_always, reason = "it must inline into the vector copies of its callers")]
#[inline(always)]
fn dot<T: Float>(a: &[T], b: &[T]) -> T {
    let mut partial = [T::zero(); LANES];
    let (a_blocks, b_blocks) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (a_tail, b_tail) = (a_blocks.remainder(), b_blocks.remainder());
    for (x, y) in a_blocks.zip(b_blocks) {
        for k in 0..LANES {
            partial[k] += x[k] * y[k];
        }
    }
    let tail = a_tail.iter().zip(b_tail).fold(T::zero(), |s, (&x, &y)| s + x * y);
    partial.iter().fold(T::zero(), |s, &p| s + p) + tail
}

/// Row `o` of the column-major `outputs × inputs` matrix `w`, into `row`.
fn copy_row<T: Float>(w: &[T], outputs: usize, o: usize, row: &mut Vec<T>) {
    row.clear();
    row.extend(w.iter().skip(o).step_by(outputs).copied());
}

/// `y = W·x` (outputs × batch), W column-major `outputs × inputs`.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn forward<T: Float>(
    w: &[T],
    outputs: usize,
    x: DMatrixView<'_, T>,
    y: &mut DMatrix<T>,
    row: &mut Vec<T>,
) {
    for o in 0..outputs {
        copy_row(w, outputs, o, row);
        for j in 0..x.ncols() {
            y[(o, j)] = dot(row, x.column(j).as_slice());
        }
    }
}

/// `dx = Wᵀ·dz` (inputs × batch).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn input_grad<T: Float>(
    w: &[T],
    outputs: usize,
    dz: &DMatrix<T>,
    dx: &mut DMatrix<T>,
    row: &mut Vec<T>,
) {
    // The slice's fill is one `memset`; nalgebra's walks the matrix element by element.
    dx.as_mut_slice().fill(T::zero());
    for o in 0..outputs {
        copy_row(w, outputs, o, row);
        for j in 0..dz.ncols() {
            let g = dz[(o, j)];
            for (d, &wi) in dx.column_mut(j).as_mut_slice().iter_mut().zip(row.iter()) {
                *d += wi * g;
            }
        }
    }
}

/// `dW = dz·xᵀ` into the column-major `outputs × inputs` slice `dw`.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn weight_grad<T: Float>(dz: &DMatrix<T>, x: DMatrixView<'_, T>, dw: &mut [T], row: &mut Vec<T>) {
    let outputs = dz.nrows();
    for o in 0..outputs {
        row.clear();
        row.resize(x.nrows(), T::zero());
        for j in 0..x.ncols() {
            let g = dz[(o, j)];
            for (r, &xi) in row.iter_mut().zip(x.column(j).as_slice()) {
                *r += g * xi;
            }
        }
        for (stored, &value) in dw.iter_mut().skip(o).step_by(outputs).zip(row.iter()) {
            *stored = value;
        }
    }
}
