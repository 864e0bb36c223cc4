//! Ctrl-C: the first press asks long jobs to stop at the next safe point
//! (the end of the current episode, where a checkpoint can be written); a
//! second press exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Installs the handler. Call once, before a long job starts.
pub fn install() {
    let installed = ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted again: exiting without a checkpoint");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: finishing the current episode and writing a checkpoint (Ctrl-C again to abort)");
    });
    if let Err(err) = installed {
        eprintln!("warning: cannot catch Ctrl-C ({err}); an interrupted run resumes from its last periodic checkpoint");
    }
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
