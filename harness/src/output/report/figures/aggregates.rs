//! rliable's figures (Agarwal et al. 2021) of normalised scores over all tasks: interval
//! estimates of the four aggregates per method, performance profiles (the fraction of runs
//! above each normalised score, with 95% bands), the probability of improvement of each
//! compared pair, and sample-efficiency curves (IQM over environment steps, with bands).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::aggregate::{Interval, Metric};
use super::super::style::{colour, display_name};
use super::{
    COLUMN_INCHES, Figure, FigureError, LegendEntry, Swatch, TEXT_INCHES, draw_legend, font, legend_height,
    pixels, plot_error, row_label, steps_label, text_px, title_px,
};

/// Decimals that tell apart the ticks of an axis spanning `span` with at most five labels:
/// as many as the tick step needs (plotters steps by 1, 2 or 5 × 10^k), no more, so that
/// the labels of a narrow panel do not run into each other ("0.4", not "0.40").
fn decimals(span: f64) -> usize {
    let raw = span.abs() / 5.0;
    if !(raw.is_finite() && raw > 0.0) {
        return 0;
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * magnitude).find(|&s| s >= raw * (1.0 - 1e-9));
    let step = step.unwrap_or(10.0 * magnitude);
    // −log10 of the step, rounded up: 1 → 0, 0.5 → 1, 0.2 → 1, 0.05 → 2.
    (-step.log10()).ceil().max(0.0) as usize
}

/// A value range covering `intervals`, with a margin.
pub(super) fn range(intervals: impl Iterator<Item = Interval>) -> (f64, f64) {
    let (lo, hi) = intervals
        .filter(|i| i.low.is_finite() && i.high.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| (lo.min(i.low), hi.max(i.high)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let margin = ((hi - lo) * 0.1).max(0.02);
    (lo - margin, hi + margin)
}

fn method_entries<'a>(methods: impl Iterator<Item = &'a String>) -> Vec<LegendEntry> {
    methods
        .map(|m| LegendEntry { colour_of: m.clone(), label: display_name(m), swatch: Swatch::Line })
        .collect()
}

/// Whether an interval has no width: every resample gave the same value, so it is drawn
/// as a point, not as a bar that would look like certainty.
fn zero_width(i: Interval, span: f64) -> bool {
    (i.high - i.low).abs() <= 1e-9 * span.abs().max(1e-12)
}

/// Rows of horizontal intervals in `area`, labelled by `labels`, coloured by `colours`, the
/// x-axis described by `x_desc`.
#[allow(clippy::too_many_arguments)] // one chart's parts, each from the caller
pub(super) fn interval_rows<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    labels: &[String],
    rows: &[(String, Interval)],
    x: (f64, f64),
    x_desc: &str,
    reference: Option<f64>,
    label_width: u32,
) -> Result<(), FigureError> {
    let px = text_px();
    let mut chart = ChartBuilder::on(area)
        .caption(title, font(px))
        .margin(px / 2)
        .margin_right(px)
        .x_label_area_size(px * 3)
        .y_label_area_size(label_width)
        .build_cartesian_2d(x.0..x.1, -0.5..rows.len() as f64 - 0.5)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_labels(5)
        .y_labels(rows.len())
        .y_label_formatter(&|y| row_label(labels, *y))
        .x_label_formatter(&|v| format!("{v:.places$}", places = decimals(x.1 - x.0)))
        .x_desc(x_desc)
        .label_style(font(px))
        .axis_desc_style(font(px))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_error)?;
    if let Some(r) = reference {
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(r, -0.5), (r, rows.len() as f64 - 0.5)],
                BLACK.mix(0.5).stroke_width(2),
            )))
            .map_err(plot_error)?;
    }
    for (row, (method, i)) in rows.iter().enumerate() {
        let (y, c) = (row as f64, colour(method));
        if zero_width(*i, x.1 - x.0) {
            chart
                .draw_series(std::iter::once(Circle::new((i.point, y), px as i32 / 3, c.filled())))
                .map_err(plot_error)?;
            chart
                .draw_series(std::iter::once(Circle::new((i.point, y), px as i32 / 3, BLACK.stroke_width(2))))
                .map_err(plot_error)?;
            continue;
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(i.low, y - 0.3), (i.high, y + 0.3)],
                c.mix(0.75).filled(),
            )))
            .map_err(plot_error)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(i.point, y - 0.38), (i.point, y + 0.38)],
                BLACK.stroke_width(3),
            )))
            .map_err(plot_error)?;
    }
    Ok(())
}

/// The label column's width for `labels`.
pub(super) fn label_width(labels: &[String]) -> u32 {
    let px = text_px();
    labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32 * px * 3 / 5 + px
}

/// Interval estimates of IQM, mean, median and optimality gap per method (rliable's
/// `plot_interval_estimates`).
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalEstimates {
    pub title: String,
    pub methods: Vec<(String, Vec<(Metric, Interval)>)>,
    /// Each method's runs over all tasks, in `methods`' order (its label says n).
    pub runs: Vec<usize>,
}

impl Figure for IntervalEstimates {
    fn size(&self) -> (u32, u32) {
        (pixels(TEXT_INCHES), pixels(1.2) + pixels(0.35) * self.methods.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (title, body) = root.split_vertically(title_px() * 2);
        title
            .draw(&Text::new(
                self.title.clone(),
                (text_px() as i32 / 2, title_px() as i32 / 3),
                font(title_px()),
            ))
            .map_err(plot_error)?;
        let labels: Vec<String> = self
            .methods
            .iter()
            .enumerate()
            .map(|(k, (m, _))| match self.runs.get(k) {
                Some(n) => format!("{} (n={n})", display_name(m)),
                None => display_name(m),
            })
            .collect();
        let first = label_width(&labels);
        let (width, _) = body.dim_in_pixel();
        let panel = (width - first) / 4;
        let mut rest = body;
        for (k, metric) in Metric::ALL.into_iter().enumerate() {
            let rows: Vec<(String, Interval)> = self
                .methods
                .iter()
                .filter_map(|(m, values)| {
                    values.iter().find(|(x, _)| *x == metric).map(|(_, i)| (m.clone(), *i))
                })
                .collect();
            let x = range(rows.iter().map(|r| r.1));
            let w = if k == 0 { first + panel } else { panel };
            let (area, next) = rest.split_horizontally(w);
            let names: Vec<String> = if k == 0 { labels.clone() } else { vec![String::new(); labels.len()] };
            interval_rows(
                &area,
                metric.name(),
                &names,
                &rows,
                x,
                "normalised score",
                None,
                if k == 0 { first } else { text_px() / 2 },
            )?;
            rest = next;
        }
        Ok(())
    }
}

/// P(X > Y) of each pair, with intervals and the line of no difference at 0.5.
#[derive(Debug, Clone, PartialEq)]
pub struct Improvements {
    pub title: String,
    /// (X, Y, P(X > Y)); coloured by X.
    pub pairs: Vec<(String, String, Interval)>,
}

impl Figure for Improvements {
    fn size(&self) -> (u32, u32) {
        (pixels(COLUMN_INCHES), pixels(1.0) + pixels(0.35) * self.pairs.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let labels: Vec<String> =
            self.pairs.iter().map(|(x, y, _)| format!("{} > {}", display_name(x), display_name(y))).collect();
        let rows: Vec<(String, Interval)> = self.pairs.iter().map(|(x, _, i)| (x.clone(), *i)).collect();
        let (lo, hi) = range(rows.iter().map(|r| r.1));
        let x = (lo.clamp(0.0, 0.45), hi.clamp(0.55, 1.0));
        interval_rows(
            root,
            &self.title,
            &labels,
            &rows,
            x,
            "P(X > Y), 95% CI",
            Some(0.5),
            label_width(&labels),
        )
    }
}

/// Curves with 95% bands per method: a performance profile (x: τ) or a sample-efficiency
/// curve (x: environment steps).
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    /// Whether x counts environment steps (labels 5k, 1M).
    pub steps: bool,
    pub x: Vec<f64>,
    pub methods: Vec<(String, Vec<Interval>)>,
    /// Each method's runs over all tasks, in `methods`' order (its legend entry says n).
    pub runs: Vec<usize>,
}

impl Bands {
    fn legend(&self) -> Vec<LegendEntry> {
        let mut entries = method_entries(self.methods.iter().map(|(m, _)| m));
        for (entry, n) in entries.iter_mut().zip(&self.runs) {
            entry.label = format!("{} (n={n})", entry.label);
        }
        entries
    }
}

impl Figure for Bands {
    fn size(&self) -> (u32, u32) {
        let width = pixels(COLUMN_INCHES);
        (width, pixels(2.4) + legend_height(&self.legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (area, legend) = root.split_vertically(pixels(2.4));
        let px = text_px();
        let (lo, hi) = range(self.methods.iter().flat_map(|(_, v)| v.iter().copied()));
        let x_end = self.x.last().copied().unwrap_or(1.0);
        let mut chart = ChartBuilder::on(&area)
            .caption(&self.title, font(title_px()))
            .margin(px / 2)
            .margin_right(px)
            .x_label_area_size(px * 2)
            .y_label_area_size(px * 4)
            .build_cartesian_2d(self.x.first().copied().unwrap_or(0.0)..x_end, lo..hi)
            .map_err(plot_error)?;
        let steps = self.steps;
        let (x_places, y_places) =
            (decimals(x_end - self.x.first().copied().unwrap_or(0.0)), decimals(hi - lo));
        chart
            .configure_mesh()
            .x_labels(5)
            .y_labels(5)
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .x_label_formatter(&|x| if steps { steps_label(*x) } else { format!("{x:.x_places$}") })
            .y_label_formatter(&|y| format!("{y:.y_places$}"))
            .label_style(font(px))
            .axis_desc_style(font(px))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_error)?;
        for (method, values) in &self.methods {
            let c = colour(method);
            let points: Vec<(f64, Interval)> = self
                .x
                .iter()
                .copied()
                .zip(values.iter().copied())
                .filter(|(_, i)| i.point.is_finite())
                .collect();
            let upper = points.iter().map(|(x, i)| (*x, i.high));
            let lower = points.iter().rev().map(|(x, i)| (*x, i.low));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    c.mix(0.2),
                )))
                .map_err(plot_error)?;
            chart
                .draw_series(LineSeries::new(points.iter().map(|(x, i)| (*x, i.point)), c.stroke_width(3)))
                .map_err(plot_error)?;
        }
        draw_legend(&legend, &self.legend())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn tick_labels_carry_the_decimals_their_step_needs() {
        // A span of 0.45 over five labels steps by 0.1: one decimal.
        assert_eq!(super::decimals(0.45), 1);
        assert_eq!(super::decimals(0.2), 2, "steps of 0.05");
        assert_eq!(super::decimals(3.0), 0, "steps of 1");
        assert_eq!(super::decimals(2.0), 1, "steps of 0.5");
        assert_eq!(super::decimals(300_000.0), 0);
        assert_eq!(super::decimals(0.0), 0);
    }
}
