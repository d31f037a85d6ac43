//! Allowed ranges of every numeric hyper-parameter, checked on each resolved cell when the
//! experiment is loaded, so that a value the maths cannot take (τ = 5, a learning rate of
//! 1e300, a layer of 0 units, a batch larger than its memory) is an error naming its key,
//! its value and the range, never a diverging or panicking run.
//!
//! The rules are keyed by field name, so one table covers a field wherever it appears (TD3's
//! `tau` standalone and in C2HRL's pool alike); `c2hrl.selection.alpha` (an EMA weight) and
//! `sac.alpha` (an entropy temperature) are told apart by their section.

use serde_json::Value;

use super::ResolvedCell;

/// What a number must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    /// A learning rate: finite, in (0, 1].
    LearningRate,
    /// (0, 1]: τ, Polyak factors.
    OpenUnit,
    /// [0, 1]: discounts, probabilities, fractions, EMA weights.
    Unit,
    /// Finite and ≥ 0: noise scales, temperatures, UCB constants, mutation strengths.
    NonNegative,
    /// Any finite number.
    Finite,
    /// A whole number in [low, high] (sizes, counts, step budgets).
    Count(u64, u64),
}

/// Largest replay memory (transitions): 100× the paper's 1M, far above any spec value, and
/// low enough that an allocation of that many transitions is an honest request.
const MAX_MEMORY: u64 = 100_000_000;
/// Largest step budget (and anything counted in steps).
const MAX_STEPS: u64 = 10_000_000_000;

/// The rule of every field that has one, by name.
const RULES: &[(&[&str], Rule)] = &[
    (&["actor_lr", "critic_lr", "lr"], Rule::LearningRate),
    (&["tau"], Rule::OpenUnit),
    (
        &[
            "gamma",
            "gammas",
            "value_alpha",
            "crossover_prob",
            "mutation_prob",
            "super_mut_prob",
            "reset_prob",
            "mut_frac",
            "elite_fraction",
            "sample_prob_td3",
            "sample_prob_sac",
        ],
        Rule::Unit,
    ),
    (
        &[
            "alpha",
            "c",
            "ucb_c",
            "mu",
            "expl_noise",
            "policy_noise",
            "noise_clip",
            "mut_strength",
            "super_mut_strength",
            "grad_per_step",
            "weight_limit",
        ],
        Rule::NonNegative,
    ),
    (&["ea_margin", "log_std_min", "log_std_max"], Rule::Finite),
    (&["hidden"], Rule::Count(1, 65_536)),
    (&["buffer", "capacity", "shared_capacity", "batch_size"], Rule::Count(1, MAX_MEMORY)),
    (&["pop_size"], Rule::Count(2, 10_000)),
    (
        &[
            "num_evals",
            "tournament_size",
            "rollout_slots",
            "policy_delay",
            "update_every",
            "episodes",
            "fitness_eval_episodes",
            "fair_generations",
            "migration_period",
        ],
        Rule::Count(1, 10_000),
    ),
    (&["total_steps", "iteration_steps", "freq_steps"], Rule::Count(1, MAX_STEPS)),
    (
        &[
            "start_steps",
            "update_after",
            "burn_in",
            "min_size",
            "min_elites",
            "generation_counter_start",
            "growth_horizon_steps",
        ],
        Rule::Count(0, MAX_STEPS),
    ),
];

/// The rule of a field, by its section (`sac`, `selection`, …) and name: C2HRL's
/// `selection.alpha` is an EMA weight in [0, 1], where SAC's `alpha` is a temperature.
fn rule(section: &str, name: &str) -> Option<Rule> {
    if (section, name) == ("selection", "alpha") {
        return Some(Rule::Unit);
    }
    RULES.iter().find(|(names, _)| names.contains(&name)).map(|&(_, rule)| rule)
}

impl Rule {
    /// `Err(the allowed range)` if `value` breaks the rule.
    fn check(self, value: &Value) -> Result<(), String> {
        let Some(x) = value.as_f64() else {
            // NaN and ±inf serialise as null.
            return Err("a finite number".into());
        };
        let whole = value.as_u64();
        let (ok, allowed) = match self {
            Self::LearningRate => (x > 0.0 && x <= 1.0, "(0, 1] (a finite learning rate)".to_owned()),
            Self::OpenUnit => (x > 0.0 && x <= 1.0, "(0, 1]".to_owned()),
            Self::Unit => ((0.0..=1.0).contains(&x), "[0, 1]".to_owned()),
            Self::NonNegative => (x >= 0.0 && x.is_finite(), "[0, ∞) (finite)".to_owned()),
            Self::Finite => (x.is_finite(), "a finite number".to_owned()),
            Self::Count(low, high) => (
                whole.is_some_and(|n| (low..=high).contains(&n)),
                format!("a whole number in [{low}, {high}]"),
            ),
        };
        if ok { Ok(()) } else { Err(allowed) }
    }
}

/// The key an experiment file uses for the field at `path` of a resolved cell's JSON, and
/// the section whose rules apply.
fn user_key(path: &[String]) -> (String, String) {
    let tail = |from: usize, prefix: &str| {
        let rest = &path[from..];
        let section = if rest.len() > 1 { rest[rest.len() - 2].clone() } else { prefix.to_owned() };
        (
            std::iter::once(prefix.to_owned()).chain(rest.iter().cloned()).collect::<Vec<_>>().join("."),
            section,
        )
    };
    match path.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["config", "cerl", "learners", k, ..] => {
            let (key, section) = tail(4, "cerl");
            (format!("{key} (of CERL's learner {k}, set by the code)"), section)
        }
        ["config", "cerl", "population", ..] => tail(3, "cerl.population"),
        ["config", "c2hrl", "c2hrl", ..] => tail(3, "c2hrl"),
        ["config", "c2hrl" | "cerl", agent, ..] => tail(3, agent),
        ["config", method, ..] => tail(2, method),
        _ => (path.join("."), String::new()),
    }
}

/// Every field of `cell` with a rule in range, and batches no larger than their memory;
/// else `(key, message)` for the first that is not.
pub fn check(cell: &ResolvedCell) -> Result<(), (String, String)> {
    fn walk(path: &mut Vec<String>, value: &Value) -> Result<(), (String, String)> {
        match value {
            Value::Object(fields) => {
                if let (Some(batch), Some(buffer)) = (fields.get("batch_size"), fields.get("buffer")) {
                    if let (Some(b), Some(m)) = (batch.as_u64(), buffer.as_u64()) {
                        if b > m {
                            path.push("batch_size".into());
                            let (key, _) = user_key(path);
                            return Err((
                                key,
                                format!("is {b}, larger than its replay memory (buffer = {m})"),
                            ));
                        }
                    }
                }
                if let (Some(lo), Some(hi)) = (fields.get("log_std_min"), fields.get("log_std_max")) {
                    if lo.as_f64().zip(hi.as_f64()).is_some_and(|(lo, hi)| lo >= hi) {
                        path.push("log_std_min".into());
                        let (key, _) = user_key(path);
                        return Err((key, format!("is {lo}, not below log_std_max = {hi}")));
                    }
                }
                for (name, field) in fields {
                    path.push(name.clone());
                    let (key, section) = user_key(path);
                    if let Some(rule) = rule(&section, name) {
                        let values: Vec<&Value> = match field {
                            Value::Array(items) if items.is_empty() => {
                                return Err((key, "is empty; it needs at least one value".into()));
                            }
                            Value::Array(items) => items.iter().collect(),
                            other => vec![other],
                        };
                        for v in values {
                            rule.check(v)
                                .map_err(|allowed| (key.clone(), format!("is {v}; allowed: {allowed}")))?;
                        }
                    } else {
                        walk(path, field)?;
                    }
                    path.pop();
                }
                Ok(())
            }
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    path.push(i.to_string());
                    walk(path, item)?;
                    path.pop();
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    walk(&mut Vec::new(), &cell.to_json())
}

/// Values in range that a run cannot use as meant, once per key: an evaluation frequency above
/// the budget (the curve has only its first and last points), a warm-up or burn-in as long as
/// the budget (the agent never trains).
pub fn warnings<'a>(cells: impl Iterator<Item = &'a ResolvedCell>) -> Vec<String> {
    use super::MethodConfig;
    let mut warnings: Vec<String> = Vec::new();
    let mut warn = |text: String| {
        if !warnings.contains(&text) {
            warnings.push(text);
        }
    };
    for cell in cells {
        let budget = cell.total_steps;
        if cell.eval.freq_steps > budget {
            warn(format!(
                "`eval.freq_steps` is {} and the budget {budget}: each curve has only its first and last evaluation",
                cell.eval.freq_steps
            ));
        }
        let mut warm_up = |key: &str, steps: usize| {
            if steps >= budget {
                warn(format!(
                    "`{key}` is {steps}, as long as the budget ({budget} steps): the agent never trains"
                ));
            }
        };
        match &cell.config {
            MethodConfig::Td3(td3) => warm_up("td3.start_steps", td3.start_steps),
            MethodConfig::Sac(sac) => warm_up("sac.update_after", sac.update_after.max(sac.start_steps)),
            MethodConfig::Cerl { cerl, .. } => warm_up("cerl.burn_in", cerl.burn_in),
            MethodConfig::C2hrl { .. } | MethodConfig::Ea(_) => {}
        }
    }
    warnings
}
