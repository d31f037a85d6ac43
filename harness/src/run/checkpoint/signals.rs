//! SIGTERM and SIGINT as stop requests: the first one sets a flag that every running cell
//! checks before each environment step, so each writes a checkpoint and the run exits; a
//! second one ends the process at once. SLURM sends SIGTERM 120 s before a time limit kills a
//! job (`--signal=B:TERM@120` in the generated script), a laptop user presses Ctrl-C.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use signal_hook::consts::{SIGINT, SIGTERM};

/// The process-wide stop flag (false until a handled signal arrives).
pub fn stop_flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Routes SIGTERM and SIGINT to [`stop_flag`] (a second one exits with 128 + signal).
pub fn install() -> std::io::Result<()> {
    let flag = stop_flag();
    for signal in [SIGTERM, SIGINT] {
        // Registered first, so it sees the flag as the previous signal left it.
        signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(flag))?;
        signal_hook::flag::register(signal, Arc::clone(flag))?;
    }
    Ok(())
}
