//! Our six tasks against Gymnasium 1.4.0's own rollouts on MuJoCo 2.2.2
//! (tests/data/conformance, tolerances in its README).

use std::path::{Path, PathBuf};

use harness::world::assets::assets_dir;
use harness::world::conformance::{
    ColumnGroup, REWARD_TOLERANCE, STATE_TOLERANCE, Transform, VariantReport, check_folder, check_transformed,
};
use harness::world::tasks::{Compat, TaskOptions};

fn shipped_vectors() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/conformance")
}

#[test]
fn every_variant_reproduces_every_column_of_gymnasium() {
    let reports = check_folder(&shipped_vectors(), &assets_dir()).expect("the shipped vectors are readable");
    let names: Vec<&str> = reports.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "hopper",
            "hopper_noterm",
            "walker2d",
            "walker2d_noterm",
            "halfcheetah",
            "ant",
            "ant_contact",
            "humanoid",
            "humanoid_noterm",
            "swimmer"
        ]
    );
    for report in &reports {
        assert!(report.passed(), "{report}");
        assert!(report.warnings.is_empty(), "{report}");
    }
    // Every step of every file was replayed (the README's table: 8334 steps in all).
    assert_eq!(reports.iter().map(|r| r.steps_checked).sum::<usize>(), 8334);
    // State and reward columns are bit-identical, not merely within tolerance
    // (TASKS.md §6).
    for report in &reports {
        for (group, result) in &report.groups {
            if matches!(
                group,
                ColumnGroup::Observation | ColumnGroup::Qpos | ColumnGroup::Qvel | ColumnGroup::Reward
            ) {
                assert_eq!(result.worst, 0.0, "{} {}: {report}", report.name, group.label());
            }
        }
    }
}

/// A copy of the vectors with one value changed, to show the check can fail and says where.
fn corrupted_copy(file: &str, line: usize, column: &str, value: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(shipped_vectors()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
    }
    let path = dir.path().join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let index = lines[0].split(',').position(|h| h == column).unwrap();
    let mut fields: Vec<String> = lines[line].split(',').map(str::to_owned).collect();
    value.clone_into(&mut fields[index]);
    lines[line] = fields.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    dir
}

fn report_of<'a>(reports: &'a [VariantReport], name: &str) -> &'a VariantReport {
    reports.iter().find(|r| r.name == name).unwrap()
}

#[test]
fn a_changed_observation_is_reported_at_its_episode_step_and_column() {
    // Line 4 of hopper.steps.csv is episode 0, step 4.
    let dir = corrupted_copy("hopper.steps.csv", 4, "obs_3", "0.5");
    let reports = check_folder(dir.path(), &assets_dir()).unwrap();
    let hopper = report_of(&reports, "hopper");
    assert!(!hopper.passed());
    let (group, mismatch) = hopper.first_failure().unwrap();
    assert_eq!(group, ColumnGroup::Observation);
    assert_eq!((mismatch.episode, mismatch.step, mismatch.column.as_str()), (0, 4, "obs_3"));
    assert_eq!(mismatch.reference, 0.5);
    // The other variants are unaffected.
    assert!(reports.iter().filter(|r| r.name != "hopper").all(VariantReport::passed));
}

#[test]
fn a_one_ulp_change_of_the_start_state_is_caught() {
    // qpos_2 (torso angle) of walker2d_noterm's only episode, moved by one ulp: the error
    // must grow past 1e-12 within its 1000 steps (TASKS.md §6, sensitivity).
    let init = std::fs::read_to_string(shipped_vectors().join("walker2d_noterm.init.csv")).unwrap();
    let header: Vec<&str> = init.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = init.lines().nth(1).unwrap().split(',').collect();
    let original: f64 = row[header.iter().position(|h| *h == "qpos_2").unwrap()].parse().unwrap();
    let nudged = f64::from_bits(original.to_bits() + 1);
    let dir = corrupted_copy("walker2d_noterm.init.csv", 1, "qpos_2", &format!("{nudged:?}"));
    let reports = check_folder(dir.path(), &assets_dir()).unwrap();
    let walker = report_of(&reports, "walker2d_noterm");
    assert!(!walker.passed(), "{walker}");
    assert!(walker.first_failure().unwrap().1.step > 1, "{walker}");
}

#[test]
fn a_flipped_termination_flag_is_a_failure() {
    // hopper episode 0 ends at step 30 (line 30 of the steps file) with terminated = 1.
    let dir = corrupted_copy("hopper.steps.csv", 30, "terminated", "0");
    let reports = check_folder(dir.path(), &assets_dir()).unwrap();
    let (group, mismatch) = report_of(&reports, "hopper").first_failure().unwrap();
    assert_eq!((group, mismatch.column.as_str(), mismatch.step), (ColumnGroup::Flags, "terminated", 30));
}

#[test]
fn a_folder_without_a_manifest_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let err = check_folder(dir.path(), &assets_dir()).unwrap_err().to_string();
    assert!(err.contains("manifest.json"), "{err}");
}

/// Gym v2 under mujoco-py ≥ 2.0 (TASKS.md §5): Ant observes v4's 27 values and 84
/// zeros, and its reward is v4's.
#[test]
fn ant_v2_under_mujoco_py_2_is_v4_with_84_zeros_appended() {
    let transform = Transform {
        options: TaskOptions { compat: Compat::V2MujocoPy2, ..TaskOptions::default() },
        observation: |v4| v4.iter().copied().chain(std::iter::repeat_n(0.0, 84)).collect(),
        reward: |v4, _| v4,
    };
    let report = check_transformed(&shipped_vectors(), &assets_dir(), "ant", &transform).unwrap();
    assert!(report.steps > 0);
    assert!(
        report.worst_observation <= STATE_TOLERANCE && report.worst_reward <= REWARD_TOLERANCE,
        "{report:?}"
    );
}

/// Humanoid-v2 under mujoco-py ≥ 2.0: v4's observation with entries 292–375 (cfrc_ext) zero,
/// v4's reward.
#[test]
fn humanoid_v2_under_mujoco_py_2_zeroes_the_contact_forces_and_keeps_the_reward() {
    let transform = Transform {
        options: TaskOptions { compat: Compat::V2MujocoPy2, ..TaskOptions::default() },
        observation: |v4| v4.iter().enumerate().map(|(i, &x)| if i >= 292 { 0.0 } else { x }).collect(),
        reward: |v4, _| v4,
    };
    let report = check_transformed(&shipped_vectors(), &assets_dir(), "humanoid", &transform).unwrap();
    assert!(report.steps > 0);
    assert!(
        report.worst_observation <= STATE_TOLERANCE && report.worst_reward <= REWARD_TOLERANCE,
        "{report:?}"
    );
}

/// Humanoid-v3's impact cost, on real contact forces: v4's observation, and v4's reward minus
/// min(5e-7 · Σ cfrc_ext², 10), with cfrc_ext read from the v4 observation (entries 292–375).
#[test]
fn humanoid_impact_cost_is_v4_reward_minus_the_v3_cost_of_the_observed_forces() {
    let transform = Transform {
        options: TaskOptions { impact_cost: true, ..TaskOptions::default() },
        observation: <[f64]>::to_vec,
        reward: |v4, obs| v4 - (5e-7 * obs[292..].iter().map(|f| f * f).sum::<f64>()).min(10.0),
    };
    let report = check_transformed(&shipped_vectors(), &assets_dir(), "humanoid", &transform).unwrap();
    assert!(
        report.worst_observation <= STATE_TOLERANCE && report.worst_reward <= REWARD_TOLERANCE,
        "{report:?}"
    );
    // The cost is not zero: the same replay without it is measurably off.
    let without = Transform { options: TaskOptions::default(), ..transform };
    let plain = check_transformed(&shipped_vectors(), &assets_dir(), "humanoid", &without).unwrap();
    assert!(plain.worst_reward > 1e-6, "the impact cost should move the reward: {plain:?}");
}
