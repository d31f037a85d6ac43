//! A learner on its own (the `td3` and `sac` methods; §3.5, §4): its behaviour policy
//! collects experience into its own replay memory, it trains on its native schedule, and
//! its deterministic policy is evaluated per §8.

use rand_chacha::ChaCha8Rng;

use super::{MethodError, Observer};
use crate::agents::Learner;
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};
use crate::replay::ReplayMemory;

/// Progress is reported every this many steps.
const PROGRESS_EVERY: usize = 1_000;

/// Everything a standalone run needs besides the learner.
#[allow(missing_debug_implementations)] // holds a `dyn Env`
pub struct StandaloneRun<'a> {
    pub env: &'a mut dyn Env,
    /// Start states of training episodes (the run's `env/reset` stream).
    pub reset_rng: &'a mut ChaCha8Rng,
    pub memory: &'a mut ReplayMemory,
    pub evaluator: &'a mut Evaluator,
    /// Environment-step budget.
    pub total_steps: usize,
}

/// Runs `learner` for `run.total_steps` environment steps and returns its learning curve:
/// an evaluation before training, one every `eval.freq_steps`, and one at the end.
pub fn run_standalone(
    learner: &mut dyn Learner,
    run: StandaloneRun<'_>,
    observer: &mut dyn Observer,
) -> Result<Vec<EvalPoint>, MethodError> {
    let StandaloneRun { env, reset_rng, memory, evaluator, total_steps } = run;
    let freq = evaluator.config().freq_steps.max(1);
    let mut curve = Vec::new();
    let mut evaluate = |steps: usize, learner: &mut dyn Learner, observer: &mut dyn Observer| {
        let point = evaluator.evaluate(steps, &mut |obs, action| learner.policy_action(obs, action))?;
        observer.evaluation(&point);
        Ok::<_, MethodError>(point)
    };
    curve.push(evaluate(0, learner, observer)?);

    let mut obs = vec![0.0; env.observation_dim()];
    let mut action = vec![0.0; env.action_dim()];
    env.reset(reset_rng)?;
    let mut episode_len = 0;
    for step in 0..total_steps {
        obs.copy_from_slice(env.observation());
        learner.behaviour_action(&obs, &mut action)?;
        let outcome = env.step(&action)?;
        // d = 1 only at a true terminal state; time-limit ends bootstrap (§1.2).
        memory.push(&obs, &action, outcome.reward, env.observation(), outcome.terminated);
        episode_len += 1;
        let iterations = learner.schedule().iterations_due(step, outcome.done(), episode_len);
        if iterations > 0 {
            let mut source: &ReplayMemory = memory;
            learner.train(iterations, &mut source)?;
        }
        if outcome.done() {
            env.reset(reset_rng)?;
            episode_len = 0;
        }
        let taken = step + 1;
        if taken % freq == 0 {
            curve.push(evaluate(taken, learner, observer)?);
        }
        if taken % PROGRESS_EVERY == 0 {
            observer.progress(taken);
        }
    }
    if total_steps % freq != 0 {
        curve.push(evaluate(total_steps, learner, observer)?);
    }
    Ok(curve)
}
