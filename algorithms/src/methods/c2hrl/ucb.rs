//! C2HRL's resource manager (ALGORITHM.md §7.9–7.10, the paper's Eq. 6–9): pure functions.
//!
//! * Growth capacity (C2HRL, Eq. 7–9): `g_i = μ·(f − F_i)`, `ĝ_i = (t_i/T_m)·g_i`, and the
//!   growth score `p_i ← α·ĝ_i + (1 − α)·p_i`, by default only when `ĝ_i > p_i` (D-8).
//! * Classic value (C2HRL-GC, Eq. 6): `v_i ← α·f + (1 − α)·v_i`, the first value being f (D-37).
//! * SELECT: the ranked values' UCB scores ([`crate::select::ucb_scores`], normalised as CERL
//!   does, D-10, with visit counts in episodes, D-13); greedy choice, ties to the lowest
//!   index (D-15).

use serde::{Deserialize, Serialize};

use crate::select::{Normalize, argmax_lowest, ucb_scores};

/// Which value the C2HRL selection ranks (`c2hrl.selection.value`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UcbValue {
    /// The growth score p (C2HRL).
    Growth,
    /// The EMA of fitness v (C2HRL-GC).
    Classic,
}

/// When the growth score is updated (`c2hrl.selection.growth_update`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GrowthUpdate {
    /// Alg. 1 line 30: only when ĝ exceeds the stored score.
    IfGreater,
    /// Eq. (9): every time.
    Always,
}

/// What one UCB visit y_i counts (`c2hrl.selection.visit_unit`, D-13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VisitUnit {
    /// Every complete episode the agent ran (fitness episodes for the EA).
    Episodes,
    /// Every iteration the agent ran.
    Iterations,
}

/// How SELECT breaks a tie of UCB scores (`c2hrl.selection.tie_break`, D-15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TieBreak {
    /// The lowest pool index.
    LowestIndex,
    /// Uniformly among the tied agents, from the run's own stream.
    Random,
}

/// What F_i holds after an iteration (`c2hrl.selection.fitness_memory`, D-7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitnessMemory {
    /// The fitness of the agent's latest iteration.
    Latest,
    /// The best fitness the agent has had.
    RunningMax,
}

/// The selection parameters (`[c2hrl.selection]`: `c2hrl.selection.mu`,
/// `c2hrl.selection.growth_update`, …).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionParams {
    /// EMA weight α of Eq. (6) and (9). 0.2 (CERL's, D-12).
    pub alpha: f64,
    /// Exploration coefficient c. 0.9 (CERL's, D-12).
    pub c: f64,
    /// Growth normalisation μ. 0.01 (D-11).
    pub mu: f64,
    pub value: UcbValue,
    pub normalize: Normalize,
    pub growth_update: GrowthUpdate,
    pub visit_unit: VisitUnit,
    pub tie_break: TieBreak,
    pub fitness_memory: FitnessMemory,
}

impl Default for SelectionParams {
    fn default() -> Self {
        Self {
            alpha: 0.2,
            c: 0.9,
            mu: 0.01,
            value: UcbValue::Growth,
            normalize: Normalize::Cerl,
            growth_update: GrowthUpdate::IfGreater,
            visit_unit: VisitUnit::Episodes,
            tie_break: TieBreak::LowestIndex,
            fitness_memory: FitnessMemory::Latest,
        }
    }
}

/// What the resource manager knows about one agent (§7.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgentStatus {
    /// t_i: environment steps this agent has consumed.
    pub env_steps: usize,
    /// y_i: episodes it has completed (the UCB visit count, D-13).
    pub visits: usize,
    /// F_i: its latest fitness (D-7), or its best under `fitness_memory = running_max`; NaN
    /// while undefined (`init_fitness = undefined`, D-6: the first growth is then 0).
    pub fitness: f64,
    /// p_i: growth score.
    pub growth: f64,
    /// v_i: classic value, undefined until the first fitness.
    pub classic: Option<f64>,
}

impl AgentStatus {
    /// An agent with initial fitness `fitness` (the untrained evaluation, D-6).
    #[must_use]
    pub fn new(fitness: f64) -> Self {
        Self { env_steps: 0, visits: 0, fitness, growth: 0.0, classic: None }
    }
}

/// The growth terms of one UPDATE_STATUS, for the log (§7.13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GrowthTerms {
    /// g_i = μ·(f − F_i).
    pub growth: f64,
    /// ĝ_i = (t_i/T_m)·g_i.
    pub scaled_growth: f64,
}

/// UPDATE_STATUS(i, f) of §7.9 after an iteration, with `t_i` already counting it.
#[must_use]
pub fn update_status(
    status: &mut AgentStatus,
    fitness: f64,
    total_steps: usize,
    params: &SelectionParams,
) -> GrowthTerms {
    let growth = if status.fitness.is_nan() { 0.0 } else { params.mu * (fitness - status.fitness) };
    let scaled_growth = status.env_steps as f64 / total_steps as f64 * growth;
    if params.growth_update == GrowthUpdate::Always || scaled_growth > status.growth {
        status.growth = params.alpha * scaled_growth + (1.0 - params.alpha) * status.growth;
    }
    status.classic =
        Some(status.classic.map_or(fitness, |v| params.alpha * fitness + (1.0 - params.alpha) * v));
    status.fitness = match params.fitness_memory {
        FitnessMemory::RunningMax if !status.fitness.is_nan() => status.fitness.max(fitness),
        _ => fitness,
    };
    GrowthTerms { growth, scaled_growth }
}

/// The value each agent is ranked by: p (growth) or v (classic; an undefined v counts as 0).
#[must_use]
pub fn ranked_values(statuses: &[AgentStatus], value: UcbValue) -> Vec<f64> {
    statuses
        .iter()
        .map(|s| match value {
            UcbValue::Growth => s.growth,
            UcbValue::Classic => s.classic.unwrap_or(0.0),
        })
        .collect()
}

/// SELECT() of §7.10: the scores and the chosen agent (greedy; ties to the lowest index, or
/// uniformly among the tied agents with `tie_break = random`, drawn from `rng`, which is
/// used only on a tie).
///
/// # Panics
/// If `statuses` is empty.
#[must_use]
pub fn select(
    statuses: &[AgentStatus],
    params: &SelectionParams,
    rng: &mut impl rand::Rng,
) -> (Vec<f64>, usize) {
    let values = ranked_values(statuses, params.value);
    let visits: Vec<usize> = statuses.iter().map(|s| s.visits).collect();
    let scores = ucb_scores(&values, &visits, params.c, params.normalize);
    let lowest = argmax_lowest(&scores);
    let tied: Vec<usize> = (0..scores.len()).filter(|&i| scores[i] == scores[lowest]).collect();
    let chosen = match params.tie_break {
        TieBreak::Random if tied.len() > 1 => tied[rng.random_range(0..tied.len())],
        _ => lowest,
    };
    (scores, chosen)
}

impl SelectionParams {
    /// Every number in its range (keys relative to `c2hrl.selection`): α is an EMA weight
    /// here, not SAC's temperature.
    ///
    /// # Errors
    /// The first field out of range, with its key, value and allowed range.
    pub fn check(&self) -> crate::check::Checked {
        crate::check::unit("alpha", self.alpha)?;
        crate::check::non_negative("c", self.c)?;
        crate::check::non_negative("mu", self.mu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::select::normalize;

    fn round3(x: f64) -> f64 {
        (x * 1000.0).round() / 1000.0
    }

    /// ALGORITHM.md §7.14, by hand: F⁰ = (−50, −40, 10), F¹ = (1500, 2500, 300),
    /// t = 10,000 each, 10 episodes each ⇒ U = (0.673, 0.789, 0.525), SAC chosen.
    #[test]
    fn the_worked_example_of_section_7_14_reproduces() {
        let params = SelectionParams::default();
        let mut statuses: Vec<AgentStatus> = [-50.0, -40.0, 10.0].map(AgentStatus::new).to_vec();
        for (status, f) in statuses.iter_mut().zip([1500.0, 2500.0, 300.0]) {
            status.env_steps = 10_000;
            status.visits = 10;
            let terms = update_status(status, f, 1_000_000, &params);
            assert!(terms.scaled_growth > 0.0);
        }
        let growth: Vec<f64> = statuses.iter().map(|s| (s.growth * 1e4).round() / 1e4).collect();
        assert_eq!(growth, vec![0.0310, 0.0508, 0.0058]);
        let (scores, chosen) = select(&statuses, &params, &mut crate::seeding::stream(0, "test/tie-break"));
        assert_eq!(scores.iter().map(|&u| round3(u)).collect::<Vec<_>>(), vec![0.673, 0.789, 0.525]);
        assert_eq!(chosen, 1);
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        let statuses = [AgentStatus { visits: 5, ..AgentStatus::new(0.0) }; 3];
        let (scores, chosen) =
            select(&statuses, &SelectionParams::default(), &mut crate::seeding::stream(0, "test/tie-break"));
        assert_eq!(scores[0], scores[2]);
        assert_eq!(chosen, 0);
        assert_eq!(argmax_lowest(&[1.0, 3.0, 3.0]), 1);
    }

    /// D-15's alternative: a tie is broken uniformly at random, and only a tie: over 3,000
    /// draws each of three tied agents is chosen about a third of the time.
    #[test]
    fn a_random_tie_break_picks_uniformly_among_the_tied_agents_only() {
        let params = SelectionParams { tie_break: TieBreak::Random, ..SelectionParams::default() };
        let statuses = [AgentStatus { visits: 5, ..AgentStatus::new(0.0) }; 3];
        let mut rng = crate::seeding::stream(7, "test/tie-break");
        let mut counts = [0_usize; 3];
        for _ in 0..3_000 {
            counts[select(&statuses, &params, &mut rng).1] += 1;
        }
        assert!(counts.iter().all(|&n| (850..1_150).contains(&n)), "{counts:?}");
        let mut ahead = statuses;
        ahead[2].growth = 1.0;
        assert!((0..100).all(|_| select(&ahead, &params, &mut rng).1 == 2), "no tie, no draw");
    }

    /// D-7's alternative: F_i keeps the best fitness, so a drop is measured from the best.
    #[test]
    fn a_running_max_fitness_memory_measures_growth_from_the_best() {
        let params =
            SelectionParams { fitness_memory: FitnessMemory::RunningMax, ..SelectionParams::default() };
        let mut status = AgentStatus { env_steps: 1_000_000, ..AgentStatus::new(100.0) };
        let _ = update_status(&mut status, 300.0, 1_000_000, &params);
        let _ = update_status(&mut status, 200.0, 1_000_000, &params);
        assert_eq!(status.fitness, 300.0, "the best so far");
        let terms = update_status(&mut status, 250.0, 1_000_000, &params);
        assert!((terms.growth - 0.01 * (250.0 - 300.0)).abs() < 1e-12);
        let mut latest = AgentStatus { env_steps: 1_000_000, ..AgentStatus::new(100.0) };
        for f in [300.0, 200.0] {
            let _ = update_status(&mut latest, f, 1_000_000, &SelectionParams::default());
        }
        assert_eq!(latest.fitness, 200.0, "the default keeps the latest");
    }

    /// D-6's `undefined`: the first growth of an agent without an initial fitness is 0.
    #[test]
    fn an_undefined_initial_fitness_makes_the_first_growth_zero() {
        let mut status = AgentStatus { env_steps: 10_000, ..AgentStatus::new(f64::NAN) };
        let terms = update_status(&mut status, 500.0, 1_000_000, &SelectionParams::default());
        assert_eq!((terms.growth, status.fitness), (0.0, 500.0));
    }

    #[test]
    fn an_agent_never_visited_is_chosen_first() {
        let mut statuses = [AgentStatus { visits: 4, growth: 0.5, ..AgentStatus::new(0.0) }; 3];
        statuses[2].visits = 0;
        let (scores, chosen) =
            select(&statuses, &SelectionParams::default(), &mut crate::seeding::stream(0, "test/tie-break"));
        assert!(scores[2].is_infinite());
        assert_eq!(chosen, 2);
    }

    #[test]
    fn negative_fitness_normalises_like_any_other() {
        // Shifting by the minimum makes the CERL normalisation sign-blind: (−300, −100, −200)
        // → (0, 200, 100)/(300 + 0.1) = (0, 0.6664, 0.3332).
        let x = normalize(&[-300.0, -100.0, -200.0], Normalize::Cerl);
        assert_eq!(x.iter().map(|&v| round3(v)).collect::<Vec<_>>(), vec![0.0, 0.666, 0.333]);
        let mm = normalize(&[-300.0, -100.0, -200.0], Normalize::MinMax);
        assert!((mm[1] - 1.0).abs() < 1e-9 && mm[0] == 0.0);
    }

    #[test]
    fn the_growth_score_only_rises_under_if_greater_but_follows_the_ema_under_always() {
        let mut status = AgentStatus { env_steps: 500_000, ..AgentStatus::new(1000.0) };
        let params = SelectionParams::default();
        let _ = update_status(&mut status, 2000.0, 1_000_000, &params); // ĝ = 0.5·10 = 5
        assert!((status.growth - 1.0).abs() < 1e-12);
        let _ = update_status(&mut status, 1500.0, 1_000_000, &params); // ĝ < 0: unchanged
        assert!((status.growth - 1.0).abs() < 1e-12);
        let always = SelectionParams { growth_update: GrowthUpdate::Always, ..params };
        let _ = update_status(&mut status, 1000.0, 1_000_000, &always); // ĝ = −2.5
        assert!((status.growth - (0.2 * -2.5 + 0.8 * 1.0)).abs() < 1e-12);
        assert_eq!(status.fitness, 1000.0);
    }

    #[test]
    fn the_classic_value_starts_at_the_first_fitness_then_is_an_ema() {
        let mut status = AgentStatus::new(-5.0);
        let params = SelectionParams::default();
        let _ = update_status(&mut status, 100.0, 1_000_000, &params);
        assert_eq!(status.classic, Some(100.0));
        let _ = update_status(&mut status, 200.0, 1_000_000, &params);
        assert_eq!(status.classic, Some(0.2 * 200.0 + 0.8 * 100.0));
    }

    /// C2HRL-GC ranks by v and ignores t_i/T_m: doubling t changes nothing.
    #[test]
    fn classic_selection_ignores_the_step_share() {
        let params = SelectionParams { value: UcbValue::Classic, ..SelectionParams::default() };
        let run = |steps: usize| {
            let mut statuses: Vec<AgentStatus> = [0.0, 0.0].map(AgentStatus::new).to_vec();
            for (s, f) in statuses.iter_mut().zip([100.0, 50.0]) {
                s.env_steps = steps;
                s.visits = 3;
                let _ = update_status(s, f, 1_000_000, &params);
            }
            select(&statuses, &params, &mut crate::seeding::stream(0, "test/tie-break"))
        };
        assert_eq!(run(10_000), run(20_000));
    }
}
