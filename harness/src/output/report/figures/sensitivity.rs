//! A sweep's sensitivity figure: per task, the mean over runs of each run's max average
//! return (the paper's per-run statistic) against one swept value, with a 95% bootstrap
//! interval of the mean over runs, one line per setting of the other swept keys. The swept
//! values are evenly spaced in sweep order (sweeps are usually log-spaced; the tick labels
//! give the values).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::aggregate::Interval;
use super::super::style::colour;
use super::{
    COLUMN_INCHES, Figure, FigureError, LegendEntry, Swatch, TEXT_INCHES, draw_legend, font, legend_height,
    pixels, plot_error, row_label, text_px, title_px,
};

/// One line: a setting of the other swept keys, with a point per swept value (`None` where
/// that configuration has no complete run).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<Option<Interval>>,
}

/// The figure of one swept key.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// The swept key, dotted (`c2hrl.selection.mu`).
    pub key: String,
    /// Its values, in sweep order.
    pub values: Vec<String>,
    /// Per task, its lines.
    pub tasks: Vec<(String, Vec<Series>)>,
}

impl Sensitivity {
    fn columns(&self) -> usize {
        self.tasks.len().clamp(1, 3)
    }

    fn legend(&self) -> Vec<LegendEntry> {
        let mut entries: Vec<LegendEntry> = Vec::new();
        for series in self.tasks.iter().flat_map(|(_, s)| s) {
            if !entries.iter().any(|e| e.label == series.label) {
                entries.push(LegendEntry {
                    colour_of: series.label.clone(),
                    label: series.label.clone(),
                    swatch: Swatch::Line,
                });
            }
        }
        entries
    }

    fn draw_task<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        task: &str,
        lines: &[Series],
    ) -> Result<(), FigureError> {
        let px = text_px();
        let intervals = lines.iter().flat_map(|s| s.points.iter().flatten());
        let (lo, hi) = intervals
            .filter(|i| i.low.is_finite() && i.high.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| (lo.min(i.low), hi.max(i.high)));
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let margin = ((hi - lo) * 0.1).max(1.0);
        let n = self.values.len();
        let mut chart = ChartBuilder::on(area)
            .caption(task, font(title_px()))
            .margin(px / 2)
            .margin_right(px)
            .x_label_area_size(px * 3)
            .y_label_area_size(px * 4)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, (lo - margin)..(hi + margin))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 1)
            .x_label_formatter(&|x| row_label(&self.values, *x))
            .y_labels(5)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .x_desc(self.key.as_str())
            .y_desc("max average return")
            .label_style(font(px))
            .axis_desc_style(font(px))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_error)?;
        for series in lines {
            let c = colour(&series.label);
            let points: Vec<(f64, &Interval)> = series
                .points
                .iter()
                .enumerate()
                .filter_map(|(x, p)| p.as_ref().map(|p| (x as f64, p)))
                .collect();
            // Lines join neighbouring values only: a missing configuration leaves a gap.
            for pair in points.windows(2).filter(|w| w[1].0 - w[0].0 == 1.0) {
                let segment = [(pair[0].0, pair[0].1.point), (pair[1].0, pair[1].1.point)];
                chart
                    .draw_series(std::iter::once(PathElement::new(segment, c.stroke_width(3))))
                    .map_err(plot_error)?;
            }
            for (x, p) in &points {
                let cap = 0.08;
                let bar = [(*x, p.low), (*x, p.high)];
                chart
                    .draw_series(std::iter::once(PathElement::new(bar, c.stroke_width(2))))
                    .map_err(plot_error)?;
                for y in [p.low, p.high] {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            [(x - cap, y), (x + cap, y)],
                            c.stroke_width(2),
                        )))
                        .map_err(plot_error)?;
                }
                chart
                    .draw_series(std::iter::once(Circle::new((*x, p.point), px as i32 / 4, c.filled())))
                    .map_err(plot_error)?;
            }
        }
        Ok(())
    }
}

impl Figure for Sensitivity {
    fn size(&self) -> (u32, u32) {
        let columns = self.columns();
        let rows = self.tasks.len().div_ceil(columns).max(1) as u32;
        let width = if columns == 1 { pixels(COLUMN_INCHES) } else { pixels(TEXT_INCHES) };
        (width, title_px() * 2 + rows * pixels(2.2) + legend_height(&self.legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (width, height) = root.dim_in_pixel();
        let legend = self.legend();
        let (title, rest) = root.split_vertically(title_px() * 2);
        title
            .draw(&Text::new(
                format!("Sensitivity to {} (mean over runs, 95% CI)", self.key),
                (text_px() as i32 / 2, title_px() as i32 / 3),
                font(title_px()),
            ))
            .map_err(plot_error)?;
        let (plots, legend_area) =
            rest.split_vertically(height - title_px() * 2 - legend_height(&legend, width));
        let columns = self.columns();
        let rows = self.tasks.len().div_ceil(columns).max(1);
        let panels = plots.split_evenly((rows, columns));
        for ((task, lines), area) in self.tasks.iter().zip(&panels) {
            self.draw_task(area, task, lines)?;
        }
        draw_legend(&legend_area, &legend)
    }
}
