//! Stopping long jobs at a safe point (the end of the current episode, where
//! a checkpoint can be written).
//!
//! * Ctrl-C (SIGINT): the first press asks the job to stop; a second exits at
//!   once, without a checkpoint.
//! * SIGTERM (what Slurm sends before a time limit or a preemption, and what
//!   `kill` sends): asks the job to stop, however often it comes, so that a
//!   signal delivered both to a task and by its script stops it only once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, LazyLock};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static TERMINATE: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));

/// Installs the handlers. Call once, before a long job starts.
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
    let terminate =
        signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&TERMINATE));
    if let Err(err) = terminate {
        eprintln!("warning: cannot catch SIGTERM ({err}); a terminated run resumes from its last periodic checkpoint");
    }
}

/// Whether a stop was asked for (Ctrl-C or SIGTERM).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst) || TERMINATE.load(Ordering::SeqCst)
}
