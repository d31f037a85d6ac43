//! The fidelity report's figure: for each configuration and task, our max ≤ budget minus the
//! reference's, with the 95% confidence interval Welch's test implies, in percent of the
//! reference's mean so that tasks of different return scales share one axis. An interval
//! that crosses the line at 0 is the table's "consistent".

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::aggregate::Interval;
use super::aggregates::{interval_rows, label_width, range};
use super::{Figure, FigureError, TEXT_INCHES, pixels};

/// One row: its label, the name it is coloured by, and the difference in percent.
#[derive(Debug, Clone, PartialEq)]
pub struct DifferenceRow {
    pub label: String,
    pub colour_of: String,
    pub percent: Interval,
}

/// Every row with a test, top to bottom in the table's order.
#[derive(Debug, Clone, PartialEq)]
pub struct Differences {
    pub title: String,
    pub rows: Vec<DifferenceRow>,
}

impl DifferenceRow {
    /// `difference` (in returns) as a percentage of `reference_mean`; `None` for a reference
    /// mean of 0, which has no percentages.
    #[must_use]
    pub fn new(label: String, colour_of: String, difference: Interval, reference_mean: f64) -> Option<Self> {
        (reference_mean.abs() > 0.0).then(|| {
            let percent = |v: f64| 100.0 * v / reference_mean.abs();
            Self {
                label,
                colour_of,
                percent: Interval {
                    point: percent(difference.point),
                    low: percent(difference.low),
                    high: percent(difference.high),
                },
            }
        })
    }
}

impl Figure for Differences {
    fn size(&self) -> (u32, u32) {
        (pixels(TEXT_INCHES), pixels(1.0) + pixels(0.3) * self.rows.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        // The chart counts rows from the bottom; the first row goes on top.
        let labels: Vec<String> = self.rows.iter().rev().map(|r| r.label.clone()).collect();
        let rows: Vec<(String, Interval)> =
            self.rows.iter().rev().map(|r| (r.colour_of.clone(), r.percent)).collect();
        // The line of no difference is always in view.
        let (lo, hi) = range(rows.iter().map(|r| r.1));
        let x = (lo.min(-5.0), hi.max(5.0));
        interval_rows(root, &self.title, &labels, &rows, x, Some(0.0), label_width(&labels))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_difference_is_a_share_of_the_reference_s_mean() {
        let difference = Interval { point: -137.0, low: -633.0, high: 359.0 };
        let row = DifferenceRow::new("hopper td3".into(), "td3".into(), difference, 827.0).unwrap();
        assert!((row.percent.point - -16.565_900_846_432_89).abs() < 1e-9, "{:?}", row.percent);
        assert!(row.percent.low < 0.0 && row.percent.high > 0.0);
        assert!(DifferenceRow::new("x".into(), "td3".into(), difference, 0.0).is_none());
    }

    #[test]
    fn the_figure_draws_to_both_backends() {
        let rows = vec![
            DifferenceRow::new(
                "hopper td3".into(),
                "td3".into(),
                Interval { point: -1.0, low: -2.0, high: 0.5 },
                4.0,
            )
            .unwrap(),
            DifferenceRow::new(
                "walker2d sac".into(),
                "sac".into(),
                Interval { point: 3.0, low: 2.0, high: 4.0 },
                4.0,
            )
            .unwrap(),
        ];
        let figure = Differences { title: "ours − reference".into(), rows };
        let dir = std::env::temp_dir().join(format!("c2hrl-fidelity-figure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let [png, svg] = super::super::render(&dir.join("differences"), &figure).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1_000);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("walker2d sac") && text.contains("hopper td3"), "row labels drawn");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
