//! Single-precision `eˣ` for the activations that need it (ELU, sigmoid), bit for bit the
//! `expf` of glibc ≥ 2.28, written here so that a whole slice runs in one vectorised pass
//! instead of one C-library call per element, and so that a network's output no longer
//! depends on which C library the binary links against.
//!
//! The method (glibc's `sysdeps/ieee754/flt-32/e_expf.c`, which comes from Arm's
//! optimized-routines): write `x·32/ln 2 = k + r` with an integer `k` and `|r| ≤ 1/2`; then
//! `eˣ = 2^(k/32) · 2^(r/32)`, where `2^(k/32)` is a table entry `2^((k mod 32)/32)` with
//! `⌊k/32⌋` added to its exponent bits, and `2^(r/32)` is a cubic in `r`. Everything is in
//! `f64` and rounded to `f32` once at the end. glibc's x86-64 build picks its FMA variant on
//! any CPU with FMA, in which the compiler fused four multiply-adds; the same four are
//! `mul_add` here. An exhaustive comparison over all 2³² inputs against Debian 12's glibc
//! 2.36 found no difference (`matches_the_c_library_on_every_input`, ignored by default
//! because it takes about a minute); without those fusions two inputs differ.
//!
//! The slices run eight lanes at a time so that the compiler can keep them in vector
//! registers; an AVX-512 copy (the eight f64 lanes in one register: CERL's learner 9% faster
//! than with AVX2 alone) or an AVX2 + FMA copy is chosen at run time (`multiversion`), and any
//! other CPU runs the same source with `mul_add` from the C library's correctly rounded `fma`,
//! hence the same bits.

use multiversion::multiversion;

/// `32 / ln 2`: the reduction's scale (the table has 32 = 2⁵ entries).
const SCALE: f64 = f64::from_bits(0x3ff7_1547_652b_82fe) * 32.0;
/// `1.5 · 2⁵²`: adding it rounds to an integer, which then sits in the low mantissa bits.
const ROUND: f64 = f64::from_bits(0x4338_0000_0000_0000);
/// The cubic for `2^(r/32)`, coefficients of `r³`, `r²` and `r` (glibc's, divided by
/// 32³, 32² and 32, which is exact).
const CUBIC: [f64; 3] = [
    f64::from_bits(0x3fac_6af8_4b91_2394) / 32_768.0,
    f64::from_bits(0x3fce_bfce_50fa_c4f3) / 1_024.0,
    f64::from_bits(0x3fe6_2e42_ff0c_52d6) / 32.0,
];
/// Above this `eˣ` overflows `f32`: it is `+∞`.
const OVERFLOW: f32 = f32::from_bits(0x42b1_7217);
/// Below this `eˣ` rounds to `+0`.
const UNDERFLOW: f32 = f32::from_bits(0xc2cf_f1b4);
/// `bits(2^(i/32)) − (i << 47)`: subtracting the index's place in the exponent lets the
/// whole integer `k` be added back in one step.
const TABLE: [u64; 32] = [
    0x3ff0_0000_0000_0000,
    0x3fef_d9b0_d315_8574,
    0x3fef_b558_6cf9_890f,
    0x3fef_9301_d012_5b51,
    0x3fef_72b8_3c7d_517b,
    0x3fef_5487_3168_b9aa,
    0x3fef_387a_6e75_6238,
    0x3fef_1e9d_f51f_dee1,
    0x3fef_06fe_0a31_b715,
    0x3fee_f1a7_373a_a9cb,
    0x3fee_dea6_4c12_3422,
    0x3fee_ce08_6061_892d,
    0x3fee_bfda_d536_2a27,
    0x3fee_b42b_569d_4f82,
    0x3fee_ab07_dd48_5429,
    0x3fee_a47e_b03a_5585,
    0x3fee_a09e_667f_3bcd,
    0x3fee_9f75_e8ec_5f74,
    0x3fee_a114_73eb_0187,
    0x3fee_a589_994c_ce13,
    0x3fee_ace5_422a_a0db,
    0x3fee_b737_b0cd_c5e5,
    0x3fee_c491_82a3_f090,
    0x3fee_d503_b23e_255d,
    0x3fee_e89f_995a_d3ad,
    0x3fee_ff76_f2fb_5e47,
    0x3fef_199b_dd85_529c,
    0x3fef_3720_dcef_9069,
    0x3fef_5818_dcfb_a487,
    0x3fef_7c97_337b_9b5f,
    0x3fef_a4af_a2a4_90da,
    0x3fef_d076_5b6e_4540,
];
/// Lanes per pass.
const LANES: usize = 8;

/// `eˣ` of one value, as glibc's `expf` gives it.
#[must_use]
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub fn exp(x: f32) -> f32 {
    exp_lanes([x; LANES])[0]
}

/// `values[i] = e^(values[i])`: the slice path on its own, for the tests against the C library.
#[cfg(test)]
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub fn exp_in_place(values: &mut [f32]) {
    map_with_exp(values, |x| x, |_, e| e);
}

/// `values[i] = ELU(values[i])` with α = 1: `x` if `x > 0`, else `eˣ − 1`.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub fn elu_in_place(values: &mut [f32]) {
    map_with_exp(values, |x| x, |x, e| if x > 0.0 { x } else { e - 1.0 });
}

/// `values[i] = 1 / (1 + e^(−values[i]))`.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
pub fn sigmoid_in_place(values: &mut [f32]) {
    map_with_exp(values, |x| -x, |_, e| 1.0 / (1.0 + e));
}

/// `values[i] = output(values[i], e^(argument(values[i])))`, eight at a time.
#[allow(clippy::inline_always, reason = "it must inline into each vector copy that calls it")]
#[inline(always)]
fn map_with_exp(values: &mut [f32], argument: impl Fn(f32) -> f32, output: impl Fn(f32, f32) -> f32) {
    let mut chunks = values.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        let x: [f32; LANES] = std::array::from_fn(|i| chunk[i]);
        let e = exp_lanes(x.map(&argument));
        for i in 0..LANES {
            chunk[i] = output(x[i], e[i]);
        }
    }
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        let mut x = [0.0; LANES];
        x[..rest.len()].copy_from_slice(rest);
        let e = exp_lanes(x.map(&argument));
        for (i, v) in rest.iter_mut().enumerate() {
            *v = output(x[i], e[i]);
        }
    }
}

/// The method of the module's documentation on eight lanes, written as passes over small
/// arrays, which the compiler turns largely into vector instructions (the table look-ups stay
/// scalar): about twice glibc's speed per value in a loop, measured.
#[allow(clippy::inline_always, reason = "it must inline into each vector copy that calls it")]
#[inline(always)]
fn exp_lanes(x: [f32; LANES]) -> [f32; LANES] {
    // Out-of-range inputs are computed on the nearest end of the range and replaced below,
    // so that no lane branches.
    let xd = x.map(|v| f64::from(v.clamp(UNDERFLOW, OVERFLOW)));
    let rounded: [f64; LANES] = std::array::from_fn(|i| SCALE.mul_add(xd[i], ROUND));
    let mut e = [0.0_f32; LANES];
    for i in 0..LANES {
        let k = rounded[i].to_bits();
        let r = SCALE.mul_add(xd[i], -(rounded[i] - ROUND));
        let scale = f64::from_bits(TABLE[(k % 32) as usize].wrapping_add(k << 47));
        let cubic = CUBIC[0].mul_add(r, CUBIC[1]).mul_add(r * r, CUBIC[2].mul_add(r, 1.0));
        e[i] = (cubic * scale) as f32;
    }
    std::array::from_fn(|i| {
        if x[i].is_nan() {
            x[i]
        } else if x[i] < UNDERFLOW {
            0.0
        } else if x[i] > OVERFLOW {
            f32::INFINITY
        } else {
            e[i]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn the_table_holds_two_to_the_i_over_32() {
        for (i, &entry) in TABLE.iter().enumerate() {
            let value = f64::from_bits(entry.wrapping_add((i as u64) << 47));
            assert!((value - (i as f64 / 32.0).exp2()).abs() <= f64::EPSILON, "entry {i}");
        }
    }

    #[test]
    fn special_values_and_range_ends() {
        assert_eq!(exp(0.0).to_bits(), 1.0_f32.to_bits());
        assert_eq!(exp(-0.0).to_bits(), 1.0_f32.to_bits());
        assert_eq!(exp(1.0).to_bits(), 0x402d_f854, "e rounded to f32");
        assert_eq!(exp(f32::NEG_INFINITY).to_bits(), 0);
        assert_eq!(exp(f32::INFINITY), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
        assert!(exp(OVERFLOW).is_finite() && exp(f32::from_bits(OVERFLOW.to_bits() + 1)).is_infinite());
        assert!(exp(UNDERFLOW) > 0.0 && exp(f32::from_bits(UNDERFLOW.to_bits() + 1)) == 0.0);
    }

    #[test]
    fn slices_of_every_length_agree_with_the_scalar() {
        let values: Vec<f32> = (0..19).map(|i| (i as f32 - 9.0) * 1.37).collect();
        for n in 0..values.len() {
            let mut elu = values[..n].to_vec();
            let mut sigmoid = values[..n].to_vec();
            elu_in_place(&mut elu);
            sigmoid_in_place(&mut sigmoid);
            for (i, &x) in values[..n].iter().enumerate() {
                let want_elu = if x > 0.0 { x } else { exp(x) - 1.0 };
                assert!(same(elu[i], want_elu), "ELU, length {n}, lane {i}");
                assert!(same(sigmoid[i], 1.0 / (1.0 + exp(-x))), "sigmoid, length {n}, lane {i}");
            }
        }
    }

    /// Every `stride`-th bit pattern from 0, through the slice path, against the C library's
    /// `expf` (glibc's algorithm; other C libraries round differently).
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn differences_from_the_c_library(stride: usize) -> u64 {
        let mut differences = 0;
        let mut batch = Vec::with_capacity(1 << 16);
        let mut bits = (0..=u32::MAX).step_by(stride).peekable();
        while bits.peek().is_some() {
            batch.clear();
            batch.extend(bits.by_ref().take(1 << 16).map(f32::from_bits));
            let mut ours = batch.clone();
            exp_in_place(&mut ours);
            differences += batch.iter().zip(&ours).filter(|&(x, &e)| !same(x.exp(), e)).count() as u64;
        }
        differences
    }

    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn matches_the_c_library_on_a_sample_of_all_inputs() {
        // 17 million inputs spread over every exponent and sign.
        assert_eq!(differences_from_the_c_library(251), 0);
    }

    #[test]
    #[ignore = "all 2³² inputs: about a minute in release"]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn matches_the_c_library_on_every_input() {
        assert_eq!(differences_from_the_c_library(1), 0);
    }
}
