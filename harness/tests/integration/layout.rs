//! The source's module graph has no circles: within each crate, no two modules import each
//! other, directly or around a loop (a module and its own submodules aside). Tests are left
//! out: a test may import whatever it checks.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

type Module = Vec<String>;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the harness is a workspace member").to_path_buf()
}

/// Every `.rs` file under `dir` with its module path (`run/grid.rs` → `["run", "grid"]`).
fn modules(root: &Path, dir: &Path, into: &mut BTreeMap<Module, String>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            modules(root, &path, into);
            continue;
        }
        if path.extension().is_none_or(|e| e != "rs") || path.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let relative = path.strip_prefix(root).unwrap().with_extension("");
        let mut module: Module = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
        if matches!(module.last().map(String::as_str), Some("mod" | "lib" | "main")) {
            module.pop();
        }
        into.insert(module, code_without_tests(&fs::read_to_string(&path).unwrap()));
    }
}

/// The file's code: no comment lines, no `#[cfg(test)] mod tests`.
fn code_without_tests(text: &str) -> String {
    let code = text.split("#[cfg(test)]\nmod tests").next().unwrap_or(text);
    code.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n")
}

/// The paths `code` names through `crate::` or `super::`, from module `from`.
fn references(from: &Module, code: &str) -> Vec<Module> {
    let segment =
        |s: &str| s.chars().take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_').count();
    let path_at = |text: &str| -> Module {
        let mut path = Vec::new();
        let mut rest = text;
        loop {
            let n = segment(rest);
            if n == 0 {
                break;
            }
            path.push(rest[..n].to_owned());
            match rest[n..].strip_prefix("::") {
                Some(more) => rest = more,
                None => break,
            }
        }
        path
    };
    let mut found = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        found.push(path_at(&code[at + "crate::".len()..]));
    }
    for (at, _) in code.match_indices("super::") {
        if code[..at].ends_with("super::") {
            continue;
        }
        let mut rest = &code[at..];
        let mut base = from.clone();
        while let Some(more) = rest.strip_prefix("super::") {
            base.pop();
            rest = more;
        }
        base.extend(path_at(rest));
        found.push(base);
    }
    found
}

/// The module a path lands in: its longest prefix that is a file.
fn owner<'a>(path: &Module, known: &'a BTreeMap<Module, String>) -> Option<&'a Module> {
    (1..=path.len()).rev().find_map(|n| known.get_key_value(&path[..n]).map(|(k, _)| k))
}

/// The circles among `edges`, each as the modules along it.
fn circles(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    fn visit(
        node: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        path: &mut Vec<Module>,
        done: &mut BTreeSet<Module>,
        found: &mut Vec<Vec<Module>>,
    ) {
        if let Some(start) = path.iter().position(|m| m == node) {
            found.push(path[start..].to_vec());
            return;
        }
        if done.contains(node) {
            return;
        }
        path.push(node.clone());
        for next in edges.get(node).into_iter().flatten() {
            visit(next, edges, path, done, found);
        }
        path.pop();
        done.insert(node.clone());
    }
    let (mut done, mut found) = (BTreeSet::new(), Vec::new());
    for node in edges.keys() {
        visit(node, edges, &mut Vec::new(), &mut done, &mut found);
    }
    found
}

/// The import graph of one crate's modules.
fn import_graph(known: &BTreeMap<Module, String>) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (module, code) in known {
        for target in references(module, code).iter().filter_map(|r| owner(r, known)) {
            let related = target.starts_with(module) || module.starts_with(target);
            if !related {
                edges.entry(module.clone()).or_default().insert(target.clone());
            }
        }
    }
    edges
}

#[test]
fn no_two_modules_import_each_other() {
    for crate_src in ["algorithms/src", "harness/src", "src"] {
        let root = workspace().join(crate_src);
        let mut known = BTreeMap::new();
        modules(&root, &root, &mut known);
        assert!(known.len() >= 5, "{crate_src}: only {} modules found", known.len());
        let found = circles(&import_graph(&known));
        let shown: Vec<String> =
            found.iter().map(|c| c.iter().map(|m| m.join("::")).collect::<Vec<_>>().join(" → ")).collect();
        assert!(shown.is_empty(), "{crate_src}: import circles:\n{}", shown.join("\n"));
    }
}

#[test]
fn a_circle_is_found() {
    let known: BTreeMap<Module, String> = [
        (vec!["a".to_owned()], "use crate::b::Thing;".to_owned()),
        (vec!["b".to_owned()], "use super::a::Other;".to_owned()),
        (vec!["c".to_owned(), "d".to_owned()], "use super::super::a;".to_owned()),
    ]
    .into_iter()
    .collect();
    let found = circles(&import_graph(&known));
    assert_eq!(found, [vec![vec!["a".to_owned()], vec!["b".to_owned()]]]);
}

/// Where a module reads a field named `preset` (`x.preset`, not a call of `::preset(…)`).
fn preset_reads(code: &str) -> usize {
    code.match_indices(".preset")
        .filter(|(at, _)| {
            let next = code[at + ".preset".len()..].chars().next();
            !next.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '(')
        })
        .count()
}

/// A preset only fills the defaults of explicit keys (ALGORITHM.md §3.1, §4): the
/// algorithms never read it to decide what to do, outside the configuration files that
/// build each preset's values.
#[test]
fn no_algorithm_decides_by_its_preset() {
    let root = workspace().join("algorithms/src");
    let mut known = BTreeMap::new();
    modules(&root, &root, &mut known);
    let readers: Vec<String> = known
        .iter()
        .filter(|(module, code)| module.last().is_none_or(|m| m != "config") && preset_reads(code) > 0)
        .map(|(module, _)| module.join("::"))
        .collect();
    assert!(readers.is_empty(), "modules that read a preset: {readers:?}");
    assert_eq!(preset_reads("match self.config.preset {"), 1);
    assert_eq!(preset_reads("Td3Config::preset(p, task); c.presets_seen"), 0);
}
