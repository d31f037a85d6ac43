//! The allowed ranges of the configurations' numbers. Each configuration type checks its own
//! fields (`check()`, beside its definition), so that a value the maths cannot take (τ = 5, a
//! learning rate of 1e300, a layer of 0 units, a batch larger than its memory) is an error
//! naming its key, its value and the range, never a diverging or panicking run.

use std::fmt::Display;

/// Largest replay memory (transitions): 100× the paper's 1M, far above any published value,
/// and low enough that an allocation of that many transitions is an honest request.
pub const MAX_MEMORY: usize = 100_000_000;
/// Largest step budget (and anything counted in steps).
pub const MAX_STEPS: usize = 10_000_000_000;
/// Largest count of things that are neither steps nor transitions (episodes, generations,
/// population members, delays).
pub const MAX_COUNT: usize = 10_000;
/// Widest hidden layer.
pub const MAX_WIDTH: usize = 65_536;

/// A configuration value out of its range: its key (relative to the configuration that checked
/// it until [`Self::within`] prefixes the sections around it) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{key}` {problem}")]
pub struct ParamError {
    pub key: String,
    /// "is 5; allowed: (0, 1]" and the like.
    pub problem: String,
}

impl ParamError {
    fn new(key: &str, value: impl Display, allowed: &str) -> Self {
        Self { key: key.to_owned(), problem: format!("is {value}; allowed: {allowed}") }
    }

    /// The same error one section further out: `tau` within `td3` is `td3.tau`.
    #[must_use]
    pub fn within(mut self, section: &str) -> Self {
        self.key = format!("{section}.{}", self.key);
        self
    }
}

/// The result of a check.
pub type Checked = Result<(), ParamError>;

/// A learning rate: finite, in (0, 1].
///
/// # Errors
/// If `x` is outside (0, 1].
pub fn learning_rate(key: &str, x: f64) -> Checked {
    in_range(key, x, x > 0.0 && x <= 1.0, "(0, 1] (a finite learning rate)")
}

/// (0, 1]: τ, Polyak factors.
///
/// # Errors
/// If `x` is outside (0, 1].
pub fn open_unit(key: &str, x: f64) -> Checked {
    in_range(key, x, x > 0.0 && x <= 1.0, "(0, 1]")
}

/// [0, 1]: discounts, probabilities, fractions, EMA weights.
///
/// # Errors
/// If `x` is outside [0, 1].
pub fn unit(key: &str, x: f64) -> Checked {
    in_range(key, x, (0.0..=1.0).contains(&x), "[0, 1]")
}

/// Finite and ≥ 0: noise scales, temperatures, UCB constants, mutation strengths.
///
/// # Errors
/// If `x` is negative or not finite.
pub fn non_negative(key: &str, x: f64) -> Checked {
    in_range(key, x, x >= 0.0 && x.is_finite(), "[0, ∞) (finite)")
}

/// Any finite number.
///
/// # Errors
/// If `x` is NaN or infinite.
pub fn finite(key: &str, x: f64) -> Checked {
    in_range(key, x, x.is_finite(), "a finite number")
}

/// A whole number in [low, high]: sizes, counts, step budgets.
///
/// # Errors
/// If `n` is outside [low, high].
pub fn count(key: &str, n: usize, low: usize, high: usize) -> Checked {
    if (low..=high).contains(&n) {
        Ok(())
    } else {
        Err(ParamError::new(key, n, &format!("a whole number in [{low}, {high}]")))
    }
}

/// A non-empty list of hidden-layer widths, each in [1, [`MAX_WIDTH`]].
///
/// # Errors
/// If the list is empty or a width is out of range.
pub fn widths(key: &str, hidden: &[usize]) -> Checked {
    if hidden.is_empty() {
        return Err(ParamError {
            key: key.to_owned(),
            problem: "is empty; it needs at least one value".into(),
        });
    }
    hidden.iter().try_for_each(|&w| count(key, w, 1, MAX_WIDTH))
}

/// A minibatch no larger than the memory it is drawn from.
///
/// # Errors
/// If `batch_size > buffer`.
pub fn batch_fits(batch_size: usize, buffer: usize) -> Checked {
    if batch_size <= buffer {
        Ok(())
    } else {
        Err(ParamError {
            key: "batch_size".into(),
            problem: format!("is {batch_size}, larger than its replay memory (buffer = {buffer})"),
        })
    }
}

fn in_range(key: &str, x: f64, ok: bool, allowed: &str) -> Checked {
    // NaN fails every comparison, so `ok` is false for it. `{:?}`: the shortest form that reads
    // back (1e300, not its 301 digits; NaN, inf).
    if ok { Ok(()) } else { Err(ParamError::new(key, format!("{x:?}"), allowed)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_names_its_key_value_and_range() {
        assert_eq!(open_unit("tau", 5.0).unwrap_err().to_string(), "`tau` is 5.0; allowed: (0, 1]");
        assert!(learning_rate("lr", 1e300).unwrap_err().problem.starts_with("is 1e300;"));
        assert_eq!(open_unit("tau", 0.0).unwrap_err().within("td3").key, "td3.tau");
        assert!(open_unit("tau", 1.0).is_ok() && unit("gamma", 0.0).is_ok());
        assert!(learning_rate("lr", 1e300).unwrap_err().problem.contains("(0, 1]"));
        assert!(non_negative("c", f64::INFINITY).is_err() && non_negative("c", 0.0).is_ok());
        assert!(finite("ea_margin", f64::NAN).unwrap_err().problem.contains("NaN"));
        assert!(count("pop_size", 1, 2, MAX_COUNT).unwrap_err().problem.contains("[2, 10000]"));
        assert!(widths("hidden", &[]).unwrap_err().problem.contains("at least one"));
        assert!(widths("hidden", &[128, 0]).is_err() && widths("hidden", &[1, 65_536]).is_ok());
        assert!(
            batch_fits(2_000_000, 1_000_000).unwrap_err().problem.contains("larger than its replay memory")
        );
    }
}
