//! Links Debian's MuJoCo 2.2.2 (`libmujoco-dev`), or the one in `$MUJOCO_LIB_DIR`.
//!
//! A missing library is a build error that names the fix, instead of the linker's
//! `unable to find library -lmujoco`.

use std::env;
use std::path::{Path, PathBuf};

/// Where Debian (and most distributions) put the linkable `libmujoco.so`.
const SYSTEM_LIB_DIRS: &[&str] =
    &["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/local/lib"];

fn main() {
    record_provenance();
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    let custom = env::var_os("MUJOCO_LIB_DIR").map(PathBuf::from);
    let candidates: Vec<PathBuf> = match &custom {
        Some(dir) => vec![dir.clone()],
        None => SYSTEM_LIB_DIRS.iter().map(PathBuf::from).collect(),
    };
    let Some(dir) = candidates.iter().find(|d| has_mujoco(d)) else {
        let searched: Vec<String> = candidates.iter().map(|d| d.display().to_string()).collect();
        panic!(
            "\n\nlibmujoco.so (MuJoCo 2.2.2) not found in {}.\n\
             Fix: run `just setup` (or `scripts/setup.sh`), which installs Debian's libmujoco-dev,\n\
             or point MUJOCO_LIB_DIR at a folder holding libmujoco.so.\n",
            searched.join(", ")
        );
    };
    println!("cargo:rustc-link-search=native={}", dir.display());
    println!("cargo:rustc-link-lib=dylib=mujoco");
    if custom.is_some() {
        // A non-system folder is not on the loader's path; remember it in the binary.
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}

/// The git commit, whether the tree had uncommitted changes, and the compiler, as of this build;
/// every results folder records them (`meta.json`). "unknown" where git is not available.
fn record_provenance() {
    let root = Path::new(&env::var("CARGO_MANIFEST_DIR").unwrap_or_default()).join("..");
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(&root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
        .map_or("unknown".into(), |s| (!s.is_empty()).to_string());
    let rustc = env::var("RUSTC")
        .ok()
        .and_then(|rustc| std::process::Command::new(rustc).arg("--version").output().ok());
    let rustc = rustc.map_or("unknown".into(), |o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    println!("cargo:rustc-env=C2HRL_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=C2HRL_GIT_DIRTY={dirty}");
    println!("cargo:rustc-env=C2HRL_RUSTC={rustc}");
    for watched in [".git/HEAD", ".git/index", ".git/refs/heads"] {
        println!("cargo:rerun-if-changed={}", root.join(watched).display());
    }
}

fn has_mujoco(dir: &Path) -> bool {
    dir.join("libmujoco.so").exists()
}
