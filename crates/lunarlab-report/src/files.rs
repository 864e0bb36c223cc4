//! The figure files beside the report: which are animations, and checking
//! that each one named in the report is there before a writer refers to it,
//! so a report never ships with a broken picture.

use std::path::{Path, PathBuf};

use crate::{Figure, ReportError};

/// Whether a path names a GIF (by extension, any case). GIFs are linked
/// from the page rather than embedded: they are large, and a browser plays
/// them from the file as well as from a data URI.
pub(crate) fn is_gif(path: &str) -> bool {
    Path::new(path)
        .extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("gif"))
}

/// `dir/relative`, if it is an existing file; [`ReportError::MissingFigure`]
/// otherwise.
pub(crate) fn existing_file(dir: &Path, relative: &str) -> Result<PathBuf, ReportError> {
    let path = dir.join(relative);
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_file() => Ok(path),
        Ok(_) => Err(ReportError::MissingFigure {
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file"),
            path,
        }),
        Err(source) => Err(ReportError::MissingFigure { path, source }),
    }
}

/// The bytes of `dir/relative`, or [`ReportError::MissingFigure`].
pub(crate) fn read_figure(dir: &Path, relative: &str) -> Result<Vec<u8>, ReportError> {
    let path = existing_file(dir, relative)?;
    std::fs::read(&path).map_err(|source| ReportError::MissingFigure { path, source })
}

/// Checks that a figure's linked file, if it has one, exists.
pub(crate) fn check_link(dir: &Path, figure: &Figure) -> Result<(), ReportError> {
    match &figure.link {
        Some(link) => existing_file(dir, link).map(drop),
        None => Ok(()),
    }
}
