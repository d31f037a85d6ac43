//! The passes' element-wise loops, each with AVX-512 and AVX2 copies chosen at run time
//! (`multiversion`): the compiler's default x86-64 target has only SSE2's four lanes. Every
//! element is computed by the same IEEE operations in the same order in every copy (lanes
//! hold independent elements; nothing is reassociated), so results are the same bits.

/// `values[i] = f(values[i], per_row[i mod n])` over a column-major matrix with columns of
/// `n = per_row.len()` rows (a bias, a gain).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn columns_with<T: Copy>(values: &mut [T], per_row: &[T], f: impl Fn(T, T) -> T) {
    for column in values.chunks_exact_mut(per_row.len()) {
        for (v, &r) in column.iter_mut().zip(per_row) {
            *v = f(*v, r);
        }
    }
}

/// `values[i] = f(values[i], other[i])`.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn zip_with<T: Copy>(values: &mut [T], other: &[T], f: impl Fn(T, T) -> T) {
    for (v, &o) in values.iter_mut().zip(other) {
        *v = f(*v, o);
    }
}

/// `sums[r] = Σ_columns matrix[r, column]`, each sum from zero in column order (a bias
/// gradient: one column per sample).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn sum_columns<T: Copy + std::ops::Add<Output = T>>(sums: &mut [T], matrix: &[T], zero: T) {
    sums.fill(zero);
    for column in matrix.chunks_exact(sums.len()) {
        for (s, &x) in sums.iter_mut().zip(column) {
            *s = *s + x;
        }
    }
}

/// A layer norm's gain and shift gradients: `d_gain[r] = Σ_columns grad[r, c] · normalised[r, c]`
/// and `d_shift[r] = Σ_columns grad[r, c]`, each sum from zero in column order.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn gain_and_shift_gradients<T>(
    d_gain: &mut [T],
    d_shift: &mut [T],
    grad: &[T],
    normalised: &[T],
    zero: T,
) where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    d_gain.fill(zero);
    d_shift.fill(zero);
    let rows = d_gain.len();
    for (column, normalised) in grad.chunks_exact(rows).zip(normalised.chunks_exact(rows)) {
        for (((dg, ds), &g), &x) in d_gain.iter_mut().zip(d_shift.iter_mut()).zip(column).zip(normalised) {
            *dg = *dg + g * x;
            *ds = *ds + g;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_loop_computes_what_it_says_element_by_element() {
        let mut values = vec![1.0_f32, 2.0, 3.0, 4.0, 5.0, 6.0];
        columns_with(&mut values, &[10.0, 20.0, 30.0], |v, b| v + b);
        assert_eq!(values, vec![11.0, 22.0, 33.0, 14.0, 25.0, 36.0]);
        zip_with(&mut values, &[1.0, 0.0, -1.0, 2.0, 0.5, 0.0], |v, o| v * o);
        assert_eq!(values, vec![11.0, 0.0, -33.0, 28.0, 12.5, 0.0]);
        let mut sums = vec![9.0_f32; 3];
        sum_columns(&mut sums, &values, 0.0);
        assert_eq!(sums, vec![39.0, 12.5, -33.0]);
        let (mut d_gain, mut d_shift) = (vec![7.0_f32; 3], vec![7.0_f32; 3]);
        gain_and_shift_gradients(&mut d_gain, &mut d_shift, &values, &[1.0, 2.0, 3.0, -1.0, 0.0, 1.0], 0.0);
        assert_eq!(d_gain, vec![11.0 - 28.0, 0.0, -99.0]);
        assert_eq!(d_shift, vec![39.0, 12.5, -33.0]);
    }
}
