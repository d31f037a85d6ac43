//! The two file primitives every room uses: writing a file atomically and durably, and the
//! sha256 digest that names what a file (or a configuration) holds. Imports nothing of the
//! crate, so any room may use it.

use std::fs::File;
use std::io::Write as _;
use std::path::Path;

use sha2::{Digest, Sha256};

/// Writes `bytes` to `path` atomically (see [`write_atomically_with`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomically_with(path, |file| file.write_all(bytes)).map(drop)
}

/// Writes `path` atomically and durably: `fill` writes a temporary file in the same folder,
/// which is synced, made readable by everyone (results are for everyone to read; a temporary
/// file is created owner-only), renamed over `path`, and then the folder is synced so that
/// the rename itself survives a crash. A reader therefore sees the old file or the new one,
/// never a part; a killed writer leaves at most a hidden temporary file, which is removed.
pub fn write_atomically_with<T>(
    path: &Path,
    fill: impl FnOnce(&mut File) -> std::io::Result<T>,
) -> std::io::Result<T> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = tempfile::Builder::new().prefix(PARTIAL_PREFIX).tempfile_in(dir)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    let value = fill(tmp.as_file_mut())?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    // Some filesystems refuse to sync a folder; the file itself is already on disk.
    let _ = File::open(dir).and_then(|d| d.sync_all());
    Ok(value)
}

/// Whether `file_name` is the temporary file of an atomic write that did not finish (its
/// writer was killed): safe to delete once no writer can be using it.
#[must_use]
pub fn is_partial(file_name: &str) -> bool {
    file_name.starts_with(PARTIAL_PREFIX)
}

const PARTIAL_PREFIX: &str = ".partial-";

/// Deletes what atomic writes killed mid-way left in `dir` (best effort). Only for a folder
/// no other process writes to: the caller holds its claim.
pub fn remove_partials(dir: &Path) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if entry.file_name().to_str().is_some_and(is_partial) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Lower-case hex sha256 of `bytes`.
#[must_use]
pub fn sha256_hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    Sha256::digest(bytes).iter().fold(String::with_capacity(64), |mut hex, byte| {
        let _ = write!(hex, "{byte:02x}");
        hex
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_string() {
        // `printf abc | sha256sum`
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn an_atomic_write_replaces_the_file_leaves_no_temporary_and_is_world_readable() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/file.txt");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let names: Vec<_> =
            std::fs::read_dir(path.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, ["file.txt"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn a_failed_fill_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("file.txt");
        write_atomically(&path, b"kept").unwrap();
        let error =
            write_atomically_with(&path, |_| -> std::io::Result<()> { Err(std::io::Error::other("full")) });
        assert!(error.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"kept");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
