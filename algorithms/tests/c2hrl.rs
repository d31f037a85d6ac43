//! C2HRL's selection loop and memories: scripted-fitness tests against hand-computed
//! scores, docs/ALGORITHM.md Appendix A's invariants, determinism, the ablations, and a
//! short learning run on the pendulum.

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::agents::{AgentStreams, Sac, SacConfig, SacPreset, Td3, Td3Config, Td3Preset};
use algorithms::env::{Env, Pendulum};
use algorithms::evaluation::{BudgetRule, EvalPoint, Evaluator, StartStates};
use algorithms::methods::c2hrl::ucb::AgentStatus;
use algorithms::methods::c2hrl::{
    C2hrl, C2hrlConfig, C2hrlResult, Competitors, IterationOutcome, PoolAgent, Selection, Variant,
};
use algorithms::methods::{Evolution, MethodError, Never, Pause, Resumable, Silent, run_to_end};
use algorithms::seeding::stream;

fn point(env_steps: usize, mean_return: f64) -> EvalPoint {
    EvalPoint { env_steps, mean_return, episode_returns: vec![mean_return], episode_lengths: vec![1000] }
}

/// Agents whose k-th iteration takes exactly its budget in 10 episodes and scores
/// `fitness[agent][k]`; its training episodes return 1/10 of that on average and 1/5 at best.
struct Scripted {
    fitness: Vec<Vec<f64>>,
    runs: Vec<usize>,
    total: usize,
}

impl Competitors for Scripted {
    fn agents(&self) -> usize {
        self.fitness.len()
    }
    fn name(&self, index: usize) -> &str {
        ["a", "b", "c"][index]
    }
    fn iteration(
        &mut self,
        index: usize,
        budget: usize,
        _: &[AgentStatus],
        _: &mut dyn Pause,
    ) -> Result<Option<IterationOutcome>, MethodError> {
        let f = self.fitness[index][self.runs[index]];
        self.runs[index] += 1;
        self.total += budget;
        Ok(Some(IterationOutcome {
            steps: budget,
            episodes: 10,
            fitness: point(self.total, f),
            train_mean_return: f / 10.0,
            train_max_return: f / 5.0,
            shared_len: self.total,
            high_value_len: 0,
            admitted_to_high_value: 0,
            high_value_batch_fraction: 0.0,
        }))
    }
}

fn scripted_run(config: &C2hrlConfig, fitness: Vec<Vec<f64>>) -> C2hrlResult {
    let initial = vec![0.0; fitness.len()];
    scripted_run_from(config, &initial, fitness)
}

fn scripted_run_from(config: &C2hrlConfig, initial: &[f64], fitness: Vec<Vec<f64>>) -> C2hrlResult {
    let n = fitness.len();
    let mut pool = Scripted { fitness, runs: vec![0; n], total: 0 };
    let initial = initial.iter().map(|&f| point(0, f)).collect();
    Selection::new(config, initial, stream(0, "c2hrl/tie-break"), &mut Silent)
        .advance(config, &mut pool, &mut Silent, &mut Never)
        .unwrap()
        .done()
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// T = 10k, T_m = 40k, untrained F = 0. After the forced generation F = (100, 1000, −50),
/// t = 10k: ĝ = 0.25·0.01·(100, 1000, −50) = (0.25, 2.5, −0.125), p = (0.05, 0.5, 0),
/// p̂ = p/0.65, bonus 0.9·√(ln 30/10) = 0.52488 ⇒ U = (0.602, 1.294, 0.525): b runs. Its
/// second fitness 2000 gives ĝ = 0.5·0.01·1000 = 5 > 0.5 ⇒ p_b = 0.2·5 + 0.8·0.5 = 1.4;
/// p̂ = (0.05, 1.4, 0)/1.55, bonus 0.9·√(ln 40/10) = 0.54663 (a, c), 0.9·√(ln 40/20) =
/// 0.38652 (b) ⇒ U = (0.579, 1.290, 0.547). (By hand, from §7.9–7.10.)
#[test]
fn the_selection_follows_the_equations_on_scripted_fitness() {
    let config = C2hrlConfig { iteration_steps: 10_000, total_steps: 40_000, ..C2hrlConfig::default() };
    let result = scripted_run(&config, vec![vec![100.0; 4], vec![1000.0, 2000.0, 3000.0], vec![-50.0; 4]]);
    let order: Vec<(usize, usize, bool)> =
        result.iterations.iter().map(|r| (r.generation, r.agent, r.forced)).collect();
    assert_eq!(order, vec![(1, 0, true), (1, 1, true), (1, 2, true), (2, 1, false)]);
    let scores = |i: usize| result.iterations[i].scores.iter().map(|&u| round3(u)).collect::<Vec<_>>();
    assert_eq!(scores(0), vec![0.602, 1.294, 0.525]);
    assert_eq!(scores(3), vec![0.579, 1.290, 0.547]);
    assert_eq!(result.iterations[3].growth, 1.4);
}

/// Appendix A: every agent runs exactly once in the forced generation, then exactly one
/// iteration per generation; Σ t_i = T_total; a losing agent's share is its forced iteration.
#[test]
fn forced_generation_then_one_iteration_per_generation_and_losers_keep_their_forced_share() {
    let config = C2hrlConfig { iteration_steps: 1_000, total_steps: 20_000, ..C2hrlConfig::default() };
    let growing: Vec<f64> = (1..=20).map(|k| 100.0 * f64::from(k)).collect();
    let result = scripted_run(&config, vec![vec![10.0; 20], growing, vec![5.0; 20]]);
    let forced: Vec<usize> = result.iterations.iter().filter(|r| r.forced).map(|r| r.agent).collect();
    assert_eq!(forced, vec![0, 1, 2]);
    for generation in 2..=result.iterations.last().unwrap().generation {
        assert_eq!(result.iterations.iter().filter(|r| r.generation == generation).count(), 1);
    }
    let total: usize = result.iterations.iter().map(|r| r.steps).sum();
    assert_eq!(total, 20_000);
    // Σ t_i from the selection's per-agent counters (each agent's last record) is T_total.
    let t_i =
        |agent: usize| result.iterations.iter().rfind(|r| r.agent == agent).map_or(0, |r| r.agent_steps);
    assert_eq!(t_i(0) + t_i(1) + t_i(2), result.iterations.last().unwrap().total_steps);
    let share =
        |agent: usize| result.iterations.iter().filter(|r| r.agent == agent).map(|r| r.steps).sum::<usize>();
    assert_eq!((share(0), share(2)), (1_000, 1_000), "the steadily improving agent b wins every generation");
    assert_eq!(share(1), 18_000);
}

/// C2HRL-GC ranks by the EMA of fitness and ignores growth: agent a is already good and
/// flat (untrained 1,000, stays 1,000), b improves from 0 (500, 1,000, …). After the forced
/// generation (T = 1k, T_m = 5k): v = (1000, 500, 0) ⇒ GC runs a, and a stays ahead;
/// p = (0, 0.2·0.2·0.01·500, 0) = (0, 0.2, 0) ⇒ growth capacity runs b, whose growth keeps
/// rising (ĝ = 0.4·0.01·500 = 2 > 0.2).
#[test]
fn classic_ucb_prefers_the_best_fitness_where_growth_prefers_the_improver() {
    let fitness = || vec![vec![1000.0; 10], (1..=10).map(|k| 500.0 * f64::from(k)).collect(), vec![0.0; 10]];
    let initial = [1000.0, 0.0, 0.0];
    let chosen = |config: &C2hrlConfig| {
        let result = scripted_run_from(config, &initial, fitness());
        result.iterations.iter().filter(|r| !r.forced).map(|r| r.agent).collect::<Vec<_>>()
    };
    let growth = C2hrlConfig { iteration_steps: 1_000, total_steps: 5_000, ..C2hrlConfig::default() };
    let classic = C2hrlConfig {
        iteration_steps: 1_000,
        total_steps: 5_000,
        ..C2hrlConfig::for_variant(Variant::ClassicUcb)
    };
    assert_eq!(chosen(&classic), vec![0, 0]);
    assert_eq!(chosen(&growth), vec![1, 1]);
}

fn pendulum_pool(seed: u64, td3_steps: usize) -> Vec<PoolAgent> {
    let bounds = Pendulum::new().action_bounds().clone();
    let td3 = Td3::new(
        Td3Config {
            hidden: vec![64, 64],
            start_steps: td3_steps,
            ..Td3Config::preset(Td3Preset::Paper2018, "pendulum")
        },
        3,
        bounds.clone(),
        AgentStreams::new(seed, "c2hrl/0/td3"),
    );
    let sac = Sac::new(
        SacConfig { hidden: vec![64, 64], start_steps: 1_000, ..SacConfig::preset(SacPreset::Spinup2018) },
        3,
        bounds.clone(),
        AgentStreams::new(seed, "c2hrl/1/sac"),
    );
    let ea = Ea::new(
        EaConfig { hidden: vec![16, 16], ..EaConfig::for_task("pendulum") },
        3,
        bounds,
        &mut stream(seed, "c2hrl/2/ea/init"),
        stream(seed, "c2hrl/2/ea/operators"),
    );
    vec![
        PoolAgent::Learner { learner: td3.into(), hm_prob: 0.4 },
        PoolAgent::Learner { learner: sac.into(), hm_prob: 0.3 },
        PoolAgent::Ea(Box::new(ea)),
    ]
}

fn pendulum_run(config: &C2hrlConfig, seed: u64) -> C2hrlResult {
    pendulum_run_with_updates(config, seed).0
}

/// A pendulum run, and each pool agent's gradient iterations at its end (`None`: the EA).
fn pendulum_run_with_updates(config: &C2hrlConfig, seed: u64) -> (C2hrlResult, Vec<Option<u64>>) {
    let mut env = Pendulum::new();
    let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 3, StartStates::SameEachEvaluation, seed);
    let agents = pendulum_pool(seed, 1_000);
    let mut run =
        C2hrl::new(config, agents, (3, 1), stream(seed, "env/reset"), stream(seed, "c2hrl/hm-coins"));
    let result = run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).unwrap();
    (result, run.agents().iter().map(PoolAgent::gradient_iterations).collect())
}

fn small(variant: Variant) -> C2hrlConfig {
    let mut config = C2hrlConfig::for_variant(variant);
    config.iteration_steps = 1_000;
    config.total_steps = 6_000;
    config.hm.capacity = 1_200;
    config.hm.min_size = 400;
    config
}

/// Determinism, HM capacity, and HM use on real agents (pendulum, a few thousand steps).
#[test]
fn a_pendulum_run_is_deterministic_and_keeps_hm_within_its_limits() {
    let config = small(Variant::Full);
    let a = pendulum_run(&config, 1);
    let b = pendulum_run(&config, 1);
    let strip = |r: &C2hrlResult| {
        let mut records = r.iterations.clone();
        for x in &mut records {
            x.wall_seconds = 0.0;
        }
        (r.curve.clone(), records)
    };
    assert_eq!(strip(&a), strip(&b));
    assert!(a.iterations.iter().all(|r| r.high_value_len <= config.hm.capacity));
    assert!(a.iterations.iter().any(|r| r.admitted_to_high_value > 0));
    assert!(
        a.iterations.iter().any(|r| r.high_value_batch_fraction > 0.0),
        "HM is sampled once it is large enough"
    );
    let total: usize = a.iterations.iter().map(|r| r.steps).sum();
    assert_eq!(a.iterations.last().unwrap().total_steps, total);
}

/// Appendix A: Σ t_i = T_total, counted independently: by each agent (the steps it acted,
/// its own counter), by the run, and by the selection log's t_i.
#[test]
fn every_step_is_counted_once_by_the_agent_that_took_it() {
    let config = small(Variant::Full);
    let mut env = Pendulum::new();
    let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 3, StartStates::SameEachEvaluation, 4);
    let mut run = C2hrl::new(
        &config,
        pendulum_pool(4, 1_000),
        (3, 1),
        stream(4, "env/reset"),
        stream(4, "c2hrl/hm-coins"),
    );
    let result = run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).unwrap();
    let by_agents: Vec<usize> = run.agents().iter().map(PoolAgent::env_steps).collect();
    assert_eq!(by_agents.iter().sum::<usize>(), run.env_steps());
    assert_eq!(run.env_steps(), result.iterations.last().unwrap().total_steps);
    for (agent, &steps) in by_agents.iter().enumerate() {
        let logged = result.iterations.iter().rfind(|r| r.agent == agent).map_or(0, |r| r.agent_steps);
        assert_eq!(steps, logged, "agent {agent}: its own count against the log's t_i");
    }
}

/// Appendix A: C2HRL-HM never touches HM.
#[test]
fn c2hrl_hm_never_uses_a_high_value_memory() {
    let result = pendulum_run(&small(Variant::NoHighValueMemory), 2);
    assert!(result.iterations.iter().all(|r| r.high_value_len == 0 && r.high_value_batch_fraction == 0.0));
}

/// At the same budget C2HRL does at least as well as the worst of its members alone; on
/// the pendulum that is the EA, whose population of 10 needs far more than 6,000 steps.
#[test]
fn c2hrl_does_at_least_as_well_as_its_worst_member() {
    let result = pendulum_run(&small(Variant::Full), 3);
    let best = result.curve.iter().skip(1).map(|p| p.mean_return).fold(f64::NEG_INFINITY, f64::max);
    let mut env = Pendulum::new();
    let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 3, StartStates::SameEachEvaluation, 3);
    let PoolAgent::Ea(ea) = pendulum_pool(3, 1_000).pop().unwrap() else { unreachable!() };
    let mut run = Evolution::new(*ea, stream(3, "env/reset"), (6_000, BudgetRule::FinishUnit), 1_000);
    let ea_curve = run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).unwrap();
    let ea_best = ea_curve.iter().skip(1).map(|p| p.mean_return).fold(f64::NEG_INFINITY, f64::max);
    assert!(best >= ea_best, "c2hrl best {best:.0} < ea alone {ea_best:.0}");
}

/// D-6's alternatives on a pool whose agent a starts (untrained 1,000) and stays at 1,000
/// and b goes 0 → 500: T = 1k, T_m = 5k, so after the forced generation ĝ = 0.2·0.01·(f − F⁰).
/// eval_untrained: ĝ = (0, 1, 0) ⇒ p = (0, 0.2, 0). zero: ĝ = (2, 1, 0) ⇒ p = (0.4, 0.2, 0).
/// undefined: every first growth is 0 ⇒ p = 0.
#[test]
fn the_initial_fitness_decides_the_first_growth() {
    use algorithms::methods::c2hrl::InitFitness;
    let growth = |init_fitness| {
        let config = C2hrlConfig {
            iteration_steps: 1_000,
            total_steps: 5_000,
            init_fitness,
            ..C2hrlConfig::default()
        };
        let fitness = vec![vec![1000.0; 5], vec![500.0; 5], vec![0.0; 5]];
        let result = scripted_run_from(&config, &[1000.0, 0.0, 0.0], fitness);
        result.iterations[..3].iter().map(|r| round3(r.growth)).collect::<Vec<_>>()
    };
    assert_eq!(growth(InitFitness::EvalUntrained), vec![0.0, 0.2, 0.0]);
    assert_eq!(growth(InitFitness::Zero), vec![0.4, 0.2, 0.0]);
    assert_eq!(growth(InitFitness::Undefined), vec![0.0, 0.0, 0.0]);
}

/// D-24's alternative: the curve reports the agent that ran the latest iteration, not the
/// best one. After the forced generation's third iteration (agent c, fitness 0) the best
/// agent's score is a's 1,000, the chosen agent's c's 0.
#[test]
fn the_curve_reports_the_best_or_the_running_agent() {
    use algorithms::methods::c2hrl::ReportedPolicy;
    let curve = |eval_policy| {
        let config =
            C2hrlConfig { iteration_steps: 1_000, total_steps: 5_000, eval_policy, ..C2hrlConfig::default() };
        let fitness = vec![vec![1000.0; 5], vec![500.0; 5], vec![0.0; 5]];
        scripted_run_from(&config, &[1000.0, 0.0, 0.0], fitness)
            .curve
            .iter()
            .map(|p| p.mean_return)
            .collect::<Vec<_>>()
    };
    let (best, chosen) = (curve(ReportedPolicy::BestAgent), curve(ReportedPolicy::ChosenAgent));
    assert_eq!((best[0], best[2], best[3]), (1000.0, 1000.0, 1000.0));
    assert_eq!((chosen[0], chosen[2], chosen[3]), (1000.0, 500.0, 0.0), "step 0 is the best untrained agent");
}

/// D-13's alternative: a visit is an iteration, not an episode (each scripted iteration has
/// 10 episodes). After the forced generation y = 1 each, so the bonus is 0.9·√(ln 3 / 1).
#[test]
fn ucb_visits_count_episodes_or_iterations() {
    use algorithms::methods::c2hrl::ucb::{SelectionParams, VisitUnit};
    let run = |visit_unit| {
        let selection = SelectionParams { visit_unit, ..SelectionParams::default() };
        let config =
            C2hrlConfig { iteration_steps: 1_000, total_steps: 4_000, selection, ..C2hrlConfig::default() };
        scripted_run(&config, vec![vec![0.0; 4]; 3])
    };
    let (episodes, iterations) = (run(VisitUnit::Episodes), run(VisitUnit::Iterations));
    assert_eq!((episodes.iterations[0].agent_visits, iterations.iterations[0].agent_visits), (10, 1));
    assert_eq!(round3(iterations.iterations[0].scores[0]), round3(0.9 * 3.0_f64.ln().sqrt()));
    assert_eq!(round3(episodes.iterations[0].scores[0]), round3(0.9 * (30.0_f64.ln() / 10.0).sqrt()));
}

/// D-15's alternative: with equal fitness everywhere the UCB scores tie whenever visits do;
/// the lowest index makes that a round robin, a random tie break another order, the same
/// for the same stream, with every agent still served.
#[test]
fn a_random_tie_break_changes_the_order_of_tied_choices_reproducibly() {
    use algorithms::methods::c2hrl::ucb::{SelectionParams, TieBreak};
    let order = |tie_break| {
        let selection = SelectionParams { tie_break, ..SelectionParams::default() };
        let config =
            C2hrlConfig { iteration_steps: 1_000, total_steps: 20_000, selection, ..C2hrlConfig::default() };
        let result = scripted_run(&config, vec![vec![0.0; 20]; 3]);
        result.iterations.iter().filter(|r| !r.forced).map(|r| r.agent).collect::<Vec<_>>()
    };
    let lowest = order(TieBreak::LowestIndex);
    assert_eq!(lowest[..6], [0, 1, 2, 0, 1, 2]);
    let random = order(TieBreak::Random);
    assert_ne!(random, lowest);
    assert_eq!(random, order(TieBreak::Random), "the same stream, the same draws");
    assert!((0..3).all(|a| random.contains(&a)));
}

/// D-5's alternatives: f is the iteration's training returns (here a tenth and a fifth of the
/// evaluation), while the curve stays the evaluation. After agent a's forced iteration
/// (F⁰ = 0, t/T_m = 0.2): ĝ = 0.2·0.01·f.
#[test]
fn the_fitness_source_sets_f_and_leaves_the_curve_to_the_evaluation() {
    use algorithms::methods::c2hrl::FitnessSource;
    let run = |fitness_source| {
        let config = C2hrlConfig {
            iteration_steps: 1_000,
            total_steps: 5_000,
            fitness_source,
            ..C2hrlConfig::default()
        };
        scripted_run(&config, vec![vec![1000.0; 5], vec![0.0; 5], vec![0.0; 5]])
    };
    for (source, f) in
        [(FitnessSource::Eval, 1000.0), (FitnessSource::TrainMean, 100.0), (FitnessSource::TrainMax, 200.0)]
    {
        let result = run(source);
        assert_eq!(result.iterations[0].fitness, f, "{source:?}");
        assert!((result.iterations[0].scaled_growth - 0.2 * 0.01 * f).abs() < 1e-12, "{source:?}");
        assert_eq!(result.curve[1].mean_return, 1000.0, "{source:?}: the curve is the evaluation");
    }
}

/// Pools other than [TD3, SAC, EA] (D-35's alternatives): a pool of two has a forced
/// generation of two iterations, then chooses between them alone.
#[test]
fn a_pool_of_two_runs_a_forced_generation_of_two() {
    let config = C2hrlConfig { iteration_steps: 1_000, total_steps: 5_000, ..C2hrlConfig::default() };
    let result = scripted_run(&config, vec![vec![100.0; 5], vec![1000.0; 5]]);
    let order: Vec<(usize, bool)> = result.iterations.iter().map(|r| (r.agent, r.forced)).collect();
    assert_eq!(order[..2], [(0, true), (1, true)]);
    assert!(result.iterations.iter().all(|r| r.agent < 2 && r.scores.len() == 2));
}

/// D-4's `end_of_iteration`: the running agent learns only at its iteration's end, as many
/// updates as its native schedule made due, so the update counts match the native run's
/// while the learning (and so the run) differs.
#[test]
fn learning_at_the_iteration_s_end_keeps_the_update_count_and_changes_the_run() {
    use algorithms::methods::c2hrl::LearnSchedule;
    let native = small(Variant::Full);
    let deferred = C2hrlConfig { learn_schedule: LearnSchedule::EndOfIteration, ..small(Variant::Full) };
    let (a, a_updates) = pendulum_run_with_updates(&native, 4);
    let (b, b_updates) = pendulum_run_with_updates(&deferred, 4);
    assert_eq!(a_updates, b_updates);
    assert!(a_updates[0].is_some_and(|n| n > 0) && a_updates[1].is_some_and(|n| n > 0), "{a_updates:?}");
    assert_ne!(a.curve, b.curve, "the same updates at other times learn something else");
}

/// D-1's alternative: idle RL agents learn too, as many updates as the running agent's
/// iteration collected. Alone, an RL agent makes at most one update per step it ran itself;
/// with idle learning it makes at least one per step the others ran, and the less-chosen
/// agent ends with more updates than it ran steps.
#[test]
fn idle_agents_learn_when_learn_non_chosen() {
    let run = |learn_non_chosen| {
        let (result, updates) =
            pendulum_run_with_updates(&C2hrlConfig { learn_non_chosen, ..small(Variant::Full) }, 5);
        let steps = |agent: usize, own: bool| -> u64 {
            result.iterations.iter().filter(|r| (r.agent == agent) == own).map(|r| r.steps as u64).sum()
        };
        let own: Vec<u64> = (0..2).map(|a| steps(a, true)).collect();
        let idle: Vec<u64> = (0..2).map(|a| steps(a, false)).collect();
        (updates, own, idle)
    };
    let (alone, own, _) = run(false);
    assert!((0..2).all(|a| alone[a].unwrap() <= own[a]), "{alone:?} vs own steps {own:?}");
    let (together, own, idle) = run(true);
    assert!(
        (0..2).all(|a| together[a].unwrap() >= idle[a] && idle[a] >= 400),
        "{together:?} vs idle {idle:?}"
    );
    assert!((0..2).any(|a| together[a].unwrap() > own[a]), "{together:?} vs own steps {own:?}");
    assert_eq!(together[2], None, "the EA has no gradient updates");
}

/// D-3's `truncate`: every RL iteration takes exactly its budget (pendulum episodes are 200
/// steps, T = 300), while complete episodes overshoot to 400; the EA's fitness episodes still
/// run to their end.
#[test]
fn truncated_iterations_end_at_the_budget_for_rl_agents() {
    use algorithms::methods::c2hrl::IterationBoundary;
    let steps = |iteration_boundary| {
        let config = C2hrlConfig {
            iteration_steps: 300,
            total_steps: 3_000,
            iteration_boundary,
            ..small(Variant::Full)
        };
        let result = pendulum_run(&config, 6);
        result.iterations.iter().map(|r| (r.agent_name.clone(), r.steps)).collect::<Vec<_>>()
    };
    let whole = steps(IterationBoundary::CompleteEpisodes);
    let cut = steps(IterationBoundary::Truncate);
    let budget = |total_before: usize| 300.min(3_000 - total_before);
    let mut total = 0;
    for (agent, s) in &whole {
        let b = budget(total);
        assert!(agent == "ea" || (s % 200 == 0 && *s >= b && *s < b + 200), "{whole:?}");
        total += s;
    }
    assert!(whole.iter().any(|(a, s)| a != "ea" && *s > budget(0)), "complete episodes overshoot: {whole:?}");
    let mut total = 0;
    for (agent, s) in &cut {
        if agent == "ea" {
            assert!(s % 200 == 0, "{cut:?}");
        } else {
            assert_eq!(*s, budget(total), "{cut:?}");
        }
        total += s;
    }
}

/// D-2's `whole_generations`: the EA's iteration ends only at a generation's end (10
/// individuals × 1 episode × 200 steps on the pendulum), not at the first episode past T.
#[test]
fn whole_generation_iterations_end_the_ea_s_iteration_at_a_generation() {
    use algorithms::agents::ea::IterationMode;
    let ea_steps = |mode| {
        let mut config = small(Variant::Full);
        config.iteration_steps = 300;
        config.total_steps = 2_000;
        let mut env = Pendulum::new();
        let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 3, StartStates::SameEachEvaluation, 7);
        let mut agents = pendulum_pool(7, 1_000);
        if let PoolAgent::Ea(ea) = &mut agents[2] {
            let mut ea_config = ea.config().clone();
            ea_config.iteration_mode = mode;
            **ea = Ea::new(
                ea_config,
                3,
                Pendulum::new().action_bounds().clone(),
                &mut stream(7, "ea/init"),
                stream(7, "ea/ops"),
            );
        }
        let mut run =
            C2hrl::new(&config, agents, (3, 1), stream(7, "env/reset"), stream(7, "c2hrl/hm-coins"));
        let result = run_to_end(&mut run, &mut env, &mut evaluator, &mut Silent).unwrap();
        result.iterations.iter().find(|r| r.agent_name == "ea").map(|r| r.steps).unwrap()
    };
    assert_eq!(ea_steps(IterationMode::StepBudget), 400, "two episodes reach T = 300");
    assert_eq!(ea_steps(IterationMode::WholeGenerations), 2_000, "a whole generation of 10 episodes");
}
