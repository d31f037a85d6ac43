//! The canonical record of a resolved cell: the JSON `meta.json` stores, its hash (which
//! decides whether a complete result is reused), its lineage hash (which decides whether one
//! can be extended), and the first difference between two of them (for stale-cell messages).

use super::resolve::{MethodConfig, ResolvedCell};

impl ResolvedCell {
    /// The sha256 of the configuration without its budget: equal for the same cell run to
    /// two budgets, so that a complete run with a smaller one is this cell's beginning
    /// (when [`Self::extends`]), and different for another cell.
    #[must_use]
    pub fn lineage_hash(&self) -> String {
        lineage_of(self.to_json())
    }

    /// The configuration as canonical JSON (keys sorted: serde_json's map without its
    /// `preserve_order` feature, which no dependency may turn on; floats in their
    /// shortest round-trip form): what `meta.json` stores and [`Self::hash`] digests.
    ///
    /// # Panics
    /// Never: every field is plain data (numbers, strings, lists, structs; no map keys that
    /// JSON cannot hold).
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        let mut json = serde_json::to_value(self).expect("a resolved configuration is plain data");
        // Keys added after cells were first hashed are left out while they say what the cell
        // did before they existed, so that those cells keep their hashes (the binary
        // checkpoints keep every field).
        if let Some(c2hrl) = json.pointer_mut("/config/c2hrl/c2hrl").and_then(|v| v.as_object_mut())
            && c2hrl.get("growth_horizon_steps").and_then(serde_json::Value::as_u64) == Some(0)
        {
            c2hrl.remove("growth_horizon_steps");
        }
        for (pointer, keys) in self.keys_as_preset() {
            if let Some(config) = json.pointer_mut(&pointer).and_then(|v| v.as_object_mut()) {
                for key in keys {
                    config.remove(key);
                }
            }
        }
        json
    }

    /// The sha256 of [`Self::to_json`]: a complete result is reused only where it matches.
    #[must_use]
    pub fn hash(&self) -> String {
        crate::files::sha256_hex(self.to_json().to_string().as_bytes())
    }

    /// Where each TD3 and SAC configuration sits in [`Self::to_json`], with its keys whose
    /// value is its preset's (TD3's delay counter and schedule; SAC's initialisation,
    /// critics, log-σ map, squash and schedule: chosen by matching on the preset until they
    /// became keys).
    fn keys_as_preset(&self) -> Vec<(String, Vec<&'static str>)> {
        match &self.config {
            MethodConfig::Td3(td3) => vec![("/config/td3".into(), td3.keys_as_preset())],
            MethodConfig::Sac(sac) => vec![("/config/sac".into(), sac.keys_as_preset())],
            MethodConfig::Ea(_) => Vec::new(),
            MethodConfig::Cerl { learners, .. } => learners
                .iter()
                .enumerate()
                .map(|(i, learner)| (format!("/config/cerl/learners/{i}"), learner.keys_as_preset()))
                .collect(),
            MethodConfig::C2hrl { td3, sac, .. } => vec![
                ("/config/c2hrl/td3".into(), td3.keys_as_preset()),
                ("/config/c2hrl/sac".into(), sac.keys_as_preset()),
            ],
        }
    }
}

/// The lineage hash ([`ResolvedCell::lineage_hash`]) of a resolved configuration's JSON, as
/// `meta.json` stores it.
#[must_use]
pub fn lineage_of(mut json: serde_json::Value) -> String {
    strip_budget(&mut json);
    crate::files::sha256_hex(json.to_string().as_bytes())
}

/// Removes the budget from a resolved configuration's JSON: the cell's `total_steps`, and
/// the copies CERL's and C2HRL's configurations hold.
fn strip_budget(json: &mut serde_json::Value) {
    if let Some(cell) = json.as_object_mut() {
        cell.remove("total_steps");
    }
    for method in ["cerl", "c2hrl"] {
        if let Some(own) =
            json.pointer_mut(&format!("/config/{method}/{method}")).and_then(|v| v.as_object_mut())
        {
            own.remove("total_steps");
        }
    }
}

/// Where `stored` (the `config` of a cell's `meta.json`) first differs from `now`, as
/// `key: stored → now` with the dotted key (`config.td3.tau: 0.005 → 0.01`); `None` if they
/// are equal. A configuration stored as text (an older c2hrl) differs as a whole.
#[must_use]
pub fn first_difference(stored: &serde_json::Value, now: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    fn walk(path: &str, stored: Option<&Value>, now: Option<&Value>) -> Option<String> {
        let key = |k: &str| if path.is_empty() { k.to_owned() } else { format!("{path}.{k}") };
        match (stored, now) {
            (Some(Value::Object(a)), Some(Value::Object(b))) => b
                .keys()
                .chain(a.keys().filter(|k| !b.contains_key(*k)))
                .find_map(|k| walk(&key(k), a.get(k), b.get(k))),
            (Some(Value::Array(a)), Some(Value::Array(b))) if a.len() == b.len() => a
                .iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| walk(&key(&i.to_string()), Some(x), Some(y))),
            (a, b) if a == b => None,
            (a, b) => {
                let show = |v: Option<&Value>| v.map_or_else(|| "(absent)".to_owned(), Value::to_string);
                let path = if path.is_empty() { "(the whole configuration)" } else { path };
                Some(format!("{path}: {} → {}", show(a), show(b)))
            }
        }
    }
    walk("", Some(stored), Some(now))
}
