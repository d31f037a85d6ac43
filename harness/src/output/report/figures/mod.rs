//! The report's figures, each drawn once for two backends: PNG (README, slides) and SVG
//! (papers; vector, scales without loss). Sizes are physical: a figure is laid out for the
//! width it takes in a two-column paper at [`DPI`] (a column, 3.3 in, or the text width, 7 in)
//! and no text is smaller than 10 pt there. Text is drawn with the DejaVu Sans font compiled
//! into the binary, so figures render the same on a machine without system fonts.
//!
//! - `curves`: Figures 3 and 4 of the paper (training curves per task, and the 2×3 panel);
//! - `selection`: Table 3's picture, the agent each C2HRL run ran at each point;
//! - `sensitivity`: a sweep's score against each swept value;
//! - `fidelity`: our score minus a published reference's, with its interval, per configuration;
//! - `aggregates`: rliable's figures (interval estimates, performance profiles,
//!   probability of improvement, sample-efficiency curves).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::style::colour;

pub mod aggregates;
pub mod curves;
pub mod difference;
pub mod fidelity;
pub mod selection;
pub mod sensitivity;

/// DejaVu Sans (licence in harness/assets/fonts/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Pixels per inch of the PNGs (and the scale the SVGs are laid out at).
pub const DPI: f64 = 200.0;
/// A column of a two-column paper, and its text width, in inches.
pub const COLUMN_INCHES: f64 = 3.3;
pub const TEXT_INCHES: f64 = 7.0;

/// A length in pixels of `inches`.
#[must_use]
pub fn pixels(inches: f64) -> u32 {
    (inches * DPI).round() as u32
}

/// The pixel size of a font of `points` (1 pt = 1/72 in).
#[must_use]
pub fn font_px(points: f64) -> u32 {
    (points * DPI / 72.0).round() as u32
}

/// Every text of a figure: 10 pt (labels, ticks, legends), 11 pt (titles).
pub(super) fn text_px() -> u32 {
    font_px(10.0)
}
pub(super) fn title_px() -> u32 {
    font_px(11.0)
}

pub(super) fn font(px: u32) -> TextStyle<'static> {
    (FAMILY, px).into_font().into()
}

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

/// The label of row `y` of a chart whose rows are centred on the integers 0, 1, …: blank
/// between rows, where plotters also asks for labels.
pub(super) fn row_label(labels: &[String], y: f64) -> String {
    let row = y.round();
    if (y - row).abs() < 1e-6 && row >= 0.0 {
        labels.get(row as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// A figure that could not be drawn or written, in its backend's words (the backends'
/// error types are their own, generic in the drawing code).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot draw figure: {message}")]
pub struct FigureError {
    pub message: String,
}

pub(super) fn plot_error(e: impl std::fmt::Display) -> FigureError {
    FigureError { message: e.to_string() }
}

/// The chart of every curve over environment steps: titled, x from 0 to `x_end`, y in
/// `lo..hi`, its mesh drawn.
pub(super) fn steps_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x_end: f64,
    (lo, hi): (f64, f64),
    y_desc: &str,
) -> Result<StepsChart<'a, DB>, FigureError> {
    let px = text_px();
    let mut chart = ChartBuilder::on(area)
        .caption(title, font(title_px()))
        .margin(px / 2)
        .margin_right(px)
        .x_label_area_size(px * 2)
        .y_label_area_size(px * 3 + if y_desc.is_empty() { 0 } else { px })
        .build_cartesian_2d(0.0..x_end, lo..hi)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_labels(5)
        .y_labels(5)
        .x_desc("environment steps")
        .y_desc(y_desc)
        .x_label_formatter(&|x| steps_label(*x))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(font(px))
        .axis_desc_style(font(px))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// A chart of [`steps_chart`].
pub(super) type StepsChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A band's interval shaded: `band` is (x, point, low, high).
pub(super) fn shade<DB: DrawingBackend>(
    chart: &mut StepsChart<'_, DB>,
    band: &[(f64, f64, f64, f64)],
    c: RGBColor,
) -> Result<(), FigureError> {
    let upper = band.iter().map(|p| (p.0, p.3));
    let lower = band.iter().rev().map(|p| (p.0, p.2));
    chart
        .draw_series(std::iter::once(Polygon::new(upper.chain(lower).collect::<Vec<_>>(), c.mix(0.2))))
        .map_err(plot_error)?;
    Ok(())
}

/// A band's points as a thick line.
pub(super) fn point_line<DB: DrawingBackend>(
    chart: &mut StepsChart<'_, DB>,
    band: &[(f64, f64, f64, f64)],
    c: RGBColor,
) -> Result<(), FigureError> {
    chart
        .draw_series(LineSeries::new(band.iter().map(|p| (p.0, p.1)), c.stroke_width(3)))
        .map_err(plot_error)?;
    Ok(())
}

/// A figure: its size in pixels and how to draw it on any backend.
pub trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;
}

/// Draws `figure` into `<stem>.png` and `<stem>.svg`; returns both paths.
pub fn render(stem: &Path, figure: &impl Figure) -> Result<[PathBuf; 2], FigureError> {
    register_font_once();
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        figure.draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        figure.draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    Ok([png, svg])
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swatch {
    Line,
    /// A dashed line: a published reference drawn beside our runs.
    Dashed,
    Block,
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub colour_of: String,
    pub label: String,
    pub swatch: Swatch,
}

/// The height a legend of `entries` takes when laid out in rows across `width` pixels.
#[must_use]
pub fn legend_height(entries: &[LegendEntry], width: u32) -> u32 {
    let rows = legend_rows(entries, width).len().max(1) as u32;
    rows * (text_px() * 3 / 2) + text_px() / 2
}

/// Entries per row: as many as fit across `width`.
fn legend_rows(entries: &[LegendEntry], width: u32) -> Vec<Vec<&LegendEntry>> {
    let mut rows: Vec<Vec<&LegendEntry>> = Vec::new();
    let mut used = 0;
    for entry in entries {
        let w = entry_width(entry);
        if rows.is_empty() || used + w > width {
            rows.push(Vec::new());
            used = 0;
        }
        used += w;
        if let Some(row) = rows.last_mut() {
            row.push(entry);
        }
    }
    rows
}

/// An entry's width: swatch, gap, text (about 0.65 em per character in DejaVu Sans), spacing.
fn entry_width(entry: &LegendEntry) -> u32 {
    let px = text_px();
    2 * px + (entry.label.chars().count() as u32 * px * 13) / 20 + px
}

/// Draws a legend, centred, in `area` (outside every plot, so it never hides data).
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> Result<(), FigureError> {
    let (width, _) = area.dim_in_pixel();
    let px = text_px();
    for (r, row) in legend_rows(entries, width).into_iter().enumerate() {
        let total: u32 = row.iter().map(|e| entry_width(e)).sum();
        let mut x = (width.saturating_sub(total) / 2) as i32;
        let y = (px / 2 + r as u32 * px * 3 / 2 + px * 3 / 4) as i32;
        for entry in row {
            let c = colour(&entry.colour_of);
            let swatch = 3 * px as i32 / 2;
            match entry.swatch {
                Swatch::Line => area.draw(&PathElement::new([(x, y), (x + swatch, y)], c.stroke_width(4))),
                Swatch::Dashed => {
                    let dash = swatch / 5;
                    for k in [0, 2, 4] {
                        area.draw(&PathElement::new(
                            [(x + k * dash, y), (x + (k + 1) * dash, y)],
                            c.stroke_width(4),
                        ))
                        .map_err(plot_error)?;
                    }
                    Ok(())
                }
                Swatch::Block => area.draw(&Rectangle::new(
                    [(x, y - px as i32 / 3), (x + swatch, y + px as i32 / 3)],
                    c.filled(),
                )),
            }
            .map_err(plot_error)?;
            let style = font(px).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ));
            area.draw(&Text::new(entry.label.clone(), (x + 2 * px as i32, y), style)).map_err(plot_error)?;
            x += entry_width(entry) as i32;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_physical_and_text_is_at_least_ten_points() {
        assert_eq!(pixels(COLUMN_INCHES), 660);
        assert_eq!(font_px(10.0), 28, "10 pt at 200 dpi");
        assert!(text_px() >= font_px(10.0) && title_px() >= text_px());
        assert_eq!(steps_label(2_500.0), "2.5k");
        assert_eq!(steps_label(1_000_000.0), "1M");
        let entries: Vec<LegendEntry> = (0..4)
            .map(|i| LegendEntry {
                colour_of: "td3".into(),
                label: format!("METHOD{i} (n=5)"),
                swatch: Swatch::Line,
            })
            .collect();
        assert_eq!(legend_rows(&entries, 10_000).len(), 1);
        assert_eq!(legend_rows(&entries, entry_width(&entries[0]) * 2).len(), 2, "two a row");
    }
}
