//! The code's citations resolve: every `D-n` and `§x.y` in a source file has its heading in
//! docs/ALGORITHM.md, and every `TASKS.md §x.y` in docs/TASKS.md, so a reader of a clone can
//! look each one up.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the harness is a workspace member").to_path_buf()
}

/// Every `.rs` file under `dir`, recursively.
fn sources(dir: &Path, into: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, into);
        } else if path.extension().is_some_and(|e| e == "rs") {
            into.push(path);
        }
    }
}

/// The section number that starts `text` ("7.9" of "7.9: …"), without a sentence's full stop.
fn section_number(text: &str) -> Option<&str> {
    let end = text.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(text.len());
    let number = text[..end].trim_end_matches('.');
    (!number.is_empty()).then_some(number)
}

/// The decision number that starts `text` ("16" of "16, …").
fn decision_number(text: &str) -> Option<&str> {
    let end = text.find(|c: char| !c.is_ascii_digit()).unwrap_or(text.len());
    (end > 0).then_some(&text[..end])
}

/// A document's section headings (`## §7`, `### §7.9 FITNESS(i)`) and decision headings
/// (`### D-16. …`).
fn headings(document: &str) -> (BTreeSet<String>, BTreeSet<String>) {
    let text = fs::read_to_string(workspace().join("docs").join(document))
        .unwrap_or_else(|e| panic!("docs/{document}: {e}"));
    let (mut sections, mut decisions) = (BTreeSet::new(), BTreeSet::new());
    for line in text.lines().filter(|l| l.starts_with('#')) {
        let title = line.trim_start_matches('#').trim_start();
        if let Some(number) = title.strip_prefix('§').and_then(section_number) {
            sections.insert(number.to_owned());
        } else if let Some(number) = title.strip_prefix("D-").and_then(decision_number) {
            decisions.insert(number.to_owned());
        }
    }
    (sections, decisions)
}

/// Each citation in `text` as (document, "§7.9" or "D-16").
fn citations(text: &str) -> Vec<(&'static str, String)> {
    let mut found = Vec::new();
    for (at, _) in text.match_indices('§') {
        let Some(number) = section_number(&text[at + '§'.len_utf8()..]) else { continue };
        let document = if text[..at].ends_with("TASKS.md ") { "TASKS.md" } else { "ALGORITHM.md" };
        found.push((document, format!("§{number}")));
    }
    for (at, _) in text.match_indices("D-") {
        let before = text[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '-') {
            continue;
        }
        if let Some(number) = decision_number(&text[at + 2..]) {
            found.push(("ALGORITHM.md", format!("D-{number}")));
        }
    }
    found
}

#[test]
fn every_citation_in_the_code_has_its_heading() {
    let (algorithm_sections, decisions) = headings("ALGORITHM.md");
    let (task_sections, _) = headings("TASKS.md");
    assert!(decisions.len() >= 38 && algorithm_sections.contains("7.9") && task_sections.contains("3.3"));
    let mut files = Vec::new();
    for crate_dir in ["algorithms", "harness", "src", "tests"] {
        sources(&workspace().join(crate_dir), &mut files);
    }
    let mut unresolved = Vec::new();
    let mut checked = 0;
    for file in &files {
        let text = fs::read_to_string(file).unwrap();
        for (document, citation) in citations(&text) {
            checked += 1;
            let known = match (document, citation.strip_prefix('§')) {
                ("TASKS.md", Some(number)) => task_sections.contains(number),
                (_, Some(number)) => algorithm_sections.contains(number),
                (_, None) => decisions.contains(&citation["D-".len()..]),
            };
            if !known {
                unresolved.push(format!("{}: {document} {citation}", file.display()));
            }
        }
    }
    assert!(checked > 300, "only {checked} citations found: is the scan reading the sources?");
    assert!(unresolved.is_empty(), "citations without a heading:\n{}", unresolved.join("\n"));
}

#[test]
fn the_scan_reads_both_documents_and_ranges() {
    let cites = citations("see §7.9. and TASKS.md §3.3, D-16; not SAC-D-2 or ID-3");
    assert_eq!(
        cites,
        [("ALGORITHM.md", "§7.9".into()), ("TASKS.md", "§3.3".into()), ("ALGORITHM.md", "D-16".into())]
    );
}
