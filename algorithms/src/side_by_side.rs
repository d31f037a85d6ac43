//! Episodes side by side, for the threads of a cell (the EA's fitness episodes, every
//! evaluation's episodes): each episode on its own fork of the environment, the forks reset in episode order from the one stream of start
//! states before any of them steps. Episodes draw nothing else from that stream, so each one
//! starts exactly where it would have started one after another, and its outcome is taken
//! back in episode order: which thread ran which episode changes nothing.

use rand::RngCore;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::env::{Env, EnvError};

/// How an actor acts: its action (environment units) for an observation.
pub(crate) type Act<'a, A> = dyn Fn(&mut A, &[f64], &mut [f64]) + Sync + 'a;

/// How an episode that ran ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Ran {
    pub episode_return: f64,
    /// Steps taken, the failing one included.
    pub length: usize,
    /// `None` if it ran to its end.
    pub failure: Option<Failure>,
}

/// Why an episode stopped before its end (kept in a checkpoint until its turn comes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) enum Failure {
    /// The actor's action at this step of the episode (0-based) was not finite.
    Action {
        step: usize,
        value: f64,
    },
    Env(EnvError),
}

/// Forks of an environment, kept from one batch of episodes to the next (making
/// one allocates and clears a whole simulation). Not state: every episode starts from a
/// reset, so a checkpoint leaves them out and a resumed run makes new ones.
#[derive(Default)]
pub(crate) struct Forks(Vec<Box<dyn Env + Send>>);

impl Forks {
    /// At least `count` forks of `env`, or `None` if it cannot fork.
    fn at_least(&mut self, env: &dyn Env, count: usize) -> Option<&mut [Box<dyn Env + Send>]> {
        while self.0.len() < count {
            self.0.push(env.fork()?);
        }
        Some(&mut self.0[..count])
    }
}

impl Clone for Forks {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for Forks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} forks", self.0.len())
    }
}

/// Runs one episode per element of `actors` (each acting with `act(actor, obs, action)`)
/// side by side on `forks` of `env`, and returns them in order.
///
/// # Errors
/// If a fork cannot be reset (the episodes' own failures are in their [`Ran`]).
pub(crate) fn episodes<A: Send>(
    env: &mut dyn Env,
    forks: &mut Forks,
    reset_rng: &mut dyn RngCore,
    actors: Vec<A>,
    act: &Act<'_, A>,
) -> Result<Vec<Ran>, EnvError> {
    let Some(forks) = forks.at_least(env, actors.len()) else {
        // No forks: the same episodes, one after another on `env` itself.
        let mut ran = Vec::with_capacity(actors.len());
        for mut actor in actors {
            env.reset(reset_rng)?;
            ran.push(episode(env, &mut actor, act));
        }
        return Ok(ran);
    };
    for fork in forks.iter_mut() {
        fork.reset(reset_rng)?;
    }
    // One episode per task: rayon would otherwise cut the list into one fixed share per
    // thread, and episodes' lengths vary so much that on Hopper the longer half of a
    // generation took the EA's two-thread speed-up to 1.65× where free threads taking the
    // next episode allow 1.97×.
    Ok(forks
        .par_iter_mut()
        .zip(actors)
        .with_max_len(1)
        .map(|(fork, mut actor)| episode(&mut **fork, &mut actor, act))
        .collect())
}

/// One episode from the state `env` was just reset to.
fn episode<A>(env: &mut dyn Env, actor: &mut A, act: &Act<'_, A>) -> Ran {
    let mut action = vec![0.0; env.action_dim()];
    let mut ran = Ran { episode_return: 0.0, length: 0, failure: None };
    loop {
        act(actor, env.observation(), &mut action);
        ran.length += 1;
        if let Some(&value) = action.iter().find(|a| !a.is_finite()) {
            ran.failure = Some(Failure::Action { step: ran.length - 1, value });
            return ran;
        }
        match env.step(&action) {
            Ok(outcome) => {
                ran.episode_return += outcome.reward;
                if outcome.done() {
                    return ran;
                }
            }
            Err(error) => {
                ran.failure = Some(Failure::Env(error));
                return ran;
            }
        }
    }
}
