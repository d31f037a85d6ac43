//! The policy of every evaluation (`policies.every_evaluation`): an observer that notes each
//! evaluation as it is reported, and a pause that then stops the run before its next step,
//! where the method state still holds the policy just evaluated. A pause changes no state
//! (the checkpoint contract), so a run that saves its policies gives the same results as one
//! that does not.

use std::cell::RefCell;

use algorithms::evaluation::EvalPoint;
use algorithms::methods::{Observer, Pause, Record};

/// The evaluation reported since the last pause, if the cell saves its policies.
#[derive(Debug, Default)]
pub struct EvaluationTaps {
    enabled: bool,
    pending: RefCell<Option<EvalPoint>>,
}

impl EvaluationTaps {
    /// Taps that note evaluations only if `enabled`.
    #[must_use]
    pub fn new(enabled: bool) -> Self {
        Self { enabled, pending: RefCell::new(None) }
    }

    /// The evaluation noted since the last call.
    pub fn take(&self) -> Option<EvalPoint> {
        self.pending.borrow_mut().take()
    }
}

/// `inner`, which also notes every evaluation in `taps`.
#[derive(Debug)]
pub struct Tapped<'a, T> {
    pub inner: T,
    taps: &'a EvaluationTaps,
    /// Whether `inner` (as a [`Pause`]) asked for the last pause itself.
    pub inner_due: bool,
}

impl<'a, T> Tapped<'a, T> {
    pub fn new(inner: T, taps: &'a EvaluationTaps) -> Self {
        Self { inner, taps, inner_due: false }
    }
}

impl<T: Observer> Observer for Tapped<'_, T> {
    fn evaluation(&mut self, point: &EvalPoint) {
        if self.taps.enabled {
            *self.taps.pending.borrow_mut() = Some(point.clone());
        }
        self.inner.evaluation(point);
    }
    fn progress(&mut self, env_steps: usize) {
        self.inner.progress(env_steps);
    }
    fn record(&mut self, record: Record<'_>) {
        self.inner.record(record);
    }
}

impl<T: Pause> Pause for Tapped<'_, T> {
    fn now(&mut self, env_steps: usize) -> bool {
        // `inner` is asked at every step, as it would be alone (its schedule counts on it).
        self.inner_due = self.inner.now(env_steps);
        self.inner_due || self.taps.pending.borrow().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use algorithms::methods::{Every, Never};

    /// An observer that ignores everything.
    struct Quiet;
    impl Observer for Quiet {}

    fn point(env_steps: usize) -> EvalPoint {
        EvalPoint { env_steps, mean_return: 1.0, episode_returns: vec![1.0], episode_lengths: vec![10] }
    }

    #[test]
    fn an_evaluation_pauses_the_next_step_once_and_only_when_enabled() {
        for enabled in [false, true] {
            let taps = EvaluationTaps::new(enabled);
            let (mut observer, mut pause) = (Tapped::new(Quiet, &taps), Tapped::new(Never, &taps));
            assert!(!pause.now(5));
            observer.evaluation(&point(5));
            assert_eq!(pause.now(5), enabled);
            assert_eq!(taps.take().map(|p| p.env_steps), enabled.then_some(5));
            assert!(!pause.now(5), "taken: the run goes on");
        }
    }

    #[test]
    fn the_inner_schedule_is_asked_at_every_step_and_its_pauses_are_told_apart() {
        let taps = EvaluationTaps::new(true);
        let mut pause = Tapped::new(Every::new(10, 0), &taps);
        let due: Vec<usize> = (0..=30).filter(|&s| pause.now(s)).collect();
        assert_eq!(due, [10, 20, 30]);
        Tapped::new(Quiet, &taps).evaluation(&point(31));
        assert!(pause.now(31) && !pause.inner_due);
    }
}
