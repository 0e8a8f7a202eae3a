//! Ctrl-C and SIGTERM: a run stops after the chunk in flight, its rows written; while nothing
//! is in flight that a stop would lose (a shader compiling), it stops at once.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Set by Ctrl-C / SIGTERM: the run stops after the chunk in flight.
pub(crate) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Sections under way in which an interrupt may end the process at once.
static IMMEDIATE: AtomicUsize = AtomicUsize::new(0);

/// Exit code of an interrupted run.
pub(crate) const EXIT_INTERRUPTED: i32 = 130;

/// Installs the handler (once).
pub fn install_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            // A second signal: the user insists; or nothing is in flight to finish.
            if INTERRUPTED.swap(true, Ordering::SeqCst) || IMMEDIATE.load(Ordering::SeqCst) > 0 {
                eprintln!("interrupted");
                std::process::exit(EXIT_INTERRUPTED);
            }
        });
    });
}

/// Whether an interrupt has been asked for.
pub(crate) fn requested() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Runs `f` (a long call that cannot look at [`requested`], such as a shader compile, with no
/// row in flight) so that an interrupt during it ends the process at once.
pub(crate) fn immediately<T>(f: impl FnOnce() -> T) -> T {
    IMMEDIATE.fetch_add(1, Ordering::SeqCst);
    if requested() {
        std::process::exit(EXIT_INTERRUPTED);
    }
    let out = f();
    IMMEDIATE.fetch_sub(1, Ordering::SeqCst);
    out
}
