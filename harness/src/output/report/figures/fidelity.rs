//! The fidelity report's figure: for each configuration and task, ours minus the reference
//! on the protocol's primary statistic (the mean return over the last 10% of the budget), in
//! percent of the reference's mean so that tasks of different return scales share one axis:
//! the 90% interval (TOST's) thick, the 95% interval thin, the equivalence margin shaded, and
//! beside each row its seeds on each side and its verdict (the table's, Holm-adjusted across
//! the rows; the intervals drawn are unadjusted).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::super::aggregate::Interval;
use super::super::style::colour;
use super::aggregates::{label_width, range};
use super::{Figure, FigureError, TEXT_INCHES, font, pixels, plot_error, row_label, text_px, title_px};

/// One row: its label, the name it is coloured by, both intervals in percent, and the text
/// beside it (n and verdict).
#[derive(Debug, Clone, PartialEq)]
pub struct DifferenceRow {
    pub label: String,
    pub colour_of: String,
    /// The 90% interval (its point is the difference).
    pub percent90: Interval,
    pub percent95: Interval,
    pub note: String,
}

/// Every row with a test, top to bottom in the table's order, and the margin in percent.
#[derive(Debug, Clone, PartialEq)]
pub struct Differences {
    pub title: String,
    pub x_desc: String,
    pub margin_percent: f64,
    pub rows: Vec<DifferenceRow>,
}

impl DifferenceRow {
    /// The intervals (in returns) as percentages of `reference_mean`; `None` for a reference
    /// mean of 0, which has no percentages.
    #[must_use]
    pub fn new(
        label: String,
        colour_of: String,
        (interval90, interval95): (Interval, Interval),
        reference_mean: f64,
        note: String,
    ) -> Option<Self> {
        (reference_mean.abs() > 0.0).then(|| {
            let percent = |i: Interval| {
                let p = |v: f64| 100.0 * v / reference_mean.abs();
                Interval { point: p(i.point), low: p(i.low), high: p(i.high) }
            };
            Self { label, colour_of, percent90: percent(interval90), percent95: percent(interval95), note }
        })
    }
}

impl Figure for Differences {
    fn size(&self) -> (u32, u32) {
        (pixels(TEXT_INCHES), pixels(1.3) + pixels(0.3) * self.rows.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let px = text_px();
        // The chart counts rows from the bottom; the first row goes on top.
        let labels: Vec<String> = self.rows.iter().rev().map(|r| r.label.clone()).collect();
        let notes_width =
            self.rows.iter().map(|r| r.note.chars().count()).max().unwrap_or(0) as u32 * px * 3 / 5 + px;
        let (plot, notes) = root.split_horizontally(root.dim_in_pixel().0.saturating_sub(notes_width));
        // The margin and the line of no difference are always in view.
        let (lo, hi) = range(self.rows.iter().map(|r| r.percent95));
        let x = (lo.min(-self.margin_percent * 1.3), hi.max(self.margin_percent * 1.3));
        let n = self.rows.len() as f64;
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, font(title_px()))
            .margin(px / 2)
            .x_label_area_size(px * 3)
            .y_label_area_size(label_width(&labels))
            .build_cartesian_2d(x.0..x.1, -0.5..n - 0.5)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(7)
            .y_labels(self.rows.len())
            .y_label_formatter(&|y| row_label(&labels, *y))
            .x_label_formatter(&|v| format!("{v:.0}%"))
            .x_desc(self.x_desc.as_str())
            .label_style(font(px))
            .axis_desc_style(font(px))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_error)?;
        let m = self.margin_percent;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(-m, -0.5), (m, n - 0.5)],
                BLACK.mix(0.08).filled(),
            )))
            .map_err(plot_error)?;
        for edge in [-m, m] {
            chart
                .draw_series(DashedLineSeries::new(
                    [(edge, -0.5), (edge, n - 0.5)],
                    8,
                    6,
                    BLACK.mix(0.6).stroke_width(2),
                ))
                .map_err(plot_error)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(0.0, -0.5), (0.0, n - 0.5)],
                BLACK.stroke_width(2),
            )))
            .map_err(plot_error)?;
        for (k, row) in self.rows.iter().rev().enumerate() {
            let (y, c) = (k as f64, colour(&row.colour_of));
            let (i90, i95) = (row.percent90, row.percent95);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(i95.low, y), (i95.high, y)],
                    c.stroke_width(3),
                )))
                .map_err(plot_error)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(i90.low, y - 0.22), (i90.high, y + 0.22)],
                    c.filled(),
                )))
                .map_err(plot_error)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(i90.point, y - 0.36), (i90.point, y + 0.36)],
                    BLACK.stroke_width(3),
                )))
                .map_err(plot_error)?;
        }
        // Each row's note at its row's height, in the column to the right of the plot.
        let (top, bottom) = (chart.backend_coord(&(x.0, n - 0.5)).1, chart.backend_coord(&(x.0, -0.5)).1);
        let style = font(px).pos(Pos::new(HPos::Left, VPos::Center));
        for (k, row) in self.rows.iter().enumerate() {
            let y = top + (f64::from(bottom - top) * (k as f64 + 0.5) / n) as i32;
            notes
                .draw(&Text::new(row.note.clone(), (px as i32 / 2, y), style.clone()))
                .map_err(plot_error)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intervals(point: f64, half90: f64, half95: f64) -> (Interval, Interval) {
        (
            Interval { point, low: point - half90, high: point + half90 },
            Interval { point, low: point - half95, high: point + half95 },
        )
    }

    #[test]
    fn a_difference_is_a_share_of_the_reference_s_mean() {
        let row = DifferenceRow::new(
            "hopper td3".into(),
            "td3".into(),
            intervals(-137.0, 400.0, 496.0),
            827.0,
            String::new(),
        )
        .unwrap();
        assert!((row.percent90.point - -16.565_900_846_432_89).abs() < 1e-9, "{:?}", row.percent90);
        assert!(row.percent95.low < row.percent90.low && row.percent90.high < row.percent95.high);
        assert!(
            DifferenceRow::new("x".into(), "td3".into(), intervals(1.0, 1.0, 2.0), 0.0, String::new())
                .is_none()
        );
    }

    #[test]
    fn the_figure_draws_to_both_backends() {
        let rows = vec![
            DifferenceRow::new(
                "hopper td3".into(),
                "td3".into(),
                intervals(-1.0, 1.0, 1.5),
                4.0,
                "n 10 vs 10 · undecided".into(),
            )
            .unwrap(),
            DifferenceRow::new(
                "walker2d sac".into(),
                "sac".into(),
                intervals(3.0, 0.5, 1.0),
                4.0,
                "n 10 vs 10 · different".into(),
            )
            .unwrap(),
        ];
        let figure = Differences {
            title: "ours − reference".into(),
            x_desc: "ours − reference, % of the reference's mean".into(),
            margin_percent: 15.0,
            rows,
        };
        let dir = std::env::temp_dir().join(format!("c2hrl-fidelity-figure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let [png, svg] = super::super::render(&dir.join("differences"), &figure).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1_000);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("walker2d sac") && text.contains("hopper td3"), "row labels drawn");
        assert!(
            text.contains("n 10 vs 10 · different") && text.contains("% of the reference"),
            "notes and axis label drawn"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
