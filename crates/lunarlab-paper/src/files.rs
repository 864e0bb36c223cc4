//! Writing one file of the report.

use std::path::{Path, PathBuf};

use crate::PaperError;

/// Writes `bytes` to `out/name` atomically.
pub(crate) fn write_file(out: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, PaperError> {
    let path = out.join(name);
    lunarlab_io::write_atomic(&path, bytes).map_err(|source| PaperError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}
