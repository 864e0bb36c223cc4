//! Writing one file of the report (or of a reproduction beside it),
//! making its folders, and compressing one.

use std::path::{Path, PathBuf};

use crate::PaperError;

/// Writes `bytes` to `out/name` atomically.
pub fn write_file(out: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, PaperError> {
    let path = out.join(name);
    lunarlab_io::write_atomic(&path, bytes).map_err(|source| PaperError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Makes the folders `dirs` under `out`.
pub fn create_dirs(out: &Path, dirs: &[&str]) -> Result<(), PaperError> {
    for dir in dirs {
        let path = out.join(dir);
        std::fs::create_dir_all(&path).map_err(|source| PaperError::Create { path, source })?;
    }
    Ok(())
}

/// `bytes` gzip-compressed (deterministically: no file name or time in
/// the header), so the training log of a full run is small enough to
/// commit beside the report that links it.
pub(crate) fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes).expect("writing to memory");
    encoder.finish().expect("writing to memory")
}
