//! Values in range that a run cannot use as meant: said once, as warnings, when the experiment
//! is loaded (the ranges themselves are each configuration's own `check()`).

use algorithms::agents::td3::{DelayCounter, Td3Schedule};

use super::ResolvedCell;

/// Values in range that a run cannot use as meant, once per key: an evaluation frequency above
/// the budget (the curve has only its first and last points), a warm-up or burn-in as long as
/// the budget (the agent never trains), a TD3 that counts its delay per call while it trains
/// one iteration per call (the actor then updates every iteration).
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
        let td3s: Vec<&algorithms::agents::Td3Config> = match &cell.config {
            MethodConfig::Td3(td3) | MethodConfig::C2hrl { td3, .. } => vec![td3],
            MethodConfig::Cerl { learners, .. } => learners.iter().collect(),
            MethodConfig::Sac(_) | MethodConfig::Ea(_) => Vec::new(),
        };
        for td3 in td3s {
            if td3.schedule == Td3Schedule::EveryStep && td3.delay_counter == DelayCounter::PerCall {
                warn(
                    "`td3.schedule = \"every_step\"` with `td3.delay_counter = \"per_call\"`: each call is one \
                     iteration, so the actor updates at every one and `td3.policy_delay` has no effect"
                        .to_owned(),
                );
            }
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
