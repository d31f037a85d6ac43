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

fn has_mujoco(dir: &Path) -> bool {
    dir.join("libmujoco.so").exists()
}
