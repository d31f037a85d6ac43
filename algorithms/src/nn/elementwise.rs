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

/// A layer norm's gain and shift gradients, added column by column: `d_gain[r] += Σ_c grad[r, c]
/// · normalised[r, c]` and `d_shift[r] += Σ_c grad[r, c]`, the columns in order. Called on
/// consecutive blocks of columns after zeroing both, each sum is the one-pass sum from zero.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn accumulate_gain_and_shift_gradients<T>(
    d_gain: &mut [T],
    d_shift: &mut [T],
    grad: &[T],
    normalised: &[T],
) where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let rows = d_gain.len();
    for (column, normalised) in grad.chunks_exact(rows).zip(normalised.chunks_exact(rows)) {
        for (((dg, ds), &g), &x) in d_gain.iter_mut().zip(d_shift.iter_mut()).zip(column).zip(normalised) {
            *dg = *dg + g * x;
            *ds = *ds + g;
        }
    }
}

/// A layer norm's output from x̂ in `values`, keeping x̂ in `kept`: `kept[i] = x̂` and
/// `values[i] = gain[r] · x̂ + shift[r]`, the product rounded before the sum (Rust does not
/// fuse them), as two separate passes would give it.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub(super) fn keep_and_scale_shift<T>(values: &mut [T], kept: &mut [T], gain: &[T], shift: &[T])
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let rows = gain.len();
    for (column, kept) in values.chunks_exact_mut(rows).zip(kept.chunks_exact_mut(rows)) {
        for (((v, k), &g), &s) in column.iter_mut().zip(kept).zip(gain).zip(shift) {
            *k = *v;
            *v = g * *v + s;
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
        let (mut d_gain, mut d_shift) = (vec![1.0_f32; 3], vec![2.0_f32; 3]);
        accumulate_gain_and_shift_gradients(
            &mut d_gain,
            &mut d_shift,
            &values,
            &[1.0, 2.0, 3.0, -1.0, 0.0, 1.0],
        );
        assert_eq!(d_gain, vec![1.0 + 11.0 - 28.0, 1.0, 1.0 - 99.0]);
        assert_eq!(d_shift, vec![2.0 + 39.0, 2.0 + 12.5, 2.0 - 33.0]);
        let mut kept = vec![0.0_f32; 6];
        keep_and_scale_shift(&mut values, &mut kept, &[2.0, 3.0, 0.5], &[1.0, -1.0, 0.0]);
        assert_eq!(kept, vec![11.0, 0.0, -33.0, 28.0, 12.5, 0.0]);
        assert_eq!(values, vec![23.0, -1.0, -16.5, 57.0, 36.5, 0.0]);
    }
}
