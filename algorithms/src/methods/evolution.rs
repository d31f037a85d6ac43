//! The EA agent on its own (the `ea` method, Table 1): generations of fitness episodes
//! until the budget is spent, the champion of the last completed generation evaluated per §8.
//!
//! The EA can only pause between episodes, so it evaluates at the first episode end at or
//! after each multiple of `eval.freq_steps` and records the actual step count (§8), and its
//! last episode may run past the budget.

use rand_chacha::ChaCha8Rng;

use super::{MethodError, Observer};
use crate::agents::ea::Ea;
use crate::env::Env;
use crate::evaluation::{EvalPoint, Evaluator};

/// Everything a standalone EA run needs besides the agent.
#[allow(missing_debug_implementations)] // holds a `dyn Env`
pub struct EvolutionRun<'a> {
    pub env: &'a mut dyn Env,
    pub reset_rng: &'a mut ChaCha8Rng,
    pub evaluator: &'a mut Evaluator,
    pub total_steps: usize,
}

/// Runs `ea` until `run.total_steps` environment steps are spent; returns its curve.
pub fn run_evolution(
    ea: &mut Ea,
    run: EvolutionRun<'_>,
    observer: &mut dyn Observer,
) -> Result<Vec<EvalPoint>, MethodError> {
    let EvolutionRun { env, reset_rng, evaluator, total_steps } = run;
    let freq = evaluator.config().freq_steps.max(1);
    let mut evaluate = |steps: usize, ea: &mut Ea, observer: &mut dyn Observer| {
        let point = evaluator.evaluate(steps, &mut |obs, action| ea.policy_action(obs, action))?;
        observer.evaluation(&point);
        Ok::<_, MethodError>(point)
    };
    let mut curve = vec![evaluate(0, ea, observer)?];
    let mut action = vec![0.0; env.action_dim()];
    let mut steps = 0;
    let mut next_eval = freq;
    while steps < total_steps {
        env.reset(reset_rng)?;
        let mut episode_return = 0.0;
        loop {
            ea.act(env.observation(), &mut action)?;
            let outcome = env.step(&action)?;
            episode_return += outcome.reward;
            steps += 1;
            if outcome.done() {
                break;
            }
        }
        ea.finish_episode(episode_return);
        observer.progress(steps);
        if steps >= next_eval {
            curve.push(evaluate(steps, ea, observer)?);
            next_eval = (steps / freq + 1) * freq;
        }
    }
    if curve.last().is_some_and(|p| p.env_steps != steps) {
        curve.push(evaluate(steps, ea, observer)?);
    }
    Ok(curve)
}
