//! The completion marker `DONE` as a manifest: the cell's configuration hash and the size and
//! sha256 of every result file, written last. A cell is complete only if every file it names
//! is there with that size and digest, so a truncated, replaced or bit-flipped result is
//! found when it is read (`status`, `report`, `run`, `gather`), never used.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files::{sha256_hex, write_atomically};

/// The completion marker of a cell folder.
pub const DONE_MARKER: &str = "DONE";

/// What `DONE` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The cell's configuration hash (the sha256 of its resolved configuration).
    pub config_hash: String,
    /// Every result file of the cell, by name.
    pub files: BTreeMap<String, FileDigest>,
}

/// A file's size and content digest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileDigest {
    pub bytes: u64,
    pub sha256: String,
}

/// Why a complete cell's files cannot be trusted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Damage {
    /// `DONE` holds only a configuration hash, as c2hrl wrote it before manifests: a folder of
    /// an older c2hrl, with that hash.
    OldFormat { config_hash: String },
    /// `file` is missing, has another size or another digest, or does not parse.
    File { file: String, reason: String },
}

/// Writes `DONE` for the `files` of `dir` (which must all exist), last and atomically.
pub fn write(dir: &Path, config_hash: &str, files: &[&str]) -> std::io::Result<()> {
    let mut digests = BTreeMap::new();
    for &name in files {
        let bytes = std::fs::read(dir.join(name))?;
        digests.insert(name.to_owned(), FileDigest { bytes: bytes.len() as u64, sha256: sha256_hex(&bytes) });
    }
    let manifest = Manifest { config_hash: config_hash.to_owned(), files: digests };
    let text = serde_json::to_string_pretty(&manifest).map_err(std::io::Error::other)?;
    write_atomically(&dir.join(DONE_MARKER), text.as_bytes())
}

/// The manifest of `dir` if `DONE` exists (`None` if it does not), with every file it names
/// checked against its size and digest.
#[must_use]
pub fn verify(dir: &Path) -> Option<Result<Manifest, Damage>> {
    let text = std::fs::read_to_string(dir.join(DONE_MARKER)).ok()?;
    let Ok(manifest) = serde_json::from_str::<Manifest>(&text) else {
        let hash = text.trim();
        if hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Some(Err(Damage::OldFormat { config_hash: hash.to_owned() }));
        }
        let reason = "is not a readable manifest of the result files".to_owned();
        return Some(Err(Damage::File { file: DONE_MARKER.into(), reason }));
    };
    for (name, expected) in &manifest.files {
        let damaged = |reason: String| Some(Err(Damage::File { file: name.clone(), reason }));
        let bytes = match std::fs::read(dir.join(name)) {
            Ok(bytes) => bytes,
            Err(e) => return damaged(format!("cannot be read: {e}")),
        };
        if bytes.len() as u64 != expected.bytes {
            return damaged(format!("has {} bytes where {} were written", bytes.len(), expected.bytes));
        }
        if sha256_hex(&bytes) != expected.sha256 {
            return damaged("has another content than was written (sha256 differs)".into());
        }
    }
    Some(Ok(manifest))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.parquet"), b"curve bytes").unwrap();
        std::fs::write(dir.path().join("meta.json"), b"{}").unwrap();
        write(dir.path(), "hash", &["a.parquet", "meta.json"]).unwrap();
        dir
    }

    fn damage(dir: &Path) -> Damage {
        verify(dir).unwrap().unwrap_err()
    }

    #[test]
    fn a_manifest_verifies_its_files_and_names_the_one_that_changed() {
        let dir = written();
        let manifest = verify(dir.path()).unwrap().unwrap();
        assert_eq!((manifest.config_hash.as_str(), manifest.files.len()), ("hash", 2));
        std::fs::write(dir.path().join("a.parquet"), b"curve bytez").unwrap();
        let Damage::File { file, reason } = damage(dir.path()) else { panic!() };
        assert!(file == "a.parquet" && reason.contains("sha256"), "{file}: {reason}");
        std::fs::write(dir.path().join("a.parquet"), b"curve").unwrap();
        let Damage::File { reason, .. } = damage(dir.path()) else { panic!() };
        assert!(reason.contains("5 bytes where 11"), "{reason}");
        std::fs::remove_file(dir.path().join("a.parquet")).unwrap();
        let Damage::File { reason, .. } = damage(dir.path()) else { panic!() };
        assert!(reason.contains("cannot be read"), "{reason}");
    }

    #[test]
    fn an_old_marker_is_an_old_format_garbage_is_damage_and_no_marker_is_no_result() {
        let dir = written();
        let old = "ab".repeat(32);
        std::fs::write(dir.path().join(DONE_MARKER), &old).unwrap();
        assert_eq!(damage(dir.path()), Damage::OldFormat { config_hash: old });
        std::fs::write(dir.path().join(DONE_MARKER), b"{\"config_hash\": 3").unwrap();
        assert!(matches!(damage(dir.path()), Damage::File { file, .. } if file == DONE_MARKER));
        std::fs::remove_file(dir.path().join(DONE_MARKER)).unwrap();
        assert!(verify(dir.path()).is_none());
    }
}
