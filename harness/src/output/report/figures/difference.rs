//! The difference of two methods' mean curves on one task, with a 95% stratified-bootstrap
//! band (each method's runs resampled on their own, whole runs), and the line of no
//! difference: the claims report's evidence for "better at the end" (C3: C2HRL − the paper's
//! best baseline on that task), which the protocol reports and does not test.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::aggregate::{RESAMPLES, stratified_bootstrap};
use super::super::runs::Runs;
use super::super::stats::{mean, on_grid};
use super::super::style::{colour, display_name};
use super::{
    COLUMN_INCHES, Figure, FigureError, LegendEntry, Swatch, draw_legend, legend_height, pixels, plot_error,
    point_line, shade, steps_chart,
};
use algorithms::seeding::stream;

/// `minuend − subtrahend` on one task.
#[derive(Debug, Clone, PartialEq)]
pub struct DifferenceCurve {
    pub task: String,
    pub minuend: String,
    pub subtrahend: String,
    /// Runs of each.
    pub n: (usize, usize),
    /// (step, difference of the means, low, high) where every run of both has a score.
    pub band: Vec<(f64, f64, f64, f64)>,
    pub x_end: f64,
}

impl DifferenceCurve {
    /// The difference on `grid` (`None` if either method has no complete run on `task`).
    #[must_use]
    pub fn of(runs: &Runs, task: &str, (minuend, subtrahend): (&str, &str), grid: &[usize]) -> Option<Self> {
        let curves = |method: &str| -> Vec<Vec<Option<f64>>> {
            runs.of(task, method).map(|(_, c)| on_grid(c, grid)).collect()
        };
        let (a, b) = (curves(minuend), curves(subtrahend));
        if a.is_empty() || b.is_empty() {
            return None;
        }
        let strata = [a.iter().map(Vec::as_slice).collect::<Vec<_>>(), b.iter().map(Vec::as_slice).collect()];
        let difference_at = |drawn: &[Vec<&[Option<f64>]>]| -> Vec<f64> {
            (0..grid.len())
                .map(|i| {
                    let at =
                        |runs: &Vec<&[Option<f64>]>| runs.iter().map(|r| r[i]).collect::<Option<Vec<f64>>>();
                    match (at(&drawn[0]), at(&drawn[1])) {
                        (Some(x), Some(y)) => mean(&x) - mean(&y),
                        _ => f64::NAN,
                    }
                })
                .collect()
        };
        let mut rng = stream(0, &format!("report/difference-band/{task}/{minuend}-{subtrahend}"));
        let band = grid
            .iter()
            .zip(stratified_bootstrap(&strata, RESAMPLES, &mut rng, difference_at))
            .filter(|(_, i)| i.point.is_finite())
            .map(|(&x, i)| (x as f64, i.point, i.low, i.high))
            .collect::<Vec<_>>();
        let x_end = grid.last().map_or(0.0, |&x| x as f64);
        (!band.is_empty()).then(|| Self {
            task: task.to_owned(),
            minuend: minuend.to_owned(),
            subtrahend: subtrahend.to_owned(),
            n: (a.len(), b.len()),
            band,
            x_end,
        })
    }

    fn legend(&self) -> Vec<LegendEntry> {
        vec![LegendEntry {
            colour_of: self.minuend.clone(),
            label: format!(
                "{} (n={}) − {} (n={}), 95% CI",
                display_name(&self.minuend),
                self.n.0,
                display_name(&self.subtrahend),
                self.n.1
            ),
            swatch: Swatch::Line,
        }]
    }

    /// The y-axis, 0 always in view.
    fn y_range(&self) -> (f64, f64) {
        let (lo, hi) = self.band.iter().fold((0.0_f64, 0.0_f64), |(lo, hi), p| (lo.min(p.2), hi.max(p.3)));
        let margin = ((hi - lo) * 0.05).max(1.0);
        (lo - margin, hi + margin)
    }
}

impl Figure for DifferenceCurve {
    fn size(&self) -> (u32, u32) {
        let width = pixels(COLUMN_INCHES);
        (width, pixels(2.4) + legend_height(&self.legend(), width))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (area, legend) = root.split_vertically(pixels(2.4));
        let mut chart =
            steps_chart(&area, &self.task, self.x_end, self.y_range(), "difference of mean returns")?;
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (self.x_end, 0.0)], BLACK.mix(0.6).stroke_width(1)))
            .map_err(plot_error)?;
        let c = colour(&self.minuend);
        shade(&mut chart, &self.band, c)?;
        point_line(&mut chart, &self.band, c)?;
        draw_legend(&legend, &self.legend())
    }
}

#[cfg(test)]
mod tests {
    use algorithms::evaluation::EvalPoint;

    use super::*;
    use crate::output::report::runs::RunKey;

    fn curve(offset: f64) -> Vec<EvalPoint> {
        (0..=4)
            .map(|k| EvalPoint {
                env_steps: k * 1_000,
                mean_return: offset + k as f64 * 100.0,
                episode_returns: vec![],
                episode_lengths: vec![],
            })
            .collect()
    }

    fn runs() -> Runs {
        let mut runs = Runs::default();
        for seed in 0..3_u64 {
            for (variant, offset) in [("c2hrl", 50.0 + seed as f64), ("sac", 0.0)] {
                let key = RunKey { task: "hopper".into(), variant: variant.into(), seed };
                runs.curves.insert(key, curve(offset));
            }
        }
        runs
    }

    /// The difference of the means at each step, and a band around it.
    #[test]
    fn the_curve_is_the_difference_of_the_means_with_its_band() {
        let grid: Vec<usize> = (0..=4).map(|k| k * 1_000).collect();
        let d = DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "sac"), &grid).unwrap();
        assert_eq!(d.n, (3, 3));
        assert_eq!(d.band.len(), 5);
        for &(_, point, low, high) in &d.band {
            assert!((point - 51.0).abs() < 1e-9, "{point}");
            assert!(low <= point && point <= high && high - low <= 2.0 + 1e-9, "{low} {high}");
        }
        assert!(DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "td3"), &grid).is_none());
    }

    #[test]
    fn it_draws() {
        let grid: Vec<usize> = (0..=4).map(|k| k * 1_000).collect();
        let d = DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "sac"), &grid).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let [png, svg] = super::super::render(&dir.path().join("difference"), &d).unwrap();
        assert!(png.exists() && svg.exists());
    }
}
