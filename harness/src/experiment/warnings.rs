//! Values in range that a run cannot use as meant: said once, as warnings, when the experiment
//! is loaded (the ranges themselves are each configuration's own `check()`).

use super::ResolvedCell;

/// Values in range that a run cannot use as meant, once per key: an evaluation frequency above
/// the budget (the curve has only its first and last points), a warm-up or burn-in as long as
/// the budget (the agent never trains).
pub fn of<'a>(cells: impl Iterator<Item = &'a ResolvedCell>) -> Vec<String> {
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
