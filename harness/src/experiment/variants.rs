//! Variants and sweeps: several configurations of the methods side by side in one experiment.
//!
//! ```toml
//! methods = ["td3"]               # a plain method is a variant of itself, named after it
//!
//! [[variants]]                    # a named configuration of one method
//! name = "c2hrl-mu0.1"
//! method = "c2hrl"
//! c2hrl.selection.mu = 0.1        # any override key, as a dotted key
//! env.ant.compat = "v2-mujoco-py-2.x"
//!
//! [sweep]                         # the cartesian product of the lists, one variant each:
//! c2hrl.selection.mu = [0.001, 0.01, 0.1]   # c2hrl[c=0.5,mu=0.001], c2hrl[c=0.5,mu=0.01], …
//! c2hrl.selection.c = [0.5, 0.9]
//! ```
//!
//! A variant's keys override the experiment's sections of the same name (`[td3]`, `[c2hrl]`,
//! `[eval]`, `[env]`, …), which override the presets; a profile's scale applies last, as for
//! any override. Cells are task × variant × seed. A plain method's cells are exactly what
//! they were before variants existed: same folder, same configuration, same hash.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use algorithms::methods::MethodName;
use algorithms::named::Named as _;
use toml::{Table, Value};

use super::Problem;

/// The name of the configuration a cell runs: a plain method's own name (`td3`), a declared
/// variant's (`td3-repo2019`) or a sweep point's (`c2hrl[c=0.5,mu=0.1]`). It names the cell's
/// folder, its rows in every table and figure, and its `variant` key column.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VariantName(Arc<str>);

impl VariantName {
    /// The variant that is `method` itself.
    #[must_use]
    pub fn of_method(method: MethodName) -> Self {
        Self(Arc::from(method.name()))
    }

    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for VariantName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// A variant name that cannot name a results folder.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{0:?} cannot name a variant: it names a results folder, so it must be non-empty, not . or .., and without \
     slashes, spaces or control characters"
)]
pub struct BadVariantName(pub String);

impl FromStr for VariantName {
    type Err = BadVariantName;

    /// A name that can be a folder and a table row: non-empty, without path separators,
    /// whitespace or control characters, and not `.` or `..`.
    fn from_str(name: &str) -> Result<Self, BadVariantName> {
        let bad = name.chars().find(|c| c.is_whitespace() || c.is_control() || matches!(c, '/' | '\\'));
        if name.is_empty() || name == "." || name == ".." || bad.is_some() {
            return Err(BadVariantName(name.to_owned()));
        }
        Ok(Self(Arc::from(name)))
    }
}

/// The sections a variant may override, and which of them reach a method's cells.
pub const SECTIONS: [&str; 7] = ["td3", "sac", "ea", "cerl", "c2hrl", "eval", "env"];

/// Whether the keys of `section` change what `method` computes: its own section, the pool
/// members' for C2HRL and its ablations, and the evaluation and environment everywhere.
/// (CERL's learners and population have configurations of their own, §6, so
/// `td3.*` and `ea.*` do not reach them.)
#[must_use]
pub fn reaches(section: &str, method: MethodName) -> bool {
    match section {
        "eval" | "env" => true,
        "td3" | "sac" | "ea" if method.c2hrl_variant().is_some() => true,
        "c2hrl" => method.c2hrl_variant().is_some(),
        other => other == method.name(),
    }
}

/// One configuration of the experiment, as declared.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantSpec {
    pub name: VariantName,
    pub method: MethodName,
    /// The variant's own keys by section, merged over the experiment's sections.
    pub overrides: Table,
    /// A sweep point's swept keys (dotted, as written) and values, in the sweep's key order;
    /// empty for other variants.
    pub swept: Vec<(String, Value)>,
}

impl VariantSpec {
    /// The variant that is `method` with the experiment's sections alone.
    #[must_use]
    pub fn plain(method: MethodName) -> Self {
        Self { name: VariantName::of_method(method), method, overrides: Table::new(), swept: Vec::new() }
    }

    /// Whether this is a plain method (its name is the method's and it overrides nothing).
    #[must_use]
    pub fn is_plain(&self) -> bool {
        self.overrides.is_empty() && self.name.as_str() == self.method.name()
    }
}

/// An error in `[[variants]]` or `[sweep]`: the key at fault and what is wrong.
pub type VariantError = (String, Problem);

/// Every variant of an experiment, in order: the plain `methods`, then `[[variants]]`, then
/// the points of `[sweep]`. Names are unique.
pub fn declared(
    methods: &[MethodName],
    variants: &[Table],
    sweep: Option<&Table>,
) -> Result<Vec<VariantSpec>, VariantError> {
    let mut all: Vec<VariantSpec> = methods.iter().map(|&m| VariantSpec::plain(m)).collect();
    for (i, table) in variants.iter().enumerate() {
        all.push(declared_variant(table, &format!("variants[{i}]"))?);
    }
    if let Some(sweep) = sweep {
        all.extend(sweep_points(sweep)?);
    }
    if all.is_empty() {
        return Err((
            "methods".into(),
            "must list at least one method (or declare [[variants]] or a [sweep])".into(),
        ));
    }
    for (i, v) in all.iter().enumerate() {
        if all[..i].iter().any(|w| w.name == v.name) {
            return Err((
                "variants".into(),
                format!(
                    "two configurations are named {:?}; every variant needs its own name",
                    v.name.as_str()
                )
                .into(),
            ));
        }
    }
    Ok(all)
}

fn parse_method(value: Option<&Value>, key: &str) -> Result<MethodName, VariantError> {
    let name = value.and_then(Value::as_str).ok_or_else(|| {
        (key.to_owned(), "is required: the method this configures (td3, sac, ea, cerl, c2hrl, …)".into())
    })?;
    MethodName::from_str(name).map_err(|e| (key.to_owned(), e.into()))
}

/// Checks that every key of `sections` is a table of a known section that reaches `method`.
fn check_sections(sections: &Table, method: MethodName, key: &str) -> Result<(), VariantError> {
    for (section, value) in sections {
        let at = format!("{key}.{section}");
        if !SECTIONS.contains(&section.as_str()) {
            return Err((
                at,
                format!("is not a section a variant can set; known: name, method, {}", SECTIONS.join(", "))
                    .into(),
            ));
        }
        if !value.is_table() {
            return Err((at, "must be a table of keys (write `section.key = value`)".into()));
        }
        if !reaches(section, method) {
            return Err((
                at,
                format!("has no effect on {method}, whose cells do not use `{section}.*` keys").into(),
            ));
        }
    }
    Ok(())
}

/// One `[[variants]]` table.
fn declared_variant(table: &Table, key: &str) -> Result<VariantSpec, VariantError> {
    let name = table.get("name").and_then(Value::as_str).ok_or_else(|| {
        (format!("{key}.name"), "is required: the variant's name, as tables and folders show it".into())
    })?;
    let name = VariantName::from_str(name).map_err(|e| (format!("{key}.name"), e.into()))?;
    let method = parse_method(table.get("method"), &format!("{key}.method"))?;
    if MethodName::from_str(name.as_str()).is_ok_and(|m| m != method) {
        return Err((
            format!("{key}.name"),
            format!("{:?} is another method's name; choose a name of its own", name.as_str()).into(),
        ));
    }
    let overrides: Table = table
        .iter()
        .filter(|(k, _)| *k != "name" && *k != "method")
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    check_sections(&overrides, method, key)?;
    Ok(VariantSpec { name, method, overrides, swept: Vec::new() })
}

/// The swept keys of `table` (dotted paths to lists), depth first in key order.
fn swept_keys(table: &Table, prefix: &str, out: &mut Vec<(String, Vec<Value>)>) -> Result<(), VariantError> {
    for (key, value) in table {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            Value::Table(inner) => swept_keys(inner, &path, out)?,
            Value::Array(values) if !values.is_empty() => out.push((path, values.clone())),
            _ => {
                return Err((
                    format!("sweep.{path}"),
                    "must be a non-empty list of the values to sweep (`key = [a, b]`)".into(),
                ));
            }
        }
    }
    Ok(())
}

/// How a swept value appears in a variant's name: numbers and booleans as written, strings
/// without quotes, lists joined by `x` (`hidden=400x300`).
#[must_use]
pub fn short(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        Value::Array(items) => items.iter().map(short).collect::<Vec<_>>().join("x"),
        other => other.to_string(),
    }
}

/// The label of each swept key in a name: its last segment, or, where two swept keys share
/// a last segment, the whole path without the method's own section (td3.tau, or selection.c
/// for `c2hrl.selection.c`).
fn labels(keys: &[String], method: MethodName) -> Vec<String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_owned();
    let own = format!("{}.", if method.c2hrl_variant().is_some() { "c2hrl" } else { method.name() });
    keys.iter()
        .map(|k| {
            let clash = keys.iter().filter(|o| last(o) == last(k)).count() > 1;
            if clash { k.strip_prefix(&own).unwrap_or(k).to_owned() } else { last(k) }
        })
        .collect()
}

/// `value` at dotted `path` inside `table`, creating the tables on the way.
fn insert_dotted(table: &mut Table, path: &str, value: Value) {
    match path.split_once('.') {
        None => {
            table.insert(path.to_owned(), value);
        }
        Some((head, rest)) => {
            let inner = table.entry(head.to_owned()).or_insert_with(|| Value::Table(Table::new()));
            if let Value::Table(inner) = inner {
                insert_dotted(inner, rest, value);
            }
        }
    }
}

/// More sweep points than this is a mistake (a list pasted twice, a typo in a range), not an
/// experiment: each point is a configuration with its own cells.
pub const MAX_SWEEP_POINTS: usize = 1_000;

/// The points of `[sweep]`: one variant per element of the cartesian product of its lists,
/// the first key varying slowest.
fn sweep_points(sweep: &Table) -> Result<Vec<VariantSpec>, VariantError> {
    let mut lists = Vec::new();
    let keys: Table = sweep
        .iter()
        .filter(|(k, _)| *k != "method" && *k != "name")
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    swept_keys(&keys, "", &mut lists)?;
    if lists.is_empty() {
        return Err(("sweep".into(), "lists no key to sweep (write `section.key = [a, b]`)".into()));
    }
    for (key, values) in &lists {
        if let Some(i) = (1..values.len()).find(|&i| values[..i].contains(&values[i])) {
            return Err((format!("sweep.{key}"), format!("lists {} twice", values[i]).into()));
        }
    }
    let points = lists.iter().try_fold(1_usize, |n, (_, values)| n.checked_mul(values.len()));
    if points.is_none_or(|n| n > MAX_SWEEP_POINTS) {
        let sizes: Vec<String> = lists.iter().map(|(k, v)| format!("{k}: {}", v.len())).collect();
        return Err((
            "sweep".into(),
            format!(
                "expands to more than {MAX_SWEEP_POINTS} configurations ({}); sweep fewer values",
                sizes.join(" × ")
            )
            .into(),
        ));
    }
    let method = if let Some(m) = sweep.get("method") {
        parse_method(Some(m), "sweep.method")?
    } else {
        let sections: Vec<&str> = keys.keys().map(String::as_str).collect();
        match sections.as_slice() {
            [only] if MethodName::from_str(only).is_ok() => {
                MethodName::from_str(only).map_err(|e| ("sweep".to_owned(), e.into()))?
            }
            _ => {
                return Err((
                    "sweep.method".into(),
                    format!(
                        "is required when the swept keys are not all in one method's section (they are in {})",
                        sections.join(", ")
                    ).into(),
                ));
            }
        }
    };
    let prefix = match sweep.get("name") {
        Some(n) => n.as_str().ok_or_else(|| ("sweep.name".to_owned(), "must be a string".into()))?.to_owned(),
        None => method.name().to_owned(),
    };
    let names: Vec<String> = lists.iter().map(|(k, _)| k.clone()).collect();
    let labels = labels(&names, method);
    let mut points: Vec<Vec<(String, Value)>> = vec![Vec::new()];
    for (key, values) in &lists {
        points = points
            .into_iter()
            .flat_map(|point| {
                values.iter().map(move |v| {
                    let mut next = point.clone();
                    next.push((key.clone(), v.clone()));
                    next
                })
            })
            .collect();
    }
    points
        .into_iter()
        .map(|swept| {
            let text: Vec<String> =
                swept.iter().zip(&labels).map(|((_, v), l)| format!("{l}={}", short(v))).collect();
            let name = VariantName::from_str(&format!("{prefix}[{}]", text.join(",")))
                .map_err(|e| ("sweep".to_owned(), e.into()))?;
            let mut overrides = Table::new();
            for (key, value) in &swept {
                insert_dotted(&mut overrides, key, value.clone());
            }
            check_sections(&overrides, method, "sweep")?;
            Ok(VariantSpec { name, method, overrides, swept })
        })
        .collect()
}

/// Every leaf of `table` as `dotted.key = value`, depth first in key order (how `validate`
/// shows a variant).
#[must_use]
pub fn dotted(table: &Table) -> Vec<String> {
    fn walk(table: &Table, prefix: &str, out: &mut Vec<String>) {
        for (key, value) in table {
            let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
            match value {
                Value::Table(inner) => walk(inner, &path, out),
                other => out.push(format!("{path} = {other}")),
            }
        }
    }
    let mut out = Vec::new();
    walk(table, "", &mut out);
    out
}

/// `over` merged into `base`, recursively: a key of `over` replaces `base`'s, tables merge.
#[must_use]
pub fn merged(base: &Table, over: Option<&Value>) -> Table {
    let mut out = base.clone();
    if let Some(Value::Table(over)) = over {
        for (key, value) in over {
            match (out.get_mut(key), value) {
                (Some(Value::Table(inner)), Value::Table(_)) => {
                    *inner = merged(inner, Some(value));
                }
                _ => {
                    out.insert(key.clone(), value.clone());
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        text.parse().unwrap()
    }

    #[test]
    fn a_sweep_expands_into_the_cartesian_product_of_named_points() {
        let sweep = table("c2hrl.selection.mu = [0.001, 0.1]\nc2hrl.selection.c = [0.5, 0.9, 1]");
        let points = declared(&[], &[], Some(&sweep)).unwrap();
        let names: Vec<&str> = points.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "c2hrl[c=0.5,mu=0.001]",
                "c2hrl[c=0.5,mu=0.1]",
                "c2hrl[c=0.9,mu=0.001]",
                "c2hrl[c=0.9,mu=0.1]",
                "c2hrl[c=1,mu=0.001]",
                "c2hrl[c=1,mu=0.1]"
            ]
        );
        assert!(points.iter().all(|p| p.method == MethodName::C2hrl));
        let last = &points[5];
        assert_eq!(last.overrides, table("[c2hrl.selection]\nc = 1\nmu = 0.1"));
        assert_eq!(last.swept[1], ("c2hrl.selection.mu".to_owned(), Value::Float(0.1)));
    }

    #[test]
    fn a_sweep_across_sections_needs_its_method_and_clashing_labels_keep_their_path() {
        let mixed = table("td3.tau = [0.005, 0.01]\nsac.tau = [0.005]");
        let error = declared(&[], &[], Some(&mixed)).unwrap_err();
        assert_eq!(error.0, "sweep.method", "{error:?}");
        let named = table("method = \"c2hrl\"\nname = \"pool\"\ntd3.tau = [0.01]\nsac.tau = [0.02]");
        let points = declared(&[], &[], Some(&named)).unwrap();
        assert_eq!(points[0].name.as_str(), "pool[sac.tau=0.02,td3.tau=0.01]");
        let lists = table("td3.hidden = [[64, 64], [400, 300]]");
        let names: Vec<String> =
            declared(&[], &[], Some(&lists)).unwrap().iter().map(|p| p.name.to_string()).collect();
        assert_eq!(names, ["td3[hidden=64x64]", "td3[hidden=400x300]"]);
        let twice = declared(&[], &[], Some(&table("td3.tau = [0.01, 0.01]"))).unwrap_err();
        assert!(twice.0 == "sweep.td3.tau" && twice.1.to_string().contains("twice"), "{twice:?}");
        let values: Vec<String> = (0..40).map(|i| i.to_string()).collect();
        let huge = table(&format!("td3.tau = [{0}]\ntd3.gamma = [{0}]", values.join(", ")));
        let huge = declared(&[], &[], Some(&huge)).unwrap_err();
        assert!(
            huge.1.to_string().contains("more than 1000 configurations")
                && huge.1.to_string().contains("40 × "),
            "{huge:?}"
        );
        let scalar = declared(&[], &[], Some(&table("td3.tau = 0.01"))).unwrap_err();
        assert!(scalar.0 == "sweep.td3.tau" && scalar.1.to_string().contains("list"), "{scalar:?}");
    }

    #[test]
    fn declared_variants_are_checked_name_method_and_sections() {
        let good = table("name = \"td3-repo2019\"\nmethod = \"td3\"\ntd3.preset = \"repo2019\"");
        let v = declared(&[MethodName::Td3], std::slice::from_ref(&good), None).unwrap();
        assert_eq!(v[0], VariantSpec::plain(MethodName::Td3));
        assert!(v[0].is_plain() && !v[1].is_plain());
        assert_eq!(v[1].overrides, table("td3.preset = \"repo2019\""));
        let twice = declared(&[], &[good.clone(), good], None).unwrap_err();
        assert!(twice.1.to_string().contains("\"td3-repo2019\""), "{twice:?}");
        let unused = table("name = \"x\"\nmethod = \"td3\"\nc2hrl.selection.mu = 0.1");
        let unused = declared(&[], &[unused], None).unwrap_err();
        assert!(
            unused.0 == "variants[0].c2hrl" && unused.1.to_string().contains("no effect on td3"),
            "{unused:?}"
        );
        let bad_name = table("name = \"a/b\"\nmethod = \"td3\"");
        assert_eq!(declared(&[], &[bad_name], None).unwrap_err().0, "variants[0].name");
        let stolen = table("name = \"sac\"\nmethod = \"td3\"");
        assert!(declared(&[], &[stolen], None).unwrap_err().1.to_string().contains("another method's name"));
        let no_method = declared(&[], &[table("name = \"x\"")], None).unwrap_err();
        assert_eq!(no_method.0, "variants[0].method");
        let unknown =
            declared(&[], &[table("name = \"x\"\nmethod = \"td3\"\nfoo.bar = 1")], None).unwrap_err();
        assert!(unknown.1.to_string().contains("known: name, method, td3"), "{unknown:?}");
        assert!(declared(&[], &[], None).is_err(), "an experiment needs a configuration");
    }

    #[test]
    fn a_variant_s_keys_merge_over_the_experiment_s_section() {
        let base = table("batch_size = 64\n[inner]\na = 1\nb = 2");
        let over = Value::Table(table("actor_lr = 0.1\n[inner]\nb = 3"));
        assert_eq!(
            merged(&base, Some(&over)),
            table("batch_size = 64\nactor_lr = 0.1\n[inner]\na = 1\nb = 3")
        );
        assert_eq!(merged(&base, None), base);
    }
}
