//! An update's matrix products, each timed alone on the networks' kernel: how much of an
//! update's time its products take, and the ratio to GEMM the update would reach if nothing
//! else took any time. A learner's ratio is the product of the two, so this says which one
//! to work on.

use std::collections::BTreeMap;
use std::time::Instant;

use algorithms::nn::product_census::ProductShape;

use super::median;

/// Time each product alone is repeated for, per timing.
const TIMING_SECONDS: f64 = 0.02;
/// Timings per product; their median is kept.
const TIMINGS: usize = 5;

/// One product shape of an update and its rate alone.
#[derive(Debug, Clone, PartialEq)]
pub struct ProductTiming {
    pub shape: ProductShape,
    /// Products of this shape per update (fractional where some are not in every update,
    /// such as TD3's delayed actor step).
    pub per_update: f64,
    /// Its GFLOP/s computed alone, one thread.
    pub gflops: f64,
}

impl ProductTiming {
    /// Seconds this shape's products take per update, at their rate alone.
    #[must_use]
    pub fn seconds_per_update(&self) -> f64 {
        self.per_update * self.shape.flops() / (self.gflops * 1e9)
    }
}

/// An update's products: what they are and how long they take alone.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ProductBreakdown {
    /// Slowest in all first.
    pub products: Vec<ProductTiming>,
}

impl ProductBreakdown {
    /// Times each shape of `counts`, products counted over `updates` updates.
    #[must_use]
    pub fn measure(counts: &BTreeMap<ProductShape, u64>, updates: usize) -> Self {
        let mut products: Vec<ProductTiming> = counts
            .iter()
            .map(|(shape, &count)| ProductTiming {
                shape: *shape,
                per_update: count as f64 / updates as f64,
                gflops: rate_alone(shape),
            })
            .collect();
        products.sort_by(|a, b| b.seconds_per_update().total_cmp(&a.seconds_per_update()));
        Self { products }
    }

    /// Seconds per update in products, each at its rate alone.
    #[must_use]
    pub fn seconds_per_update(&self) -> f64 {
        self.products.iter().map(ProductTiming::seconds_per_update).sum()
    }

    /// GFLOP per update in these products.
    #[must_use]
    pub fn gflop_per_update(&self) -> f64 {
        self.products.iter().map(|p| p.per_update * p.shape.flops() / 1e9).sum()
    }

    /// The products' own GFLOP/s, all together.
    #[must_use]
    pub fn gflops(&self) -> f64 {
        self.gflop_per_update() / self.seconds_per_update()
    }
}

/// GFLOP/s of `shape` alone: the median of a few timings, each long enough to time well.
fn rate_alone(shape: &ProductShape) -> f64 {
    let start = Instant::now();
    std::hint::black_box(shape.run_alone::<f32>(3));
    let once = (start.elapsed().as_secs_f64() / 3.0).max(1e-9);
    let repetitions = ((TIMING_SECONDS / once).ceil() as usize).max(1);
    let rates: Vec<f64> = (0..TIMINGS)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(shape.run_alone::<f32>(repetitions));
            shape.flops() * repetitions as f64 / start.elapsed().as_secs_f64() / 1e9
        })
        .collect();
    median(&rates)
}

#[cfg(test)]
mod tests {
    use algorithms::nn::product_census::Layout;

    use super::*;

    #[test]
    fn the_breakdown_adds_up_its_products_and_puts_the_slowest_first() {
        let col = Layout::ColumnMajor;
        let small = ProductShape { m: 8, k: 8, n: 8, dst: col, lhs: col, rhs: col };
        let large = ProductShape { m: 64, k: 64, n: 64, dst: col, lhs: col, rhs: col };
        let counts = BTreeMap::from([(small, 4), (large, 2)]);
        let breakdown = ProductBreakdown::measure(&counts, 2);
        assert_eq!(breakdown.products.len(), 2);
        assert_eq!(breakdown.products[0].shape, large, "64³ takes longer than 8³ on any CPU");
        assert_eq!(breakdown.products[0].per_update, 1.0);
        assert_eq!(breakdown.products[1].per_update, 2.0);
        let gflop = (2.0 * 64f64.powi(3) + 2.0 * 2.0 * 8f64.powi(3)) / 1e9;
        assert!((breakdown.gflop_per_update() - gflop).abs() < 1e-15);
        let seconds: f64 = breakdown.products.iter().map(ProductTiming::seconds_per_update).sum();
        assert!(
            breakdown.seconds_per_update() > 0.0 && (breakdown.seconds_per_update() - seconds).abs() < 1e-15
        );
        assert!(breakdown.gflops() > 0.0 && breakdown.gflops().is_finite());
    }
}
