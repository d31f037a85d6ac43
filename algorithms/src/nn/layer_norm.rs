//! The two layer norms of ALGORITHM.md §1.3, over the feature dimension of each
//! sample (each column), with learned gain γ (starts at 1) and bias β (starts at 0).
//!
//! * LN-ERL (ERL's own): `y = γ ⊙ (x − mean) / (std + 1e-6) + β`, unbiased (n − 1) std.
//! * LN-STD (PyTorch's `nn.LayerNorm`, used by CERL): `y = γ ⊙ (x − mean) / √(var + 1e-5) + β`,
//!   biased variance.
//!
//! Backward, with `g = γ ⊙ dL/dy` and `x̂` the normalised input of one sample:
//! `dL/dx = s⁻¹ · (g − mean(g) − x̂ · k · Σᵢ gᵢ x̂ᵢ)`, where `s` is the divisor
//! (std + 1e-6, or √(var + 1e-5)) and `k = 1/n` for LN-STD, `k = s / ((n − 1)·std)` for
//! LN-ERL (whose divisor adds ε outside the square root).

use serde::{Deserialize, Serialize};

use super::Float;

/// Which normalisation follows a linear layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Norm {
    None,
    /// LN-ERL.
    Erl,
    /// LN-STD.
    Std,
}

/// What a normalised column needs for its backward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ColumnStats<T> {
    pub inv_divisor: T,
    pub k: T,
}

/// Columns whose sums run side by side. A sum over one column is a chain of dependent
/// additions, each waiting for the last; eight independent chains keep the adder busy. Every
/// column is still summed in row order from zero, so each sum is bit for bit the sequential
/// fold's, and results do not depend on how columns are grouped. The loops that hold these
/// sums, and the element-wise backward loop, also have AVX-512 and AVX2 copies chosen at run
/// time (eight lanes in one register rather than two): the same operations, the same bits.
pub(super) const LANES: usize = 8;

impl Norm {
    /// Normalises `column` in place to x̂ and returns what the backward pass needs.
    pub(super) fn normalise<T: Float>(self, column: &mut [T]) -> ColumnStats<T> {
        let n = T::lit(column.len() as f64);
        let mean = column.iter().fold(T::zero(), |a, &x| a + x) / n;
        let squares = column.iter().fold(T::zero(), |a, &x| a + (x - mean) * (x - mean));
        self.finish(column, mean, squares)
    }

    /// [`Norm::normalise`] on each `rows`-long column of `block` (at most [`LANES`] columns),
    /// pushing each column's stats in column order: the same bits, with the sums interleaved.
    pub(super) fn normalise_block<T: Float>(
        self,
        block: &mut [T],
        rows: usize,
        stats: &mut Vec<ColumnStats<T>>,
    ) {
        if block.len() != rows * LANES {
            block.chunks_exact_mut(rows).for_each(|column| stats.push(self.normalise(column)));
            return;
        }
        let n = T::lit(rows as f64);
        let means = lane_sums(block, rows, |_, x| x).map(|sum| sum / n);
        let squares = lane_sums(block, rows, |lane, x| (x - means[lane]) * (x - means[lane]));
        for ((column, mean), squares) in block.chunks_exact_mut(rows).zip(means).zip(squares) {
            stats.push(self.finish(column, mean, squares));
        }
    }

    /// x̂ from a column's mean and sum of squared deviations.
    fn finish<T: Float>(self, column: &mut [T], mean: T, squares: T) -> ColumnStats<T> {
        let n = T::lit(column.len() as f64);
        let (divisor, k) = match self {
            Self::None => return ColumnStats { inv_divisor: T::one(), k: T::zero() },
            Self::Erl => {
                let std = (squares / (n - T::one())).sqrt();
                let divisor = std + T::lit(1e-6);
                // A constant column has std = 0: the variance term contributes nothing.
                let k = if std > T::zero() { divisor / ((n - T::one()) * std) } else { T::zero() };
                (divisor, k)
            }
            Self::Std => ((squares / n + T::lit(1e-5)).sqrt(), T::one() / n),
        };
        let inv_divisor = T::one() / divisor;
        for x in column.iter_mut() {
            *x = (*x - mean) * inv_divisor;
        }
        ColumnStats { inv_divisor, k }
    }

    /// Turns `g = γ ⊙ dL/dy` (in `grad`) into `dL/dx` in place, for one column.
    pub(super) fn backward<T: Float>(stats: ColumnStats<T>, normalised: &[T], grad: &mut [T]) {
        let n = T::lit(grad.len() as f64);
        let mean_g = grad.iter().fold(T::zero(), |a, &g| a + g) / n;
        let dot = grad.iter().zip(normalised).fold(T::zero(), |a, (&g, &x)| a + g * x);
        backward_from_sums(stats, normalised, grad, mean_g, dot);
    }

    /// [`Norm::backward`] on each `rows`-long column of a block (at most [`LANES`] columns,
    /// with their stats): the same bits, with the sums interleaved.
    pub(super) fn backward_block<T: Float>(
        stats: &[ColumnStats<T>],
        normalised: &[T],
        grad: &mut [T],
        rows: usize,
    ) {
        if grad.len() != rows * LANES {
            let columns = grad.chunks_exact_mut(rows).zip(normalised.chunks_exact(rows)).zip(stats);
            columns.for_each(|((grad, normalised), &stats)| Self::backward(stats, normalised, grad));
            return;
        }
        let n = T::lit(rows as f64);
        let mean_g = lane_sums(grad, rows, |_, g| g).map(|sum| sum / n);
        let dots = lane_dots(grad, normalised, rows);
        let columns = grad.chunks_exact_mut(rows).zip(normalised.chunks_exact(rows)).zip(stats);
        for ((((grad, normalised), &stats), mean_g), dot) in columns.zip(mean_g).zip(dots) {
            backward_from_sums(stats, normalised, grad, mean_g, dot);
        }
    }
}

/// `dL/dx` of one column from `g`, its mean and `Σᵢ gᵢ x̂ᵢ` (the module's formula).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn backward_from_sums<T: Float>(stats: ColumnStats<T>, normalised: &[T], grad: &mut [T], mean_g: T, dot: T) {
    for (g, &x) in grad.iter_mut().zip(normalised) {
        *g = stats.inv_divisor * (*g - mean_g - x * stats.k * dot);
    }
}

/// `Σ_row term(lane, block[lane][row])` for each of the [`LANES`] columns of `block`, each in
/// row order from zero.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn lane_sums<T: Float>(block: &[T], rows: usize, term: impl Fn(usize, T) -> T) -> [T; LANES] {
    let columns: [&[T]; LANES] = std::array::from_fn(|lane| &block[lane * rows..(lane + 1) * rows]);
    let mut sums = [T::zero(); LANES];
    for row in 0..rows {
        for (lane, (sum, column)) in sums.iter_mut().zip(&columns).enumerate() {
            *sum += term(lane, column[row]);
        }
    }
    sums
}

/// `Σ_row a[lane][row] · b[lane][row]` for each of the [`LANES`] columns, in row order from zero.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn lane_dots<T: Float>(a: &[T], b: &[T], rows: usize) -> [T; LANES] {
    let a: [&[T]; LANES] = std::array::from_fn(|lane| &a[lane * rows..(lane + 1) * rows]);
    let b: [&[T]; LANES] = std::array::from_fn(|lane| &b[lane * rows..(lane + 1) * rows]);
    let mut sums = [T::zero(); LANES];
    for row in 0..rows {
        for lane in 0..LANES {
            sums[lane] += a[lane][row] * b[lane][row];
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column-major `rows × columns` matrix of awkward values (mixed signs and scales).
    fn values(rows: usize, columns: usize) -> Vec<f32> {
        (0..rows * columns)
            .map(|i| ((i * 7919 % 1013) as f32 - 506.0) * 0.013 * (1.0 + (i % 5) as f32))
            .collect()
    }

    /// Blocks (full and partial) give each column the bits the column-by-column code gives.
    #[test]
    fn blocks_normalise_and_backpropagate_bit_for_bit_like_single_columns() {
        let rows = 37;
        for norm in [Norm::Erl, Norm::Std] {
            for columns in [LANES, 3] {
                let x = values(rows, columns);
                let (mut by_column, mut by_block) = (x.clone(), x.clone());
                let column_stats: Vec<ColumnStats<f32>> =
                    by_column.chunks_exact_mut(rows).map(|c| norm.normalise(c)).collect();
                let mut block_stats = Vec::new();
                norm.normalise_block(&mut by_block, rows, &mut block_stats);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&by_block), bits(&by_column), "{norm:?}, {columns} columns: forward");
                assert_eq!(block_stats, column_stats);
                let upstream = values(rows, columns).iter().map(|g| g * 0.5 - 0.1).collect::<Vec<f32>>();
                let (mut by_column_grad, mut by_block_grad) = (upstream.clone(), upstream);
                for ((grad, normalised), &stats) in
                    by_column_grad.chunks_exact_mut(rows).zip(by_column.chunks_exact(rows)).zip(&column_stats)
                {
                    Norm::backward(stats, normalised, grad);
                }
                Norm::backward_block(&block_stats, &by_block, &mut by_block_grad, rows);
                assert_eq!(
                    bits(&by_block_grad),
                    bits(&by_column_grad),
                    "{norm:?}, {columns} columns: backward"
                );
            }
        }
    }
}
