//! [`NnError`]: what can go wrong in the network code, said plainly.

use std::path::PathBuf;

use thiserror::Error;

/// A network of the wrong shape, a kernel path this CPU cannot run, or a
/// checkpoint or weights file that cannot be read, written or used.
#[derive(Debug, Error)]
pub enum NnError {
    /// A network of the wrong shape was asked for or given.
    #[error("network shape mismatch: {0}")]
    Shape(String),
    /// `LUNARLAB_KERNELS` names a kernel path this build or CPU cannot run.
    #[error("LUNARLAB_KERNELS = {value:?}: {reason}")]
    Kernels {
        /// The value given.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// A checkpoint or weights file is unreadable, truncated, corrupt, of
    /// another format version, or does not fit this run.
    #[error("bad checkpoint {path}: {reason}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{action} {path}")]
    Io {
        /// What was being done ("cannot read", "cannot write").
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}
