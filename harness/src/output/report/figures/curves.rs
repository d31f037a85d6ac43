//! Figures 3 and 4 of the paper: per task, each method's evaluation return over environment
//! steps, the mean over runs with a 95% bootstrap interval of the mean shaded (§9 defines
//! the curve; the interval resamples whole runs), thin per-run lines when there are fewer
//! than [`FEW_RUNS`], and the evaluation points marked where they are few enough to read.
//! One figure per task, and the six tasks as one 2×3 panel with a shared legend.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::aggregate::{RESAMPLES, stratified_bootstrap};
use super::super::runs::Runs;
use super::super::stats::{mean, on_grid};
use super::super::style::{colour, display_name};
use super::{
    COLUMN_INCHES, Figure, FigureError, LegendEntry, Swatch, TEXT_INCHES, draw_legend, legend_height, pixels,
    plot_error, point_line, shade, steps_chart, text_px,
};
use algorithms::seeding::stream;

/// Below this many runs, each run is drawn too: an interval of 2–4 runs says little alone.
pub const FEW_RUNS: usize = 5;

/// Evaluation points are marked when a curve has at most this many.
pub const MARKED_POINTS: usize = 30;

/// One method's curves on a task (or a published reference's, drawn dashed).
#[derive(Debug, Clone, PartialEq)]
pub struct MethodCurves {
    pub method: String,
    /// Each run on the grid.
    pub runs: Vec<Vec<Option<f64>>>,
    /// (step, mean, low, high) where every run has a score.
    pub band: Vec<(f64, f64, f64, f64)>,
    /// A published reference's seeds rather than runs of ours.
    pub reference: bool,
}

impl MethodCurves {
    /// The curves of `runs` (each on `grid`) with the mean's 95% bootstrap band over runs;
    /// `None` without runs.
    #[must_use]
    pub fn of(method: &str, runs: Vec<Vec<Option<f64>>>, grid: &[usize], task: &str) -> Option<Self> {
        if runs.is_empty() {
            return None;
        }
        let slices: Vec<&[Option<f64>]> = runs.iter().map(Vec::as_slice).collect();
        let mean_at = |drawn: &[Vec<&[Option<f64>]>]| -> Vec<f64> {
            (0..grid.len())
                .map(|i| {
                    let v: Option<Vec<f64>> = drawn[0].iter().map(|r| r[i]).collect();
                    v.map_or(f64::NAN, |v| mean(&v))
                })
                .collect()
        };
        let mut rng = stream(0, &format!("report/curve-band/{task}/{method}"));
        let intervals = stratified_bootstrap(&[slices], RESAMPLES, &mut rng, mean_at);
        let band = grid
            .iter()
            .zip(intervals)
            .filter(|(_, i)| i.point.is_finite())
            .map(|(&x, i)| (x as f64, i.point, i.low, i.high))
            .collect();
        Some(Self { method: method.to_owned(), runs, band, reference: false })
    }
}

/// Every method's curves on one task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskCurves {
    pub task: String,
    pub grid: Vec<usize>,
    pub methods: Vec<MethodCurves>,
    /// The x-axis runs from 0 to here (shared with the selection timelines).
    pub x_end: f64,
}

/// The grid of a figure: every multiple of `freq` from 0 to `total`.
#[must_use]
pub fn grid(total: usize, freq: usize) -> Vec<usize> {
    (0..=total / freq.max(1)).map(|k| k * freq.max(1)).collect()
}

impl TaskCurves {
    /// The curves of `methods` on `task` (`None` if none has a complete run).
    #[must_use]
    pub fn of(runs: &Runs, task: &str, methods: &[&str], grid: Vec<usize>, x_end: f64) -> Option<Self> {
        let methods: Vec<MethodCurves> = methods
            .iter()
            .filter_map(|method| {
                let curves: Vec<Vec<Option<f64>>> =
                    runs.of(task, method).map(|(_, c)| on_grid(c, &grid)).collect();
                MethodCurves::of(method, curves, &grid, task)
            })
            .collect();
        (!methods.iter().all(|m| m.band.is_empty())).then(|| Self {
            task: task.to_owned(),
            grid,
            methods,
            x_end,
        })
    }

    fn legend(&self) -> Vec<LegendEntry> {
        self.methods
            .iter()
            .map(|m| LegendEntry {
                colour_of: m.method.clone(),
                label: format!("{} (n={})", display_name(&m.method), m.runs.len()),
                swatch: if m.reference { Swatch::Dashed } else { Swatch::Line },
            })
            .collect()
    }

    fn y_range(&self) -> (f64, f64) {
        // A reference's seeds are not drawn one by one, so they do not stretch the axis.
        let values = self.methods.iter().flat_map(|m| {
            let drawn = if m.reference { &[][..] } else { &m.runs[..] };
            m.band.iter().flat_map(|p| [p.2, p.3]).chain(drawn.iter().flatten().flatten().copied())
        });
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let margin = ((hi - lo) * 0.05).max(1.0);
        (lo - margin, hi + margin)
    }

    /// Draws the chart (no legend) into `area`.
    fn draw_chart<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        y_desc: &str,
    ) -> Result<(), FigureError> {
        let px = text_px();
        let mut chart = steps_chart(area, &self.task, self.x_end, self.y_range(), y_desc)?;
        for m in &self.methods {
            let c = colour(&m.method);
            shade(&mut chart, &m.band, c)?;
            if m.reference {
                chart
                    .draw_series(DashedLineSeries::new(
                        m.band.iter().map(|p| (p.0, p.1)),
                        12,
                        8,
                        c.stroke_width(3),
                    ))
                    .map_err(plot_error)?;
                continue;
            }
            if m.runs.len() < FEW_RUNS {
                for run in &m.runs {
                    let points = self.grid.iter().zip(run).filter_map(|(&x, v)| v.map(|v| (x as f64, v)));
                    chart
                        .draw_series(LineSeries::new(points, c.mix(0.6).stroke_width(1)))
                        .map_err(plot_error)?;
                }
            }
            point_line(&mut chart, &m.band, c)?;
            if m.band.len() <= MARKED_POINTS {
                chart
                    .draw_series(m.band.iter().map(|p| Circle::new((p.0, p.1), px as i32 / 6, c.filled())))
                    .map_err(plot_error)?;
            }
        }
        Ok(())
    }
}

impl TaskCurves {
    /// The y-axis: the band is a 95% interval only with [`FEW_RUNS`] runs or more of every
    /// method; with fewer, it is close to the runs' envelope, and the axis says "runs".
    fn y_desc(&self) -> &'static str {
        if self.methods.iter().all(|m| m.runs.len() >= FEW_RUNS) {
            "return (mean, 95% CI)"
        } else {
            "return (mean, runs)"
        }
    }
}

impl Figure for TaskCurves {
    fn size(&self) -> (u32, u32) {
        let width = pixels(COLUMN_INCHES);
        (width, pixels(2.4) + legend_height(&self.legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (chart, legend) = root.split_vertically(pixels(2.4));
        self.draw_chart(&chart, self.y_desc())?;
        draw_legend(&legend, &self.legend())
    }
}

/// Several tasks' curves in a panel, up to three a row, with one legend (the paper's Figure 3).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub tasks: Vec<TaskCurves>,
}

impl Panel {
    fn legend(&self) -> Vec<LegendEntry> {
        // Every method once, in the order of first appearance; n may differ between tasks.
        let mut entries: Vec<LegendEntry> = Vec::new();
        for task in &self.tasks {
            for m in &task.methods {
                if !entries.iter().any(|e| e.colour_of == m.method) {
                    let counts: Vec<usize> = self
                        .tasks
                        .iter()
                        .flat_map(|t| t.methods.iter())
                        .filter(|o| o.method == m.method)
                        .map(|o| o.runs.len())
                        .collect();
                    let (min, max) = (
                        counts.iter().min().copied().unwrap_or(0),
                        counts.iter().max().copied().unwrap_or(0),
                    );
                    let n = if min == max { format!("n={min}") } else { format!("n={min}–{max}") };
                    entries.push(LegendEntry {
                        colour_of: m.method.clone(),
                        label: format!("{} ({n})", display_name(&m.method)),
                        swatch: if m.reference { Swatch::Dashed } else { Swatch::Line },
                    });
                }
            }
        }
        entries
    }

    fn columns(&self) -> usize {
        self.tasks.len().clamp(1, 3)
    }

    fn rows(&self) -> u32 {
        self.tasks.len().div_ceil(self.columns()) as u32
    }
}

impl Figure for Panel {
    fn size(&self) -> (u32, u32) {
        // A third of the text width per task, as in the paper's six-task figure.
        let width = pixels(TEXT_INCHES) * self.columns() as u32 / 3;
        (width, self.rows() * pixels(2.2) + legend_height(&self.legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (plots, legend) = root.split_vertically(self.rows() * pixels(2.2));
        let areas = plots.split_evenly((self.rows() as usize, self.columns()));
        for (i, (task, area)) in self.tasks.iter().zip(&areas).enumerate() {
            task.draw_chart(area, if i % self.columns() == 0 { "return" } else { "" })?;
        }
        draw_legend(&legend, &self.legend())
    }
}
