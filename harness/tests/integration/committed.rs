//! The committed cells stay valid: every complete cell under `reports/*/runs` has the
//! configuration hash this build resolves for it. A change meant only to refactor or speed up
//! must keep them (a new key is left out of a cell's record while it holds the value the cell
//! had before); a change meant to move numbers makes them stale, and then they are rerun.

use std::path::{Path, PathBuf};

use harness::experiment::{Experiment, PAPER_PROFILE};
use harness::run::results::{cell_dir, read_meta};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the harness is a workspace member").to_path_buf()
}

/// (experiment file, folder of its committed runs) of every committed report made from cells.
const COMMITTED: [(&str, &str); 2] = [
    ("experiments/claims.toml", "reports/claims-300k/runs"),
    ("experiments/fidelity.toml", "reports/fidelity-100k/runs"),
];

#[test]
fn every_committed_cell_has_the_hash_this_build_resolves() {
    let root = workspace();
    let mut checked = 0;
    let mut stale = Vec::new();
    for (file, runs) in COMMITTED {
        let experiment = Experiment::load(&root.join(file), PAPER_PROFILE).unwrap();
        for cell in &experiment.cells {
            let dir = cell_dir(&root.join(runs), &experiment.results_name, cell);
            let Some(meta) = read_meta(&dir) else { continue };
            checked += 1;
            if meta.config_hash != experiment.resolved(cell).hash() {
                stale.push(format!("{}", dir.display()));
            }
        }
    }
    assert!(checked >= 60, "only {checked} committed cells found");
    assert!(
        stale.is_empty(),
        "committed cells whose configuration this build resolves differently (stale: if the change is meant \
         to move their numbers, rerun them; if not, keep their hashes): {stale:#?}"
    );
}
