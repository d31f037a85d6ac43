//! A count of the passes' matrix products by shape and memory layout, so that a benchmark
//! can split an update's time into its products (each timed alone) and everything else.
//!
//! Counting is off unless [`census`] turns it on for the calling thread; off, a product pays
//! one thread-local read, against the microseconds the smallest product takes.

use std::cell::RefCell;
use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::Float;

/// How a matrix operand is laid out in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Layout {
    /// Columns contiguous (nalgebra's own storage).
    ColumnMajor,
    /// Rows contiguous: a transposed view of column-major storage (Wᵀ, dWᵀ).
    RowMajor,
}

impl Layout {
    /// The layout of an operand with `rows` rows `row_stride` apart (a single row reads the
    /// same either way, and counts as column-major).
    fn of(row_stride: isize, rows: usize) -> Self {
        if row_stride == 1 || rows == 1 { Self::ColumnMajor } else { Self::RowMajor }
    }

    /// `N` for column-major, `T` for a transposed (row-major) view, as BLAS writes them.
    #[must_use]
    pub fn letter(self) -> char {
        match self {
            Self::ColumnMajor => 'N',
            Self::RowMajor => 'T',
        }
    }
}

/// One product `dst (m×n) = lhs (m×k) · rhs (k×n)` with its operands' layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ProductShape {
    pub m: usize,
    pub k: usize,
    pub n: usize,
    pub dst: Layout,
    pub lhs: Layout,
    pub rhs: Layout,
}

impl ProductShape {
    /// Multiply-adds count twice, as ALGORITHM.md §10 counts an update's FLOPs.
    #[must_use]
    pub fn flops(&self) -> f64 {
        2.0 * (self.m * self.k * self.n) as f64
    }

    /// Computes this product `repetitions` times on operands of its shape and layouts (to time
    /// it alone) and returns the last result. The operands' values are fixed and do not change
    /// the rate.
    #[must_use]
    pub fn run_alone<T: Float>(&self, repetitions: usize) -> DMatrix<T> {
        let operand = |rows: usize, cols: usize, layout: Layout| match layout {
            Layout::ColumnMajor => faer::Mat::<T>::from_fn(rows, cols, filler),
            Layout::RowMajor => faer::Mat::<T>::from_fn(cols, rows, |i, j| filler(j, i)),
        };
        let (lhs, rhs) = (operand(self.m, self.k, self.lhs), operand(self.k, self.n, self.rhs));
        let mut dst = operand(self.m, self.n, self.dst);
        for _ in 0..repetitions {
            let out = match self.dst {
                Layout::ColumnMajor => dst.as_mut(),
                Layout::RowMajor => dst.as_mut().transpose_mut(),
            };
            T::product(out, view(&lhs, self.lhs), view(&rhs, self.rhs));
        }
        let result = view(&dst, self.dst);
        DMatrix::from_fn(self.m, self.n, |i, j| result[(i, j)])
    }
}

/// `matrix` as an operand of `layout`: itself, or the transposed view of its storage.
fn view<T: Float>(matrix: &faer::Mat<T>, layout: Layout) -> faer::MatRef<'_, T> {
    match layout {
        Layout::ColumnMajor => matrix.as_ref(),
        Layout::RowMajor => matrix.as_ref().transpose(),
    }
}

/// The operands' entries, a function of the position only.
#[must_use]
pub fn filler<T: Float>(i: usize, j: usize) -> T {
    T::lit(((i * 7 + j * 3) % 17) as f64 * 0.05 - 0.4)
}
thread_local! {
    static COUNTS: RefCell<Option<BTreeMap<ProductShape, u64>>> = const { RefCell::new(None) };
}

/// Runs `work` with counting on for this thread and returns what it returned together with
/// how many products of each shape it computed (on this thread).
pub fn census<R>(work: impl FnOnce() -> R) -> (R, BTreeMap<ProductShape, u64>) {
    let outer = COUNTS.with(|counts| counts.borrow_mut().replace(BTreeMap::new()));
    let result = work();
    let counted =
        COUNTS.with(|counts| std::mem::replace(&mut *counts.borrow_mut(), outer)).unwrap_or_default();
    (result, counted)
}

/// Counts one product, if a census is on for this thread.
pub(super) fn note<T>(dst: &faer::MatMut<'_, T>, lhs: &faer::MatRef<'_, T>, rhs: &faer::MatRef<'_, T>) {
    COUNTS.with(|counts| {
        if let Some(map) = counts.borrow_mut().as_mut() {
            let shape = ProductShape {
                m: lhs.nrows(),
                k: lhs.ncols(),
                n: rhs.ncols(),
                dst: Layout::of(dst.row_stride(), dst.nrows()),
                lhs: Layout::of(lhs.row_stride(), lhs.nrows()),
                rhs: Layout::of(rhs.row_stride(), rhs.nrows()),
            };
            *map.entry(shape).or_insert(0) += 1;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{Activation, Init, Mlp, Norm};

    #[test]
    fn a_forward_and_backward_pass_count_the_products_the_layers_imply() {
        // 14 → 400 → 300 → 1: the last layer is narrow and has its own kernel, not a product.
        let mut rng = crate::seeding::stream(0, "census-test");
        let sizes = [14, 400, 300, 1];
        let net = Mlp::<f32>::with_sizes(
            &sizes,
            Activation::Relu,
            Norm::None,
            Activation::Identity,
            Init::Torch,
            &mut rng,
        );
        let batch = 100;
        let mut tape = net.tape(batch);
        let x = DMatrix::<f32>::from_element(14, batch, 0.1);
        let mut grads = vec![0.0; net.params().len()];
        let ((), counted) = census(|| {
            net.forward(x.as_view(), &mut tape);
            tape.output_and_grad().1.fill(1.0);
            net.backward(x.as_view(), &mut tape, Some(&mut grads), None);
        });
        let (col, row) = (Layout::ColumnMajor, Layout::RowMajor);
        let expected = BTreeMap::from([
            // Forward: W·X for the two wide layers.
            (ProductShape { m: 400, k: 14, n: 100, dst: col, lhs: col, rhs: col }, 1),
            (ProductShape { m: 300, k: 400, n: 100, dst: col, lhs: col, rhs: col }, 1),
            // dWᵀ = X·dZᵀ into a transposed view of dW's storage, for both.
            (ProductShape { m: 14, k: 100, n: 400, dst: row, lhs: col, rhs: row }, 1),
            (ProductShape { m: 400, k: 100, n: 300, dst: row, lhs: col, rhs: row }, 1),
            // dX = Wᵀ·dZ into the first layer's gradient; none into the input (not asked for).
            (ProductShape { m: 400, k: 300, n: 100, dst: col, lhs: row, rhs: col }, 1),
        ]);
        assert_eq!(counted, expected);
        // Off again outside a census.
        net.forward(x.as_view(), &mut tape);
        assert!(COUNTS.with(|counts| counts.borrow().is_none()));
    }

    #[test]
    fn a_product_run_alone_is_the_product_in_every_layout() {
        let (m, k, n) = (3, 4, 2);
        let lhs = DMatrix::<f64>::from_fn(m, k, filler);
        let rhs = DMatrix::<f64>::from_fn(k, n, filler);
        let expected = &lhs * &rhs;
        let layouts = [Layout::ColumnMajor, Layout::RowMajor];
        let combinations = layouts
            .into_iter()
            .flat_map(|d| layouts.into_iter().flat_map(move |l| layouts.map(|r| (d, l, r))));
        for (dst, lhs_layout, rhs_layout) in combinations {
            let shape = ProductShape { m, k, n, dst, lhs: lhs_layout, rhs: rhs_layout };
            let got = shape.run_alone::<f64>(2);
            assert!((got - &expected).abs().max() < 1e-12, "{shape:?}");
            assert_eq!(shape.flops(), 48.0);
        }
    }
}
