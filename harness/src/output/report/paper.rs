//! The paper's published numbers (Zheng et al., AAMAS 2020, Tables 1–4, as transcribed in
//! ALGORITHM.md §9): what every report prints beside ours. These are references, not
//! results: nothing here is ever shown as something we computed.

/// Table 1: max average return of one run (seed 0) of TD3, SAC and EA.
pub const TABLE1: &[(&str, &str, f64)] = &[
    ("swimmer", "td3", 69.0),
    ("swimmer", "sac", 45.0),
    ("swimmer", "ea", 350.0),
    ("humanoid", "td3", 457.0),
    ("humanoid", "sac", 5686.0),
    ("humanoid", "ea", 1100.0),
    ("walker2d", "td3", 5701.0),
    ("walker2d", "sac", 5087.0),
    ("walker2d", "ea", 1200.0),
];

/// Runs behind each of the paper's Table 2 and Table 4 numbers (five seeds, §9).
pub const RUNS: usize = 5;

/// The environment steps of each run behind the paper's Tables 2–4 (its §6.1: 1M steps per
/// run, every method): only runs of this length are held against those numbers as a test.
pub const BUDGET_STEPS: usize = 1_000_000;

/// Table 2: mean ± std (ddof 0) over 5 seeds of the per-run max average return.
pub const TABLE2: &[(&str, &str, f64, f64)] = &[
    ("humanoid", "c2hrl", 5300.0, 98.0),
    ("humanoid", "cerl", 3417.0, 1514.0),
    ("humanoid", "sac", 5206.0, 131.0),
    ("humanoid", "td3", 249.0, 142.0),
    ("ant", "c2hrl", 5680.0, 283.0),
    ("ant", "cerl", 1767.0, 516.0),
    ("ant", "sac", 3561.0, 2319.0),
    ("ant", "td3", 4608.0, 1199.0),
    ("walker2d", "c2hrl", 5818.0, 212.0),
    ("walker2d", "cerl", 1928.0, 580.0),
    ("walker2d", "sac", 4566.0, 513.0),
    ("walker2d", "td3", 4778.0, 724.0),
    ("hopper", "c2hrl", 3741.0, 125.0),
    ("hopper", "cerl", 2800.0, 831.0),
    ("hopper", "sac", 3599.0, 139.0),
    ("hopper", "td3", 2126.0, 1923.0),
    ("halfcheetah", "c2hrl", 11969.0, 207.0),
    ("halfcheetah", "cerl", 6786.0, 355.0),
    ("halfcheetah", "sac", 11346.0, 445.0),
    ("halfcheetah", "td3", 9980.0, 957.0),
    ("swimmer", "c2hrl", 245.0, 43.0),
    ("swimmer", "cerl", 227.0, 41.0),
    ("swimmer", "sac", 43.0, 3.0),
    ("swimmer", "td3", 55.0, 9.0),
];

/// Table 3: resource distribution rate of C2HRL per task and agent, seeds 0…4.
pub const TABLE3: &[(&str, &str, [f64; 5])] = &[
    ("humanoid", "ea", [0.07, 0.09, 0.08, 0.09, 0.07]),
    ("humanoid", "sac", [0.87, 0.82, 0.85, 0.83, 0.87]),
    ("humanoid", "td3", [0.06, 0.09, 0.08, 0.08, 0.06]),
    ("ant", "ea", [0.05, 0.05, 0.05, 0.06, 0.06]),
    ("ant", "sac", [0.86, 0.88, 0.07, 0.81, 0.81]),
    ("ant", "td3", [0.09, 0.07, 0.87, 0.13, 0.13]),
    ("walker2d", "ea", [0.12, 0.03, 0.06, 0.05, 0.05]),
    ("walker2d", "sac", [0.07, 0.04, 0.05, 0.05, 0.09]),
    ("walker2d", "td3", [0.81, 0.93, 0.88, 0.89, 0.86]),
    ("hopper", "ea", [0.03, 0.02, 0.12, 0.07, 0.04]),
    ("hopper", "sac", [0.02, 0.02, 0.82, 0.88, 0.05]),
    ("hopper", "td3", [0.95, 0.97, 0.05, 0.04, 0.90]),
    ("halfcheetah", "ea", [0.01, 0.01, 0.01, 0.01, 0.01]),
    ("halfcheetah", "sac", [0.97, 0.97, 0.01, 0.01, 0.98]),
    ("halfcheetah", "td3", [0.01, 0.01, 0.98, 0.97, 0.01]),
    ("swimmer", "ea", [0.64, 0.78, 0.65, 0.75, 0.58]),
    ("swimmer", "sac", [0.18, 0.11, 0.17, 0.12, 0.21]),
    ("swimmer", "td3", [0.18, 0.11, 0.18, 0.13, 0.21]),
];

/// Table 4: the ablations, same statistic as Table 2.
pub const TABLE4: &[(&str, &str, f64, f64)] = &[
    ("walker2d", "c2hrl", 5818.0, 212.0),
    ("walker2d", "c2hrl-hm", 4511.0, 917.0),
    ("walker2d", "c2hrl-gc", 3270.0, 2030.0),
    ("hopper", "c2hrl", 3741.0, 125.0),
    ("hopper", "c2hrl-hm", 3530.0, 140.0),
    ("hopper", "c2hrl-gc", 2490.0, 1323.0),
];

/// The paper's mean ± std of `method` on `task` in `table` (Table 2 or 4), if it has one.
#[must_use]
pub fn mean_std(table: &[(&str, &str, f64, f64)], task: &str, method: &str) -> Option<(f64, f64)> {
    table.iter().find(|(t, m, _, _)| *t == task && *m == method).map(|&(_, _, mean, std)| (mean, std))
}

/// The paper's Table 1 value of `method` on `task`.
#[must_use]
pub fn table1(task: &str, method: &str) -> Option<f64> {
    TABLE1.iter().find(|(t, m, _)| *t == task && *m == method).map(|&(_, _, v)| v)
}

/// The paper's Table 3 rate of `agent` on `task` for `seed` (0–4).
#[must_use]
pub fn table3(task: &str, agent: &str, seed: u64) -> Option<f64> {
    TABLE3
        .iter()
        .find(|(t, a, _)| *t == task && *a == agent)
        .and_then(|(_, _, rates)| rates.get(seed as usize).copied())
}

/// The agent with the largest Table 3 rate on `task` for `seed` (0–4), if the table has it.
#[must_use]
pub fn table3_top(task: &str, seed: u64) -> Option<&'static str> {
    TABLE3
        .iter()
        .filter(|(t, ..)| *t == task)
        .filter_map(|&(_, agent, rates)| Some((agent, *rates.get(seed as usize)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(agent, _)| agent)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sanity check of §9: each seed's rates sum to one (up to the paper's rounding).
    #[test]
    fn every_table3_seed_distributes_all_of_its_steps() {
        for task in ["humanoid", "ant", "walker2d", "hopper", "halfcheetah", "swimmer"] {
            for seed in 0..5 {
                let sum: f64 = ["ea", "sac", "td3"].iter().map(|a| table3(task, a, seed).unwrap()).sum();
                assert!((sum - 1.0).abs() <= 0.021, "{task} seed {seed}: {sum}");
            }
        }
        assert_eq!(mean_std(TABLE2, "hopper", "td3"), Some((2126.0, 1923.0)));
        assert_eq!(table1("humanoid", "sac"), Some(5686.0));
    }
}
