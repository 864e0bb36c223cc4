//! The reproduction as a data file beside its report ([`DATA_FILE`]):
//! gzip-compressed JSON, deterministic (no file name or time in the
//! header, fields in a fixed order), from which the report is rendered
//! again without training.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::files::{gzip, write_file};
use crate::model::Reproduction;
use crate::PaperError;

/// Where a reproduction's data goes, relative to its report.
pub const DATA_FILE: &str = "data/reproduction.json.gz";

/// Writes `r` as `out`'s [`DATA_FILE`] and returns its path.
pub(crate) fn write_data(r: &Reproduction, out: &Path) -> Result<PathBuf, PaperError> {
    let json = serde_json::to_vec(r).map_err(|source| PaperError::Serialise {
        path: out.join(DATA_FILE),
        source,
    })?;
    write_file(out, DATA_FILE, &gzip(&json))
}

/// The reproduction `out`'s [`DATA_FILE`] holds; a missing file is an
/// error that says how to make it.
pub fn read_data(out: &Path) -> Result<Reproduction, PaperError> {
    let path = out.join(DATA_FILE);
    let file = match std::fs::File::open(&path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(PaperError::NoData {
                path,
                out: out.to_path_buf(),
            })
        }
        Err(source) => return Err(PaperError::Read { path, source }),
    };
    let mut json = Vec::new();
    flate2::read::GzDecoder::new(file)
        .read_to_end(&mut json)
        .map_err(|source| PaperError::Read {
            path: path.clone(),
            source,
        })?;
    serde_json::from_slice(&json).map_err(|source| PaperError::Parse { path, source })
}

#[cfg(test)]
mod tests {
    use super::{read_data, DATA_FILE};
    use crate::PaperError;

    #[test]
    fn a_missing_data_file_names_itself_and_how_to_make_it() {
        let dir = tempfile::tempdir().unwrap();
        let err = read_data(dir.path()).unwrap_err();
        assert!(matches!(err, PaperError::NoData { .. }), "{err}");
        let text = err.to_string();
        assert!(text.contains(DATA_FILE), "{text}");
        assert!(text.contains("lunarlab reproduce"), "{text}");
    }

    #[test]
    fn a_data_file_that_is_not_a_reproduction_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let dir = dir.path();
        let path = dir.join(DATA_FILE);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, crate::files::gzip(b"{\"preset\": 1}")).unwrap();
        let err = read_data(dir).unwrap_err();
        assert!(matches!(err, PaperError::Parse { .. }), "{err}");
        assert!(err.to_string().contains(DATA_FILE), "{err}");
    }
}
