//! NumPy's float64 summation order, so that reward terms match Gymnasium to the bit
//! (TASKS.md §3.5).
//!
//! `np.sum` on a contiguous float64 array uses pairwise summation: below 8 elements a
//! plain loop; up to 128 elements eight running partial sums combined as
//! ((p0+p1)+(p2+p3))+((p4+p5)+(p6+p7)), then the leftovers one by one; above 128 the
//! array is split in two (the first half a multiple of 8 long) and each half summed so.

/// NumPy's block size for pairwise summation (`PW_BLOCKSIZE`).
const BLOCK: usize = 128;

/// `np.sum(values)` for a contiguous float64 array, in NumPy's order.
#[must_use]
pub fn numpy_sum(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 8 {
        values.iter().fold(0.0, |acc, &v| acc + v)
    } else if n <= BLOCK {
        let mut partial = [0.0; 8];
        partial.copy_from_slice(&values[..8]);
        let blocked = n - n % 8;
        for chunk in values[8..blocked].chunks_exact(8) {
            for (p, &v) in partial.iter_mut().zip(chunk) {
                *p += v;
            }
        }
        let [p0, p1, p2, p3, p4, p5, p6, p7] = partial;
        let head = ((p0 + p1) + (p2 + p3)) + ((p4 + p5) + (p6 + p7));
        values[blocked..].iter().fold(head, |acc, &v| acc + v)
    } else {
        let half = n / 2;
        let split = half - half % 8;
        numpy_sum(&values[..split]) + numpy_sum(&values[split..])
    }
}

/// `np.sum(np.square(values))`: squares first (each rounded), then NumPy's order.
#[must_use]
pub fn numpy_sum_of_squares(values: &[f64]) -> f64 {
    // At most 84 terms in any task (Ant's contact forces); a stack buffer avoids allocating.
    let mut squares = [0.0; BLOCK];
    if values.len() > BLOCK {
        let owned: Vec<f64> = values.iter().map(|v| v * v).collect();
        return numpy_sum(&owned);
    }
    for (s, v) in squares.iter_mut().zip(values) {
        *s = v * v;
    }
    numpy_sum(&squares[..values.len()])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1e16 + 1 rounds back to 1e16 (a tie, to even), so summing 1e16 then ones one by one
    /// loses every one, while pairing the ones first keeps them. Expected values by hand.
    #[test]
    fn below_eight_elements_the_sum_is_sequential() {
        assert_eq!(numpy_sum(&[1e16, 1.0, 1.0, 1.0]), 1e16);
        assert_eq!(numpy_sum(&[]), 0.0);
    }

    #[test]
    fn eight_elements_are_summed_pairwise() {
        // ((1e16+1)+(1+1)) + ((1+1)+(1+1)) = (1e16 + 2) + 4
        let values = [1e16, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        assert_eq!(numpy_sum(&values), 1e16 + 6.0);
    }

    #[test]
    fn leftovers_after_the_last_block_of_eight_are_added_one_by_one() {
        // 8 in pairs as above (1e16 + 6), then two leftover ones, each lost to rounding:
        // 1e16+6 + 1 is a tie between 1e16+6 and 1e16+8, which rounds to the even 1e16+8;
        // then 1e16+8 + 1 ties back to 1e16+8.
        let mut values = vec![1e16, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        values.extend([1.0, 1.0]);
        assert_eq!(numpy_sum(&values), 1e16 + 8.0);
    }

    #[test]
    fn partial_sums_collect_every_eighth_element() {
        // 16 values: partial i holds values[i] + values[i+8].
        let values: Vec<f64> = (0..16).map(f64::from).collect();
        let expected = (0..8).map(|i| f64::from(i) + f64::from(i + 8)).sum::<f64>();
        assert_eq!(numpy_sum(&values), expected);
    }

    #[test]
    fn sum_of_squares_squares_each_term_first() {
        assert_eq!(numpy_sum_of_squares(&[3.0, 4.0]), 25.0);
        let long: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.5).collect();
        let squares: Vec<f64> = long.iter().map(|v| v * v).collect();
        assert_eq!(numpy_sum_of_squares(&long), numpy_sum(&squares));
    }
}
