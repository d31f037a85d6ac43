//! Figures 3 and 4 (training curves: mean over seeds ± 1 std band, §9) and Table 3's picture
//! (which agent C2HRL ran at each point of each run), as PNG with plotters. Text is drawn with
//! the DejaVu Sans font compiled into the binary, so figures render the same on a machine
//! without system fonts.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::runs::{Iteration, Runs};
use super::stats::{mean, on_grid, std_ddof0};
use super::style::{colour, display_name};

/// DejaVu Sans (licence in harness/assets/fonts/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Width and height of every figure, in pixels.
pub const SIZE: (u32, u32) = (960, 600);

fn register_font_once() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file compiled in; failing here is a build defect.
        register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font does not load"));
    });
}

/// An axis label for a number of environment steps: 500, 2.5k, 40k, 1M.
#[must_use]
pub fn steps_label(x: f64) -> String {
    let trim = |v: f64| format!("{v:.1}").trim_end_matches('0').trim_end_matches('.').to_owned();
    match x.abs() {
        a if a >= 1e6 => format!("{}M", trim(x / 1e6)),
        a if a >= 1e3 => format!("{}k", trim(x / 1e3)),
        _ => trim(x),
    }
}

fn plot_error(e: impl std::fmt::Display) -> String {
    format!("cannot draw figure: {e}")
}

type Chart<'a> = ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the legend at `position` and writes the file.
fn finish<'a>(
    mut chart: Chart<'a>,
    root: &DrawingArea<BitMapBackend<'a>, Shift>,
    position: SeriesLabelPosition,
) -> Result<bool, String> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FAMILY, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    root.present().map_err(plot_error)?;
    Ok(true)
}

/// One method's mean curve and band on a grid.
struct Band {
    method: String,
    points: Vec<(f64, f64, f64)>,
}

/// The grid of a figure: every multiple of `freq` from 0 to `total`.
fn grid(total: usize, freq: usize) -> Vec<usize> {
    (0..=total / freq.max(1)).map(|k| k * freq.max(1)).collect()
}

fn bands(runs: &Runs, task: &str, methods: &[&str], grid: &[usize]) -> Vec<Band> {
    methods
        .iter()
        .filter_map(|method| {
            let curves: Vec<Vec<Option<f64>>> =
                runs.of(task, method).map(|(_, c)| on_grid(c, grid)).collect();
            if curves.is_empty() {
                return None;
            }
            let points = grid
                .iter()
                .enumerate()
                .filter_map(|(i, &x)| {
                    let values: Vec<f64> = curves.iter().filter_map(|c| c[i]).collect();
                    (values.len() == curves.len()).then(|| (x as f64, mean(&values), std_ddof0(&values)))
                })
                .collect();
            Some(Band { method: (*method).to_owned(), points })
        })
        .collect()
}

/// Training curves of `methods` on `task`: mean over seeds of the step-function curves on the
/// evaluation grid, ±1 std (ddof 0) shaded. Returns `false` (and draws nothing) if no method
/// has a complete run on `task`.
pub fn training_curves(
    path: &Path,
    runs: &Runs,
    task: &str,
    methods: &[&str],
    (total_steps, freq_steps): (usize, usize),
    subtitle: &str,
) -> Result<bool, String> {
    register_font_once();
    let bands = bands(runs, task, methods, &grid(total_steps, freq_steps));
    if bands.iter().all(|b| b.points.is_empty()) {
        return Ok(false);
    }
    let (lo, hi) = bands
        .iter()
        .flat_map(|b| b.points.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1 - p.2), hi.max(p.1 + p.2)));
    let margin = ((hi - lo) * 0.05).max(1.0);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{task}: evaluation return ({subtitle})"), (FAMILY, 24))
        .margin(16)
        .margin_right(32)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..total_steps as f64, (lo - margin)..(hi + margin))
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("environment steps")
        .x_label_formatter(&|x| steps_label(*x))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .y_desc("average return (mean ± std over seeds)")
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()
        .map_err(plot_error)?;
    for band in &bands {
        let c = colour(&band.method);
        let upper = band.points.iter().map(|p| (p.0, p.1 + p.2));
        let lower = band.points.iter().rev().map(|p| (p.0, p.1 - p.2));
        chart
            .draw_series(std::iter::once(Polygon::new(upper.chain(lower).collect::<Vec<_>>(), c.mix(0.18))))
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(band.points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))
            .map_err(plot_error)?
            .label(display_name(&band.method))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    finish(chart, &root, SeriesLabelPosition::UpperLeft)
}

/// Table 3 as a picture: one row per C2HRL run of `task`, each iteration a bar coloured by
/// the agent that ran it, over the run's environment steps. `false` if there is no run.
pub fn selection_timeline(path: &Path, runs: &Runs, task: &str, total_steps: usize) -> Result<bool, String> {
    register_font_once();
    let logs: Vec<(u64, &Vec<Iteration>)> = runs
        .selections
        .iter()
        .filter(|(key, _)| key.is(task, "c2hrl"))
        .map(|(key, log)| (key.seed, log))
        .collect();
    if logs.is_empty() {
        return Ok(false);
    }
    let end = logs
        .iter()
        .flat_map(|(_, l)| l.iter().map(|i| i.total_steps))
        .max()
        .unwrap_or(0)
        .max(total_steps as u64);
    let root = BitMapBackend::new(path, (SIZE.0, 160 + 48 * logs.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{task}: the agent C2HRL ran, per iteration"), (FAMILY, 22))
        .margin(16)
        .margin_right(32)
        .x_label_area_size(44)
        .y_label_area_size(72)
        // Row i is centred on y = i, so that its label sits on an integer tick.
        .build_cartesian_2d(0.0..end as f64, -0.5..logs.len() as f64 - 0.5)
        .map_err(plot_error)?;
    let seeds: Vec<u64> = logs.iter().map(|(s, _)| *s).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(logs.len())
        .y_label_formatter(&|y| {
            let row = y.round();
            if (y - row).abs() < 1e-6 && row >= 0.0 {
                seeds.get(row as usize).map_or_else(String::new, |s| format!("seed {s}"))
            } else {
                String::new()
            }
        })
        .x_desc("environment steps")
        .x_label_formatter(&|x| steps_label(*x))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()
        .map_err(plot_error)?;
    for (row, (_, log)) in logs.iter().enumerate() {
        let y = row as f64;
        chart
            .draw_series(log.iter().map(|it| {
                let start = it.total_steps.saturating_sub(it.steps) as f64;
                Rectangle::new(
                    [(start, y - 0.35), (it.total_steps as f64, y + 0.35)],
                    colour(&it.agent_name).filled(),
                )
            }))
            .map_err(plot_error)?;
    }
    for agent in super::tables::POOL {
        let c = colour(agent);
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(plot_error)?
            .label(display_name(agent))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
    }
    finish(chart, &root, SeriesLabelPosition::UpperRight)
}
