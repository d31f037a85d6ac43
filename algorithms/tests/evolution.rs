//! The standalone EA's fitness episodes run side by side on forks of the environment: the
//! run is the same whether the environment can fork or not and on any number of threads,
//! and episodes past the budget are not counted.

use algorithms::agents::ea::{Ea, EaConfig};
use algorithms::env::{ActionBounds, Env, EnvError, Pendulum, StepOutcome};
use algorithms::evaluation::{BudgetRule, EvalPoint, Evaluator, StartStates};
use algorithms::methods::{Evolution, Resumable, Silent, run_to_end};
use algorithms::seeding::stream;
use rand::RngCore;

/// The pendulum without forks: its episodes run one after another on it.
struct Unforkable(Pendulum);

impl Env for Unforkable {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn observation_dim(&self) -> usize {
        self.0.observation_dim()
    }
    fn action_dim(&self) -> usize {
        self.0.action_dim()
    }
    fn action_bounds(&self) -> &ActionBounds {
        self.0.action_bounds()
    }
    fn reset(&mut self, rng: &mut dyn RngCore) -> Result<(), EnvError> {
        self.0.reset(rng)
    }
    fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError> {
        self.0.step(action)
    }
    fn observation(&self) -> &[f64] {
        self.0.observation()
    }
}

/// 3,100 steps of 200-step episodes, two per individual: one generation of 10 individuals
/// (4,000 steps) is not reached, so the budget cuts the first generation after 16 episodes.
fn run(forks: bool, threads: usize) -> (Vec<EvalPoint>, usize, usize, Vec<u8>) {
    let config = EaConfig { hidden: vec![8, 8], num_evals: 2, ..EaConfig::for_task("pendulum") };
    let bounds = Pendulum::new().action_bounds().clone();
    let ea = Ea::new(config, 3, bounds, &mut stream(4, "ea/init"), stream(4, "ea/operators"));
    let mut evolution = Evolution::new(ea, stream(4, "env/reset"), (3_100, BudgetRule::FinishUnit), 1_000);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let curve = pool.install(|| {
        let mut evaluator = Evaluator::new(Box::new(Pendulum::new()), 2, StartStates::SameEachEvaluation, 4);
        let mut env: Box<dyn Env> =
            if forks { Box::new(Pendulum::new()) } else { Box::new(Unforkable(Pendulum::new())) };
        run_to_end(&mut evolution, &mut *env, &mut evaluator, &mut Silent)
    });
    let curve = curve.unwrap();
    let episodes = evolution.diagnostics.episodes.len();
    let state = bincode::serde::encode_to_vec(&evolution, bincode::config::standard()).unwrap();
    (curve, evolution.env_steps(), episodes, state)
}

#[test]
fn episodes_side_by_side_give_the_run_of_episodes_one_after_another() {
    let sequential = run(false, 1);
    for threads in [1, 2, 3] {
        assert!(run(true, threads) == sequential, "{threads} threads differ");
    }
    let (curve, steps, episodes, _) = sequential;
    // 16 episodes of 200 steps reach 3,200 ≥ 3,100; the 4 more of the batch are dropped.
    assert_eq!((steps, episodes), (3_200, 16));
    let at: Vec<usize> = curve.iter().map(|p| p.env_steps).collect();
    assert_eq!(at, vec![0, 1_000, 2_000, 3_000, 3_200]);
}
