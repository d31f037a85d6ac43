//! Runners that share a results folder: a cell is claimed before it runs, so that two
//! processes (two local runs, a local run beside a SLURM array, two login-node runs) never
//! run the same cell, and a cell whose runner died is taken over.
//!
//! A claim is a POSIX record lock (`fcntl(F_SETLK)`, through rustix) on `<cell folder>.lock`,
//! beside the folder rather than in it, so that a damaged folder can be moved aside while
//! it is claimed. Record locks rather than `flock` because they are what network filesystems
//! implement: NFS carries them in its lock protocol (NLM for v3, natively in v4), Lustre with
//! its `flock` mount option. The kernel (or the NFS server, when the client goes away)
//! releases the lock when the process dies, so there is no stale-lock cleanup. They belong to
//! the process, so one process never claims a cell twice (its cells are distinct); the lock
//! file names its holder's host and pid, for messages.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use rustix::fs::{FlockOperation, fcntl_lock};

/// A claimed cell: held while this process works on it, released when dropped (or when the
/// process dies).
#[derive(Debug)]
pub struct Claim {
    _file: File,
}

/// Why a cell could not be claimed.
#[derive(Debug, thiserror::Error)]
pub enum ClaimError {
    /// Another process holds the claim; `holder` is "host pid" as it wrote them.
    #[error("running elsewhere ({holder})")]
    Elsewhere { holder: String },
    #[error("cannot claim the cell with {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
}

/// The lock file of the cell folder `cell_dir`.
#[must_use]
pub fn lock_path(cell_dir: &Path) -> PathBuf {
    let name = cell_dir.file_name().map_or_else(|| "cell".into(), |n| n.to_string_lossy().into_owned());
    cell_dir.with_file_name(format!("{name}.lock"))
}

/// Claims the cell at `cell_dir` now, or says who holds it.
pub fn try_claim(cell_dir: &Path) -> Result<Claim, ClaimError> {
    claim(cell_dir, false)
}

/// Claims the cell at `cell_dir`, waiting for its holder to finish or die.
pub fn wait_for(cell_dir: &Path) -> Result<Claim, ClaimError> {
    claim(cell_dir, true)
}

fn claim(cell_dir: &Path, wait: bool) -> Result<Claim, ClaimError> {
    let path = lock_path(cell_dir);
    let io = |source| ClaimError::Io { path: path.clone(), source };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let mut file =
        OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(io)?;
    let operation =
        if wait { FlockOperation::LockExclusive } else { FlockOperation::NonBlockingLockExclusive };
    if let Err(errno) = fcntl_lock(&file, operation) {
        if errno == rustix::io::Errno::AGAIN || errno == rustix::io::Errno::ACCESS {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = if holder.trim().is_empty() {
                "another process".to_owned()
            } else {
                holder.trim().to_owned()
            };
            return Err(ClaimError::Elsewhere { holder });
        }
        return Err(io(errno.into()));
    }
    let me = format!("host {}, pid {}", host_name(), std::process::id());
    file.set_len(0).and_then(|()| file.rewind()).and_then(|()| file.write_all(me.as_bytes())).map_err(io)?;
    Ok(Claim { _file: file })
}

/// This machine's host name (for messages only).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map_or_else(|_| "unknown host".into(), |h| h.trim().to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lock_file_sits_beside_the_cell_folder() {
        assert_eq!(lock_path(Path::new("/r/e/hopper/td3/seed0")), Path::new("/r/e/hopper/td3/seed0.lock"));
    }

    /// Record locks belong to the process, so the other claimant must be another process:
    /// this test binary, re-run as a child that claims the cell and waits.
    #[test]
    fn a_claim_held_by_another_process_is_refused_with_its_holder_and_released_when_it_dies() {
        if let Ok(dir) = std::env::var("C2HRL_TEST_CLAIM_AND_WAIT") {
            let _claim = try_claim(Path::new(&dir)).unwrap();
            std::fs::write(Path::new(&dir).with_extension("ready"), b"").unwrap();
            std::thread::sleep(std::time::Duration::from_secs(30));
            return;
        }
        let root = tempfile::tempdir().unwrap();
        let cell = root.path().join("seed0");
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "run::claim::tests::a_claim_held_by_another_process_is_refused_with_its_holder_and_released_when_it_dies", "--nocapture"])
            .env("C2HRL_TEST_CLAIM_AND_WAIT", &cell)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let ready = cell.with_extension("ready");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
        while !ready.exists() && std::time::Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        match try_claim(&cell) {
            Err(ClaimError::Elsewhere { holder }) => {
                assert!(holder.contains(&format!("pid {}", child.id())), "{holder}");
            }
            other => panic!("expected the child's claim, got {other:?}"),
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let claim = wait_for(&cell).unwrap();
        let text = std::fs::read_to_string(lock_path(&cell)).unwrap();
        assert!(text.contains(&format!("pid {}", std::process::id())), "{text}");
        drop(claim);
    }
}
