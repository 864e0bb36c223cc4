//! Writing one file of the report, and compressing one.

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

/// `bytes` gzip-compressed (deterministically: no file name or time in
/// the header), so the training log of a full run is small enough to
/// commit beside the report that links it.
pub(crate) fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes).expect("writing to memory");
    encoder.finish().expect("writing to memory")
}
