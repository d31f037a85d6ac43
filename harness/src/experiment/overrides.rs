//! Per-method hyper-parameter overrides from an experiment file: `[td3]`, `[sac]`, `[ea]`,
//! `[cerl]` and `[c2hrl]` (with `[c2hrl.hm]` and `[c2hrl.selection]`), whose keys are the
//! fields of the methods' configurations (the `td3.*`, `sac.*`, … keys of
//! ALGORITHM.md §12; `td3.preset` and `sac.preset` choose the preset the other keys
//! then override).
//!
//! Order: the preset's values, then these overrides, then a profile's scale (so an override
//! is written in the paper's units and shrinks with the rest). `td3`, `sac` and `ea` apply
//! wherever that agent runs: standalone and as a member of C2HRL's pool.

use serde::Serialize;
use serde::de::DeserializeOwned;
use toml::{Table, Value};

/// The overrides of one experiment, one table per method family.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MethodOverrides {
    pub td3: Table,
    pub sac: Table,
    pub ea: Table,
    pub cerl: Table,
    pub c2hrl: Table,
}

impl MethodOverrides {
    /// The `preset` key of a section, if given.
    #[must_use]
    pub fn preset(table: &Table) -> Option<&str> {
        table.get("preset").and_then(Value::as_str)
    }
}

/// `base` with every key of `table` replacing its field (recursively for nested tables).
/// An unknown key or a value of the wrong type is an error naming `section.key` and the
/// allowed keys.
pub fn overlay<T: Serialize + DeserializeOwned>(
    base: &T,
    table: &Table,
    section: &str,
) -> Result<T, OverrideError> {
    let mut value = Value::try_from(base).map_err(|e| OverrideError::Unrepresentable {
        section: section.to_owned(),
        message: e.to_string(),
    })?;
    merge(&mut value, table, section)?;
    value.try_into().map_err(|e: toml::de::Error| {
        culprit(base, table, section).unwrap_or_else(|| OverrideError::Rejected {
            path: section.to_owned(),
            message: e.message().to_owned(),
        })
    })
}

/// Why an override cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    #[error("unknown key `{path}`; known: {}", known.join(", "))]
    UnknownKey { path: String, known: Vec<String> },
    #[error("`{path}` is a single value, not a table")]
    NotATable { path: String },
    #[error("`{path}` is a table of keys, not a single value")]
    TableExpected { path: String },
    #[error("`{path}` must be {expected} like its default {default}, not {given}")]
    WrongType { path: String, expected: &'static str, default: String, given: String },
    /// The value has the right type but is not allowed (a string that is none of an enum's
    /// names, say), in the deserialiser's words.
    #[error("`{path}`: {message}")]
    Rejected { path: String, message: String },
    /// A bug: the defaults do not fit in TOML.
    #[error("`{section}`: cannot represent the defaults: {message}")]
    Unrepresentable { section: String, message: String },
}

/// The first key of `table` that alone makes `base` fail to deserialise (a string that is not
/// one of an enum's names, say), with its own message.
fn culprit<T: Serialize + DeserializeOwned>(base: &T, table: &Table, section: &str) -> Option<OverrideError> {
    leaves(table, &[]).into_iter().find_map(|(path, value)| {
        let one = path
            .iter()
            .rev()
            .fold(value, |inner, key| Value::Table(Table::from_iter([(key.clone(), inner)])));
        let Value::Table(one) = one else { return None };
        let mut merged = Value::try_from(base).ok()?;
        merge(&mut merged, &one, section).ok()?;
        let error = merged.try_into::<T>().err()?;
        Some(OverrideError::Rejected {
            path: format!("{section}.{}", path.join(".")),
            message: error.message().to_owned(),
        })
    })
}

/// Every single value of `table` with its path of keys.
fn leaves(table: &Table, prefix: &[String]) -> Vec<(Vec<String>, Value)> {
    table
        .iter()
        .flat_map(|(key, value)| {
            let path: Vec<String> = prefix.iter().cloned().chain([key.clone()]).collect();
            match value {
                Value::Table(inner) => leaves(inner, &path),
                _ => vec![(path, value.clone())],
            }
        })
        .collect()
}

fn merge(into: &mut Value, table: &Table, section: &str) -> Result<(), OverrideError> {
    let Some(fields) = into.as_table_mut() else {
        return Err(OverrideError::NotATable { path: section.to_owned() });
    };
    for (key, new) in table {
        let path = format!("{section}.{key}");
        let Some(old) = fields.get_mut(key) else {
            return Err(OverrideError::UnknownKey { path, known: fields.keys().cloned().collect() });
        };
        match (old.is_table(), new) {
            (true, Value::Table(inner)) => merge(old, inner, &path)?,
            (true, _) => return Err(OverrideError::TableExpected { path }),
            (false, _)
                if std::mem::discriminant(old) != std::mem::discriminant(new) && !both_numbers(old, new) =>
            {
                return Err(OverrideError::WrongType {
                    path,
                    expected: kind(old),
                    default: old.to_string(),
                    given: new.to_string(),
                });
            }
            (false, _) => *old = coerce(old, new),
        }
    }
    Ok(())
}

fn both_numbers(a: &Value, b: &Value) -> bool {
    matches!((a, b), (Value::Float(_), Value::Integer(_)))
}

/// `1` where a float is expected means `1.0`.
fn coerce(old: &Value, new: &Value) -> Value {
    match (old, new) {
        (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
        _ => new.clone(),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "a list",
        Value::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use algorithms::agents::{Td3Config, Td3Preset};
    use algorithms::methods::c2hrl::C2hrlConfig;

    fn table(text: &str) -> Table {
        text.parse().unwrap()
    }

    #[test]
    fn an_override_replaces_exactly_the_fields_it_names() {
        let base = Td3Config::preset(Td3Preset::Paper2018, "hopper");
        let changed =
            overlay(&base, &table("hidden = [64, 64]\nactor_lr = 1\nbatch_size = 32"), "td3").unwrap();
        assert_eq!((changed.hidden.clone(), changed.actor_lr, changed.batch_size), (vec![64, 64], 1.0, 32));
        assert_eq!(
            Td3Config {
                hidden: base.hidden.clone(),
                actor_lr: base.actor_lr,
                batch_size: base.batch_size,
                ..changed
            },
            base
        );
        let nested =
            overlay(&C2hrlConfig::default(), &table("[hm]\ncapacity = 5\n[selection]\nc = 0.5"), "c2hrl")
                .unwrap();
        assert_eq!((nested.hm.capacity, nested.selection.c), (5, 0.5));
        assert!(nested.hm.enabled, "untouched fields keep their defaults");
    }

    #[test]
    fn bad_overrides_name_the_key_and_what_is_allowed() {
        let base = Td3Config::preset(Td3Preset::Paper2018, "hopper");
        let not_a_name = overlay(&base, &table("tau = 0.01\nschedule = \"sometimes\""), "td3").unwrap_err();
        assert!(
            not_a_name.to_string().starts_with("`td3.schedule`: unknown variant `sometimes`"),
            "{not_a_name}"
        );
        let nested = overlay(&C2hrlConfig::default(), &table("[hm]\ncapacity = 5\nmix = \"all\""), "c2hrl")
            .unwrap_err();
        assert!(nested.to_string().starts_with("`c2hrl.hm.mix`: unknown variant `all`"), "{nested}");
        // Two bad values: the key named is the one its message is about.
        let two =
            overlay(&base, &table("delay_counter = \"x\"\nschedule = \"y\""), "td3").unwrap_err().to_string();
        assert!(two.starts_with("`td3.delay_counter`: unknown variant `x`"), "{two}");
        let unknown = overlay(&base, &table("hiden = [1]"), "td3").unwrap_err();
        assert!(
            unknown.to_string().contains("unknown key `td3.hiden`") && unknown.to_string().contains("hidden"),
            "{unknown}"
        );
        let wrong = overlay(&base, &table("batch_size = \"big\""), "td3").unwrap_err();
        assert!(wrong.to_string().contains("`td3.batch_size` must be an integer"), "{wrong}");
        let negative = overlay(&base, &table("batch_size = -3"), "td3").unwrap_err();
        assert!(negative.to_string().contains("td3"), "{negative}");
        let style = overlay(&base, &table("style = \"keras\""), "td3").unwrap_err();
        assert!(style.to_string().contains("fujimoto") && style.to_string().contains("cerl"), "{style}");
    }
}
