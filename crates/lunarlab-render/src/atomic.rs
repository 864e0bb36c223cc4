//! Write-then-rename through `lunarlab-io`: files appear at their
//! destination only when complete.

use std::path::Path;

use lunarlab_io::AtomicFile;

use crate::RenderError;

/// Starts an atomic write of `dest`; fails at once if its directory is
/// missing or not writable.
pub(crate) fn create(dest: &Path) -> Result<AtomicFile, RenderError> {
    AtomicFile::create(dest).map_err(|e| io_error(dest, e))
}

/// Wraps an I/O error with the destination path.
pub(crate) fn io_error(path: &Path, source: std::io::Error) -> RenderError {
    RenderError::Io {
        path: path.to_path_buf(),
        source,
    }
}
