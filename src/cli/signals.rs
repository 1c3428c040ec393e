//! SIGINT and SIGTERM stop long commands between units of work, which are
//! saved; the command then says how to go on and exits with code 130.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// SIGINT and SIGTERM set the flag; the caller stops after `unit` (the
/// work in flight, "the generation in flight"), which it saves, and the
/// first signal says so at once. A second signal exits at once: what was
/// saved last is whole.
pub fn catch(unit: &'static str) -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    // Fails only if a handler is already installed (a second call in one process).
    let _ = ctrlc::set_handler(move || {
        if set.swap(true, Ordering::SeqCst) {
            eprintln!("gpu-align: second interrupt, exiting now; what was saved last is whole");
            std::process::exit(130);
        }
        eprintln!(
            "gpu-align: interrupt: stopping after {unit}, which is then saved; \
             interrupt again (Ctrl-C, or SIGTERM) to exit now and lose only that work"
        );
    });
    flag
}
