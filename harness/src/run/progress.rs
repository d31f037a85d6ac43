//! Progress bars (indicatif) as an [`Observer`]: environment steps, the latest evaluation
//! return, and the ETA. Drawn only on a terminal; silent in pipes and tests.

use algorithms::evaluation::EvalPoint;
use algorithms::methods::{Observer, Record};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// A progress bar over a run's environment-step budget.
#[derive(Debug)]
pub struct ProgressObserver {
    bar: ProgressBar,
    /// Prefix of printed selection events when several cells run at once.
    label: Option<String>,
}

impl ProgressObserver {
    /// A bar labelled `label` for `total_steps` steps, drawn on stderr.
    #[must_use]
    pub fn new(label: &str, total_steps: usize) -> Self {
        let bar = ProgressBar::new(total_steps as u64);
        let template = "{prefix} [{bar:30}] {pos}/{len} steps {per_sec} · eval {msg} · ETA {eta}";
        let style = ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style.progress_chars("=> "));
        bar.set_prefix(label.to_owned());
        bar.set_message("–");
        Self { bar, label: None }
    }

    /// Draws this bar in `bars` (a grid's), and, if `labelled` (several cells may print at
    /// once), labels printed events with the cell.
    pub fn attach(&mut self, bars: &MultiProgress, labelled: bool) {
        self.bar = bars.add(self.bar.clone());
        self.label = labelled.then(|| self.bar.prefix());
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for ProgressObserver {
    fn evaluation(&mut self, point: &EvalPoint) {
        self.bar.set_message(format!("{:.1}", point.mean_return));
        self.bar.set_position(point.env_steps as u64);
    }

    fn progress(&mut self, env_steps: usize) {
        self.bar.set_position(env_steps as u64);
    }

    /// Prints each C2HRL selection event as it happens (above the bar on a terminal).
    fn record(&mut self, record: Record<'_>) {
        let Record::C2hrlIteration(r) = record else { return };
        let scores: Vec<String> = r.scores.iter().map(|u| format!("{u:.3}")).collect();
        let line = format!(
            "gen {:>3} {:<4}{} {:>6} steps (total {:>8}) fitness {:>9.1} growth ĝ {:>8.4} p {:>7.4} | U [{}] -> next {} | HM {} (+{}), {:.0}% of batches",
            r.generation,
            r.agent_name,
            if r.forced { " forced" } else { "       " },
            r.steps,
            r.total_steps,
            r.fitness,
            r.scaled_growth,
            r.growth,
            scores.join(", "),
            r.chosen,
            r.high_value_len,
            r.admitted_to_high_value,
            100.0 * r.high_value_batch_fraction
        );
        let line = match &self.label {
            Some(label) => format!("{label} | {line}"),
            None => line,
        };
        // A hidden bar (not a terminal) drops `println`; the events must be seen anyway.
        if self.bar.is_hidden() {
            println!("{line}");
        } else {
            self.bar.println(line);
        }
    }
}
