//! Write-then-rename: files appear at their destination only when complete.

use std::fs::{self, File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::RenderError;

/// Distinguishes temporary files created by one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A temporary file beside `dest`, removed on drop unless committed.
#[derive(Debug)]
pub(crate) struct TempPath {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl TempPath {
    /// Creates a fresh, empty temporary file in `dest`'s directory (so the
    /// final rename never crosses file systems) and opens it for writing.
    pub(crate) fn create(dest: &Path) -> Result<(Self, File), RenderError> {
        let name = dest
            .file_name()
            .ok_or_else(|| RenderError::BadArgument {
                path: dest.to_path_buf(),
                reason: "the path has no file name".into(),
            })?
            .to_string_lossy()
            .into_owned();
        let dir = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let tmp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(file) => {
                    let guard = TempPath {
                        tmp,
                        dest: dest.to_path_buf(),
                        committed: false,
                    };
                    return Ok((guard, file));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(source) => return Err(io_error(dest, source)),
            }
        }
    }

    /// The destination this temporary file will be renamed to.
    pub(crate) fn dest(&self) -> &Path {
        &self.dest
    }

    /// Flushes `file` to disk and renames the temporary file onto the
    /// destination, replacing any previous file there.
    pub(crate) fn commit(mut self, file: File) -> Result<(), RenderError> {
        file.sync_all().map_err(|e| io_error(&self.dest, e))?;
        drop(file);
        fs::rename(&self.tmp, &self.dest).map_err(|e| io_error(&self.dest, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Wraps an I/O error with the destination path.
pub(crate) fn io_error(path: &Path, source: std::io::Error) -> RenderError {
    RenderError::Io {
        path: path.to_path_buf(),
        source,
    }
}
