//! Table 3 as a picture: one row per run of each C2HRL variant on a task (C2HRL and its
//! ablations, whose selection rule is what they change), each iteration a bar coloured by the
//! agent that ran it, over the same environment-step axis as the training curves. The forced
//! phase (each agent run once before UCB chooses, Algorithm 1) is drawn lighter with an
//! outline, and the budget as a dashed line (an iteration finishes its episode, so the last
//! may pass it).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::runs::{Iteration, Runs};
use super::super::style::{colour, display_name};
use super::super::table3::POOL;
use super::{
    Figure, FigureError, LegendEntry, Swatch, TEXT_INCHES, draw_legend, font, legend_height, pixels,
    plot_error, row_label, steps_label, text_px, title_px,
};

/// The C2HRL-family runs of one task.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    pub task: String,
    /// (variant, seed, log), variants in the experiment's order, then seeds.
    pub rows: Vec<(String, u64, Vec<Iteration>)>,
    pub x_end: f64,
    /// The runs' budget in environment steps.
    pub budget: f64,
}

impl Timeline {
    /// The runs on `task` of `methods`, configurations of C2HRL or its ablations (`None` if
    /// there are none).
    #[must_use]
    pub fn of(runs: &Runs, task: &str, methods: &[&str], budget: f64) -> Option<Self> {
        let rows: Vec<(String, u64, Vec<Iteration>)> = methods
            .iter()
            .flat_map(|m| {
                runs.selections
                    .iter()
                    .filter(move |(k, _)| k.is(task, m))
                    .map(|(k, log)| (k.variant.clone(), k.seed, log.clone()))
            })
            .collect();
        (!rows.is_empty()).then(|| Self { task: task.to_owned(), rows, x_end: budget, budget })
    }

    /// The last step any iteration reached (it may pass the budget: an iteration finishes
    /// its episode, D-3).
    #[must_use]
    pub fn last_step(&self) -> f64 {
        self.rows.iter().flat_map(|(_, _, l)| l.iter().map(|i| i.total_steps)).max().unwrap_or(0) as f64
    }

    fn legend() -> Vec<LegendEntry> {
        POOL.iter()
            .map(|a| LegendEntry { colour_of: (*a).into(), label: display_name(a), swatch: Swatch::Block })
            .collect()
    }

    fn plot_height(&self) -> u32 {
        pixels(0.9) + pixels(0.3) * self.rows.len() as u32
    }
}

impl Figure for Timeline {
    fn size(&self) -> (u32, u32) {
        let width = pixels(TEXT_INCHES);
        (width, self.plot_height() + legend_height(&Self::legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (area, legend) = root.split_vertically(self.plot_height());
        let px = text_px();
        let labels: Vec<String> =
            self.rows.iter().map(|(m, s, _)| format!("{} seed {s}", display_name(m))).collect();
        let widest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32;
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!(
                    "{}: the agent each iteration ran (forced phase pale, outlined; dashed: budget)",
                    self.task
                ),
                font(title_px()),
            )
            .margin(px / 2)
            .margin_right(px)
            .x_label_area_size(px * 3)
            .y_label_area_size(widest * px * 3 / 5 + px)
            // Row i is centred on y = i, so that its label sits on an integer tick.
            .build_cartesian_2d(0.0..self.x_end.max(self.last_step()), -0.5..self.rows.len() as f64 - 0.5)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(8)
            .y_labels(self.rows.len())
            .y_label_formatter(&|y| row_label(&labels, *y))
            .x_desc("environment steps")
            .x_label_formatter(&|x| steps_label(*x))
            .label_style(font(px))
            .axis_desc_style(font(px))
            .draw()
            .map_err(plot_error)?;
        for (row, (_, _, log)) in self.rows.iter().enumerate() {
            let y = row as f64;
            let bar = |it: &Iteration| {
                let start = it.total_steps.saturating_sub(it.steps) as f64;
                [(start, y - 0.35), (it.total_steps as f64, y + 0.35)]
            };
            chart
                .draw_series(log.iter().map(|it| {
                    let c = colour(&it.agent_name);
                    Rectangle::new(bar(it), if it.forced { c.mix(0.4).filled() } else { c.filled() })
                }))
                .map_err(plot_error)?;
            chart
                .draw_series(
                    log.iter()
                        .filter(|it| it.forced)
                        .map(|it| Rectangle::new(bar(it), BLACK.stroke_width(2))),
                )
                .map_err(plot_error)?;
        }
        let top = self.rows.len() as f64 - 0.5;
        chart
            .draw_series(DashedLineSeries::new(
                [(self.budget, -0.5), (self.budget, top)],
                10,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(plot_error)?;
        draw_legend(&legend, &Self::legend())
    }
}
