//! The published references the fidelity table holds our learners against, how their step
//! counts map to ours, and their settings written in our configuration keys.
//!
//! The references (10 seeds each, every 5,000 steps, 10 deterministic episodes each):
//! - TD3's paper curves (Fujimoto et al. 2018, gym v1): the paper's own code, as the
//!   `paper2018` preset runs it, from the repository's per-seed `learning_curves`;
//! - Tianshou's TD3 (gym v3): 256-256, Adam 3e-4, batch 256, 25,000 random steps, as the
//!   `repo2023` preset (`repo2019` differs in acting randomly for 10,000 steps);
//! - Tianshou's SAC (gym v3): 256-256, lr 1e-3, fixed α = 0.2, batch 256, 10,000 random
//!   steps, one update per step.
//!
//! Every number comes from the references' per-seed curves ([`super::reference_runs`]),
//! read at the same number of environment steps as ours: Tianshou's step count starts after
//! its random warm-up, so at our budget B its curve is read at its own step B − warm-up.

use algorithms::agents::{SacConfig, SacPreset, Td3Config, Td3Preset, TrainSchedule};
use algorithms::named::Named as _;

/// A published reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    Td3Paper,
    TianshouTd3,
    TianshouSac,
}

impl Reference {
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::Td3Paper => "TD3 paper curves (gym v1)",
            Self::TianshouTd3 => "Tianshou TD3 (gym v3)",
            Self::TianshouSac => "Tianshou SAC (gym v3)",
        }
    }

    /// The name a figure's legend gives it.
    #[must_use]
    pub fn short(self) -> &'static str {
        match self {
            Self::Td3Paper => "TD3 paper",
            Self::TianshouTd3 => "Tianshou TD3",
            Self::TianshouSac => "Tianshou SAC",
        }
    }

    /// Random-action steps the reference takes before its step count starts: Tianshou's
    /// scripts collect them before they call the trainer, whose count starts at 0 (TD3 25,000,
    /// SAC 10,000: the `--start-timesteps` defaults of `examples/mujoco/mujoco_td3.py` and
    /// `mujoco_sac.py` at the benchmark's commit, which `scripts/extract_reference_runs.py`
    /// checks); the TD3 paper's code counts every step, as we do.
    #[must_use]
    pub fn uncounted_steps(self) -> usize {
        match self {
            Self::Td3Paper => 0,
            Self::TianshouTd3 => 25_000,
            Self::TianshouSac => 10_000,
        }
    }

    /// The reference's own step after `env_steps` environment steps (`None` within its warm-up).
    #[must_use]
    pub fn own_step(self, env_steps: usize) -> Option<usize> {
        env_steps.checked_sub(self.uncounted_steps()).filter(|&step| step > 0)
    }
}

/// The learner configuration of a row, as its cells resolved it.
#[derive(Debug, Clone, PartialEq)]
pub enum Learner {
    Td3(Td3Config),
    Sac(SacConfig),
}

impl Learner {
    /// The reference whose settings are closest to the preset's.
    #[must_use]
    pub fn reference(&self) -> Reference {
        match self {
            Self::Td3(c) if c.preset == Td3Preset::Paper2018 => Reference::Td3Paper,
            Self::Td3(_) => Reference::TianshouTd3,
            Self::Sac(_) => Reference::TianshouSac,
        }
    }

    /// How the row's settings differ from its reference's, both in our configuration keys,
    /// and which environment versions each ran.
    #[must_use]
    pub fn settings_against_reference(&self, task: &str) -> String {
        let (environments, theirs) = match self.reference() {
            Reference::Td3Paper => {
                ("gym v1 and MuJoCo 1.50 there", Self::Td3(Td3Config::preset(Td3Preset::Paper2018, task)))
            }
            // Tianshou's TD3 (C.5): 256-256, lr 3e-4, batch 256, 25k random steps, noise
            // 0.1/0.2/0.5, delay 2: the current repository's settings, our repo2023.
            Reference::TianshouTd3 => {
                ("gym v3 there", Self::Td3(Td3Config::preset(Td3Preset::Repo2023, task)))
            }
            Reference::TianshouSac => ("gym v3 there", Self::Sac(tianshou_sac())),
        };
        let differences = self.differences(&theirs);
        if differences.is_empty() {
            format!("same settings; {environments}, v4 and MuJoCo 2.2.2 here")
        } else {
            format!("differs: {} (ours vs theirs); {environments}, v4 here", differences.join(", "))
        }
    }

    /// `key ours vs theirs` for every configuration key whose value differs, and for SAC the
    /// training schedule in place of the keys it is made of (`schedule`, `update_after`,
    /// `update_every`): spinup2018 trains at each
    /// episode's end and never reads `update_after` or `update_every`, so those keys alone
    /// would misstate when it trains.
    fn differences(&self, theirs: &Self) -> Vec<String> {
        if std::mem::discriminant(self) != std::mem::discriminant(theirs) {
            return vec!["another algorithm".into()];
        }
        let (Some((prefix, ours_keys)), Some((_, their_keys))) = (self.read_keys(), theirs.read_keys())
        else {
            return vec!["settings that could not be compared".into()];
        };
        let mut differences: Vec<String> = ours_keys
            .iter()
            .filter(|(key, value)| their_keys.get(*key) != Some(value))
            .map(|(key, value)| {
                let other = their_keys.get(key).map_or_else(|| "unset".to_owned(), setting);
                format!("{prefix}.{key} {} vs {other}", setting(value))
            })
            .collect();
        if let (Self::Sac(ours), Self::Sac(theirs)) = (self, theirs) {
            let (ours, theirs) = (ours.train_schedule(), theirs.train_schedule());
            if ours != theirs {
                differences.push(format!("updates {} vs {}", describe(ours), describe(theirs)));
            }
        }
        differences
    }

    /// The configuration's keys and values, leaving out those the schedule stands for.
    fn read_keys(&self) -> Option<(&'static str, serde_json::Map<String, serde_json::Value>)> {
        let (prefix, value) = match self {
            Self::Td3(c) => ("td3", serde_json::to_value(c)),
            Self::Sac(c) => ("sac", serde_json::to_value(c)),
        };
        let Ok(serde_json::Value::Object(mut keys)) = value else { return None };
        if let Self::Sac(_) = self {
            for key in ["schedule", "update_after", "update_every"] {
                keys.remove(key);
            }
        }
        Some((prefix, keys))
    }

    #[must_use]
    pub fn name(&self) -> String {
        match self {
            Self::Td3(c) => format!("td3 {}", c.preset.name()),
            Self::Sac(c) => format!("sac {}", c.preset.name()),
        }
    }
}

/// Tianshou's SAC (REFERENCE_RESULTS C.5: 256-256, lr 1e-3, fixed α = 0.2, 10k random
/// steps, batch 256, one update per environment step once the random steps are done) in our
/// terms: spinup2020's twin-Q form with its batch and schedule.
fn tianshou_sac() -> SacConfig {
    SacConfig {
        batch_size: 256,
        update_after: 10_000,
        update_every: 1,
        ..SacConfig::preset(SacPreset::Spinup2020)
    }
}

/// When a schedule trains, counted in 0-based environment step indices as `TrainSchedule`
/// counts them.
fn describe(schedule: TrainSchedule) -> String {
    match schedule {
        TrainSchedule::EndOfEpisode => "at each episode's end, one per step of it".to_owned(),
        TrainSchedule::EveryStep { after } | TrainSchedule::Blocks { after, every: 1 } => {
            format!("one per step from step {after}")
        }
        TrainSchedule::Blocks { after, every } => format!("{every} every {every} steps from step {after}"),
    }
}

/// A setting's value as the table prints it: strings bare, lists with commas.
fn setting(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::String(text) => text.clone(),
        serde_json::Value::Array(items) => {
            format!("[{}]", items.iter().map(setting).collect::<Vec<_>>().join(", "))
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::Statistics;
    use super::super::protocol::max_of_mean_curve;
    use super::super::reference_runs;
    use super::*;
    use crate::output::report::stats::Summary;

    /// A reference's old statistics on `task` after `budget` environment steps, as a row
    /// computes them from its per-seed curves: over its evaluations after its warm-up (its
    /// own step 0 excluded, as TD3's max average return excludes step 0).
    fn anchor(reference: Reference, task: &str, budget: usize) -> Option<Statistics> {
        max_of_mean_curve(&reference_runs::curves(reference, task), reference.uncounted_steps(), budget)
    }

    #[test]
    fn every_preset_has_a_reference_at_both_budgets_on_the_fidelity_tasks() {
        for learner in [
            Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, "hopper")),
            Learner::Td3(Td3Config::preset(Td3Preset::Repo2019, "hopper")),
            Learner::Sac(SacConfig::preset(SacPreset::Spinup2018)),
            Learner::Sac(SacConfig::preset(SacPreset::Spinup2020)),
        ] {
            for task in ["hopper", "walker2d", "halfcheetah"] {
                for budget in [100_000, 300_000] {
                    assert!(
                        anchor(learner.reference(), task, budget).is_some(),
                        "{learner:?} {task} {budget}"
                    );
                }
            }
        }
        // At our 100,000 steps Tianshou's SAC has counted 90,000 (its 10,000 random steps are
        // not in its count): its best mean up to there is at its step 85,000.
        let reference = anchor(Reference::TianshouSac, "hopper", 100_000).unwrap();
        assert!(
            (reference.max.mean - 1787.7521).abs() < 1e-3
                && (reference.at_budget.mean - 1765.9052).abs() < 1e-3
        );
        assert_eq!(reference.max.n, 10);
        let paper = anchor(Reference::Td3Paper, "hopper", 100_000).unwrap();
        let rounded = |s: Summary| (s.mean.round() as i64, s.std_ddof0.round() as i64);
        assert_eq!(
            (rounded(paper.max), rounded(paper.at_budget)),
            ((827, 621), (659, 752)),
            "the TD3 paper counts every step"
        );
        assert_eq!(Reference::TianshouTd3.own_step(100_000), Some(75_000));
        assert!(anchor(Reference::TianshouTd3, "hopper", 25_000).is_none(), "its warm-up has no count");
    }

    /// REFERENCE_RESULTS C.3's anchors, computed there from Tianshou's published means at its
    /// own steps 100,000 and 300,000, and the TD3 paper's at 100k and 300k: (at, max ≤) as
    /// mean and std, rounded. The per-seed curves give the same numbers.
    #[test]
    fn the_per_seed_curves_reproduce_the_published_anchors() {
        let tianshou = [
            (Reference::TianshouTd3, "hopper", [(597, 288), (711, 550), (1583, 639), (1697, 968)]),
            (Reference::TianshouTd3, "walker2d", [(483, 174), (483, 174), (1663, 445), (1663, 445)]),
            (Reference::TianshouTd3, "halfcheetah", [(5336, 376), (5336, 376), (7546, 717), (7652, 744)]),
            (Reference::TianshouTd3, "ant", [(828, 224), (919, 227), (2836, 523), (2978, 827)]),
            (Reference::TianshouTd3, "humanoid", [(503, 43), (503, 43), (2311, 776), (2311, 776)]),
            (Reference::TianshouTd3, "swimmer", [(45, 7), (45, 6), (59, 17), (59, 17)]),
            (Reference::TianshouSac, "hopper", [(2613, 991), (2613, 991), (3388, 115), (3403, 95)]),
            (Reference::TianshouSac, "walker2d", [(1305, 795), (1305, 795), (3387, 1182), (3583, 1225)]),
            (Reference::TianshouSac, "halfcheetah", [(6515, 514), (6515, 514), (9059, 1051), (9150, 1051)]),
            (Reference::TianshouSac, "ant", [(1020, 450), (1020, 450), (3561, 780), (3599, 707)]),
            (Reference::TianshouSac, "humanoid", [(629, 106), (644, 102), (2045, 1311), (2045, 1311)]),
            (Reference::TianshouSac, "swimmer", [(40, 1), (40, 1), (41, 2), (43, 1)]),
        ];
        let rounded = |s: Summary| (s.mean.round() as i64, s.std_ddof0.round() as i64);
        for (reference, task, expected) in tianshou {
            let at = |own: usize| anchor(reference, task, own + reference.uncounted_steps()).unwrap();
            let (a, b) = (at(100_000), at(300_000));
            let got = [rounded(a.at_budget), rounded(a.max), rounded(b.at_budget), rounded(b.max)];
            assert_eq!(got, expected, "{reference:?} {task}");
        }
        let paper = [
            ("walker2d", 100_000, (770, 586), (860, 671)),
            ("halfcheetah", 100_000, (5514, 554), (5514, 554)),
            ("ant", 100_000, (586, 185), (586, 185)),
            ("hopper", 300_000, (2410, 900), (2710, 682)),
            ("walker2d", 300_000, (3335, 957), (3343, 545)),
            ("halfcheetah", 300_000, (7697, 727), (7697, 727)),
            ("ant", 300_000, (1953, 1014), (1953, 1014)),
        ];
        for (task, budget, at_budget, max) in paper {
            let got = anchor(Reference::Td3Paper, task, budget).unwrap();
            assert_eq!((rounded(got.at_budget), rounded(got.max)), (at_budget, max), "{task} {budget}");
        }
        assert!(anchor(Reference::TianshouSac, "hopper", 10_000).is_none());
        assert!(anchor(Reference::TianshouSac, "hopper", 315_000).is_none(), "past its last evaluation");
        assert!(anchor(Reference::TianshouSac, "reacher", 100_000).is_none());
    }

    #[test]
    fn the_settings_column_lists_every_key_that_differs_from_the_reference_s() {
        let paper = Learner::Td3(Td3Config::preset(Td3Preset::Paper2018, "hopper"));
        assert_eq!(
            paper.settings_against_reference("hopper"),
            "same settings; gym v1 and MuJoCo 1.50 there, v4 and MuJoCo 2.2.2 here"
        );
        // repo2019 acts randomly for 10,000 steps, Tianshou's TD3 for 25,000 (REFERENCE_RESULTS
        // C.5): at 100k steps that is a difference to state.
        let repo = Learner::Td3(Td3Config::preset(Td3Preset::Repo2019, "hopper"));
        assert_eq!(
            repo.settings_against_reference("hopper"),
            "differs: td3.preset repo2019 vs repo2023, td3.start_steps 10000 vs 25000 (ours vs theirs); gym v3 there, v4 here"
        );
        let spinup2018 = Learner::Sac(SacConfig::preset(SacPreset::Spinup2018));
        let text = spinup2018.settings_against_reference("hopper");
        for difference in [
            "sac.preset spinup2018 vs spinup2020",
            "sac.hidden [400, 300] vs [256, 256]",
            "sac.batch_size 100 vs 256",
            "updates at each episode's end, one per step of it vs one per step from step 10000",
        ] {
            assert!(text.contains(difference), "{difference} in {text}");
        }
        // spinup2018 never reads the keys of spinup2020's block schedule.
        assert!(!text.contains("update_after") && !text.contains("update_every"), "{text}");
        let spinup2020 = Learner::Sac(SacConfig::preset(SacPreset::Spinup2020));
        assert_eq!(
            spinup2020.settings_against_reference("hopper"),
            "differs: sac.batch_size 100 vs 256, updates 50 every 50 steps from step 1000 vs one per step from step 10000 \
             (ours vs theirs); gym v3 there, v4 here"
        );
        // A variant with Tianshou's batch and schedule is "same settings".
        let matched = Learner::Sac(tianshou_sac());
        assert!(matched.settings_against_reference("walker2d").starts_with("same settings"));
        let overridden = Learner::Sac(SacConfig { lr: 3e-4, ..tianshou_sac() });
        assert!(
            overridden
                .settings_against_reference("hopper")
                .starts_with("differs: sac.lr 0.0003 vs 0.001 (ours")
        );
    }
}
