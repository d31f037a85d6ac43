//! The bandit arithmetic both resource managers share (ALGORITHM.md §6.4, §7.10): values
//! normalised as CERL does, `x̂_i = (x_i − min x) / (Σ_j (x_j − min x) + 0.1)` (D-10), UCB
//! scores `U_i = x̂_i + c·√(ln N / n_i)` with visit counts n_i and N = Σ n_i, the greedy
//! argmax, and CERL's roulette over UCB scores (§6.4). C2HRL's own scores are in
//! `methods::c2hrl::ucb`.

use serde::{Deserialize, Serialize};

/// How values are normalised before the exploration bonus is added (`c2hrl.selection.normalize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Normalize {
    /// CERL's: shift by the minimum, divide by (sum + 0.1).
    Cerl,
    /// `(x − min) / (max − min + 1e-8)`.
    MinMax,
    /// Raw values.
    None,
}

/// Normalises `values` as `how` says.
#[must_use]
pub fn normalize(values: &[f64], how: Normalize) -> Vec<f64> {
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    match how {
        Normalize::None => values.to_vec(),
        Normalize::Cerl => {
            let shifted: Vec<f64> = values.iter().map(|v| v - min).collect();
            let denominator = shifted.iter().sum::<f64>() + 0.1;
            shifted.iter().map(|v| v / denominator).collect()
        }
        Normalize::MinMax => {
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            values.iter().map(|v| (v - min) / (max - min + 1e-8)).collect()
        }
    }
}

/// UCB scores `U_i = x̂_i + c·√(ln N / n_i)`; an agent never visited scores +∞.
///
/// # Panics
/// If `values` and `visits` differ in length.
#[must_use]
pub fn ucb_scores(values: &[f64], visits: &[usize], c: f64, how: Normalize) -> Vec<f64> {
    assert_eq!(values.len(), visits.len(), "ucb: one visit count per value");
    let total = visits.iter().sum::<usize>() as f64;
    normalize(values, how)
        .iter()
        .zip(visits)
        .map(|(&x, &n)| if n == 0 { f64::INFINITY } else { x + c * (total.ln() / n as f64).sqrt() })
        .collect()
}

/// The index of the largest value; ties go to the lowest index.
///
/// # Panics
/// If `values` is empty.
#[must_use]
pub fn argmax_lowest(values: &[f64]) -> usize {
    assert!(!values.is_empty(), "argmax of nothing");
    values.iter().enumerate().fold(0, |best, (i, &v)| if v > values[best] { i } else { best })
}

/// CERL's roulette weights over UCB scores: `w_k = U_k − min U + |min U|`, `P = w/Σw`
/// (uniform when Σw = 0), §6.4.
#[must_use]
pub fn roulette_probabilities(scores: &[f64]) -> Vec<f64> {
    let min = scores.iter().copied().fold(f64::INFINITY, f64::min);
    let weights: Vec<f64> = scores.iter().map(|u| u - min + min.abs()).collect();
    let total: f64 = weights.iter().sum();
    if total > 0.0 {
        weights.iter().map(|w| w / total).collect()
    } else {
        vec![1.0 / scores.len() as f64; scores.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Appendix A: normalised values are ≥ 0 and sum to < 1; roulette probabilities sum to 1.
    #[test]
    fn cerl_scores_and_roulette_are_well_formed() {
        let x = normalize(&[3.0, -1.0, 7.5, 0.0], Normalize::Cerl);
        assert!(x.iter().all(|&v| v >= 0.0) && x.iter().sum::<f64>() < 1.0);
        let scores = ucb_scores(&[3.0, -1.0, 7.5, 0.0], &[2, 2, 3, 5], 0.9, Normalize::Cerl);
        let p = roulette_probabilities(&scores);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12 && p.iter().all(|&v| v >= 0.0));
        assert_eq!(roulette_probabilities(&[0.0, 0.0]), vec![0.5, 0.5]);
    }
}
