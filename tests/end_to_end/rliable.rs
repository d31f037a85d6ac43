//! Our aggregate statistics against rliable's own (Agarwal et al., NeurIPS 2021): the values
//! in tests/data/rliable/expected.json were computed by rliable 1.2.0 from fixture.json by
//! scripts/rliable_expected.py (run by hand; it needs PyPI). Point estimates must agree to
//! 1e-12. Interval endpoints are Monte-Carlo estimates on both sides (rliable draws from
//! numpy's generator, we from ChaCha; the resampling scheme is the same), so they must agree
//! within 5 standard deviations of the difference: the script measured the endpoint's std
//! over 8 numpy seeds, its expected value is the mean of those 8, and ours is one draw of
//! the same size, so the difference's std is sd·√(1 + 1/8).

use harness::output::report::aggregate::{self, Interval, Metric};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

fn data(name: &str) -> Value {
    let path = format!("{}/tests/data/rliable/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// A runs × tasks matrix as strata: one stratum per task.
fn strata(matrix: &Value) -> Vec<Vec<f64>> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(matrix.clone()).unwrap();
    (0..rows[0].len()).map(|task| rows.iter().map(|run| run[task]).collect()).collect()
}

fn floats(value: &Value) -> Vec<f64> {
    serde_json::from_value(value.clone()).unwrap()
}

/// Checks our intervals against rliable's `expected` entry, component by component.
fn check(what: &str, ours: &[Interval], expected: &Value) {
    let (point, low, high) =
        (floats(&expected["point"]), floats(&expected["low"]), floats(&expected["high"]));
    let (low_sd, high_sd) = (floats(&expected["low_sd"]), floats(&expected["high_sd"]));
    assert_eq!(ours.len(), point.len(), "{what}");
    let spread = (1.0_f64 + 1.0 / 8.0).sqrt();
    for (i, o) in ours.iter().enumerate() {
        assert!(
            (o.point - point[i]).abs() <= 1e-12,
            "{what}[{i}]: point {} vs rliable {}",
            o.point,
            point[i]
        );
        let (tol_low, tol_high) = (5.0 * low_sd[i] * spread + 1e-12, 5.0 * high_sd[i] * spread + 1e-12);
        assert!(
            (o.low - low[i]).abs() <= tol_low,
            "{what}[{i}]: low {} vs rliable {} (tolerance {tol_low})",
            o.low,
            low[i]
        );
        assert!(
            (o.high - high[i]).abs() <= tol_high,
            "{what}[{i}]: high {} vs rliable {} (tolerance {tol_high})",
            o.high,
            high[i]
        );
    }
}

#[test]
fn aggregates_profiles_and_improvement_match_rliable() {
    let (fixture, expected) = (data("fixture.json"), data("expected.json"));
    let reps = usize::try_from(expected["reps"].as_u64().unwrap()).unwrap();
    let taus = floats(&fixture["taus"]);
    assert_eq!(fixture["gamma"].as_f64(), Some(aggregate::GAMMA));
    let mut rng = ChaCha8Rng::seed_from_u64(2021);
    let scores = fixture["scores"].as_object().unwrap();
    for (name, matrix) in scores {
        let s = strata(matrix);
        let want = &expected["aggregates"][name];
        for metric in Metric::ALL {
            let ours = aggregate::stratified_bootstrap(&s, reps, &mut rng, |d| vec![metric.of(d)]);
            check(&format!("{name} {}", metric.name()), &ours, &want[metric.field()]);
        }
        let ours =
            aggregate::stratified_bootstrap(&s, reps, &mut rng, |d| aggregate::fraction_above(d, &taus));
        check(&format!("{name} profile"), &ours, &want["profile"]);
    }
    for case in expected["improvements"].as_array().unwrap() {
        let (x, y) = (case["x"].as_str().unwrap(), case["y"].as_str().unwrap());
        let ours =
            aggregate::improvement_interval(&strata(&scores[x]), &strata(&scores[y]), reps / 5, &mut rng);
        check(&format!("P({x} > {y})"), &[ours], case);
    }
}
