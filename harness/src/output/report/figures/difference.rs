//! The difference of two methods' mean curves on one task, with a pointwise 95% Welch
//! t-interval at each evaluation step (the interval the claims table gives each comparison,
//! so the band and the table agree), and the line of no difference: the claims report's
//! evidence for "better at the end" (C3: C2HRL − the paper's best baseline on that task),
//! which the protocol reports and does not test. Pointwise: the band holds each step's
//! difference at 95%, not the whole curve at once. A step where either method has fewer than
//! 2 runs, or neither varies, has no interval and is left out.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::inference::welch_of;
use super::super::runs::Runs;
use super::super::stats::{ALPHA, on_grid};
use super::super::style::{colour, display_name};
use super::{
    COLUMN_INCHES, Figure, FigureError, LegendEntry, Swatch, draw_legend, legend_height, pixels, plot_error,
    point_line, shade, steps_chart,
};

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
    /// The difference on `grid`, drawn to `x_end` (`None` if no step has an interval: either
    /// method has fewer than 2 complete runs on `task`).
    #[must_use]
    pub fn of(
        runs: &Runs,
        task: &str,
        (minuend, subtrahend): (&str, &str),
        grid: &[usize],
        x_end: f64,
    ) -> Option<Self> {
        let curves = |method: &str| -> Vec<Vec<Option<f64>>> {
            runs.of(task, method).map(|(_, c)| on_grid(c, grid)).collect()
        };
        let (a, b) = (curves(minuend), curves(subtrahend));
        let at =
            |runs: &[Vec<Option<f64>>], i: usize| runs.iter().map(|r| r[i]).collect::<Option<Vec<f64>>>();
        let band: Vec<(f64, f64, f64, f64)> = grid
            .iter()
            .enumerate()
            .filter_map(|(i, &x)| {
                let test = welch_of(&at(&a, i)?, &at(&b, i)?)?;
                let (low, high) = test.interval(ALPHA);
                Some((x as f64, test.difference, low, high)).filter(|_| low.is_finite() && high.is_finite())
            })
            .collect();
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
                "{} (n={}) − {} (n={}), pointwise Welch 95% CI",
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
            for (variant, offset) in [("c2hrl", 50.0 + seed as f64), ("sac", 10.0 * seed as f64)] {
                let key = RunKey { task: "hopper".into(), variant: variant.into(), seed };
                runs.curves.insert(key, curve(offset));
            }
        }
        runs
    }

    fn grid() -> Vec<usize> {
        (0..=4).map(|k| k * 1_000).collect()
    }

    /// At each step, the difference of the means with Welch's interval: C2HRL's runs at
    /// 50, 51, 52 (+100 per step), SAC's at 0, 10, 20 (the same slope), so the difference is 41
    /// everywhere, with standard error √(1/3 + 100/3) and Welch's degrees of freedom.
    #[test]
    fn the_curve_is_the_difference_of_the_means_with_welch_s_interval() {
        let d = DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "sac"), &grid(), 4_000.0).unwrap();
        assert_eq!(d.n, (3, 3));
        assert_eq!(d.band.len(), 5);
        let (va, vb): (f64, f64) = (1.0 / 3.0, 100.0 / 3.0);
        let df = (va + vb) * (va + vb) / (va * va / 2.0 + vb * vb / 2.0);
        let half = crate::output::report::stats::t_interval(0.0, (va + vb).sqrt(), df, ALPHA).1;
        for &(_, point, low, high) in &d.band {
            assert!((point - 41.0).abs() < 1e-9, "{point}");
            assert!((high - point - half).abs() < 1e-9 && (point - low - half).abs() < 1e-9, "{low} {high}");
        }
        assert!(DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "td3"), &grid(), 4_000.0).is_none());
    }

    /// One run on a side gives no interval, so no curve (today's state of most cells).
    #[test]
    fn a_side_with_one_run_has_no_band() {
        let mut one = runs();
        one.curves.retain(|k, _| k.variant == "c2hrl" || k.seed == 0);
        assert!(DifferenceCurve::of(&one, "hopper", ("c2hrl", "sac"), &grid(), 4_000.0).is_none());
    }

    #[test]
    fn it_draws() {
        let d = DifferenceCurve::of(&runs(), "hopper", ("c2hrl", "sac"), &grid(), 4_000.0).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let [png, svg] = super::super::render(&dir.path().join("difference"), &d).unwrap();
        assert!(png.exists() && svg.exists());
    }
}
