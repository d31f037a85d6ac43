//! Locating and verifying the six MJCF model files.
//!
//! `just setup` (scripts/setup.sh) fetches them from the gymnasium 1.4.0 wheel on PyPI into
//! `assets/mujoco/` at the project root. Every load checks the file's sha256 against the
//! task table: a changed model would silently change the physics (TASKS.md §1).

use std::path::{Path, PathBuf};

use crate::files::sha256_hex;

/// Environment variable that overrides where the model files are looked for.
pub const ASSETS_DIR_VAR: &str = "C2HRL_ASSETS_DIR";

/// The project-local folder that `just setup` fills, as seen from this build.
const DEFAULT_ASSETS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/mujoco");

/// A model file that cannot be used, and how to fix it.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    #[error("MuJoCo model file {} not found; run `just setup` to fetch the six Gymnasium models (or set {ASSETS_DIR_VAR} to a folder holding them)", path.display())]
    Missing { path: PathBuf },
    #[error("cannot read MuJoCo model file {}: {source}", path.display())]
    Unreadable { path: PathBuf, source: std::io::Error },
    #[error("MuJoCo model file {} has sha256 {found}, expected {expected} (gymnasium 1.4.0); delete it and run `just setup` to fetch the right one", path.display())]
    Checksum { path: PathBuf, expected: String, found: String },
}

/// Where model files are looked for: `$C2HRL_ASSETS_DIR`, else the project's `assets/mujoco`.
#[must_use]
pub fn assets_dir() -> PathBuf {
    std::env::var_os(ASSETS_DIR_VAR).map_or_else(|| PathBuf::from(DEFAULT_ASSETS_DIR), PathBuf::from)
}

/// The path of `file_name` in `dir`, after checking that its sha256 is `expected_sha256`.
pub fn verified_file(dir: &Path, file_name: &str, expected_sha256: &str) -> Result<PathBuf, AssetError> {
    let path = dir.join(file_name);
    let bytes = std::fs::read(&path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            AssetError::Missing { path: path.clone() }
        } else {
            AssetError::Unreadable { path: path.clone(), source }
        }
    })?;
    let found = sha256_hex(&bytes);
    if found != expected_sha256 {
        return Err(AssetError::Checksum { path, expected: expected_sha256.to_owned(), found });
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_file_names_the_path_and_the_fix() {
        let err = verified_file(Path::new("/nonexistent"), "hopper.xml", "00").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("/nonexistent/hopper.xml") && text.contains("just setup"), "{text}");
    }

    #[test]
    fn a_changed_file_is_refused() {
        let dir = std::env::temp_dir().join(format!("c2hrl-assets-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("m.xml"), b"abc").unwrap();
        let err = verified_file(&dir, "m.xml", "00").unwrap_err();
        assert!(matches!(err, AssetError::Checksum { .. }), "{err}");
        assert!(verified_file(&dir, "m.xml", &sha256_hex(b"abc")).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
