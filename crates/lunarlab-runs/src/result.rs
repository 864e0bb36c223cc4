//! What a finished seed of a run amounts to: the seed's `result.json`, and
//! the checksums it keeps of the files the seed exported.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use lunarlab_eval::Evaluation;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::RunError;

/// What one seed ended with.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedResult {
    /// The run seed.
    pub seed: u64,
    /// Episodes trained.
    pub episodes: u64,
    /// Environment steps trained.
    pub env_steps: u64,
    /// Episodes and env steps when the 100-episode mean first reached 200.
    pub solved_at: Option<(u64, u64)>,
    /// The validation check whose weights were evaluated, when the run
    /// selects its best-validated weights.
    #[serde(default)]
    pub selected: Option<ValidationRow>,
    /// The files a trained agent is loaded from (its checkpoint, exported
    /// model and best-validated policy), by name in the seed folder, with
    /// their size and checksum when the seed finished: loading refuses one
    /// that has changed since, rather than act with damaged weights. Empty
    /// in results written before lunarlab recorded them, which load
    /// unchecked.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub exports: BTreeMap<String, FileDigest>,
    /// The held-out evaluation.
    pub evaluation: Evaluation,
}

/// A file's size and SHA-256, as a finished seed records its exports.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileDigest {
    /// Its length in bytes (a truncated file shows here first).
    pub bytes: u64,
    /// Its SHA-256, in lowercase hex.
    pub sha256: String,
}

impl FileDigest {
    /// The size and SHA-256 of the file at `path`, read in pieces so that a
    /// large checkpoint is never held in memory twice.
    pub fn of(path: &Path) -> Result<FileDigest, RunError> {
        let io = |source| RunError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(io)?;
        let mut hasher = Sha256::new();
        let mut buffer = vec![0u8; 1 << 16];
        let mut bytes = 0u64;
        loop {
            let n = file.read(&mut buffer).map_err(io)?;
            if n == 0 {
                break;
            }
            hasher.update(&buffer[..n]);
            bytes += n as u64;
        }
        let sha256 = hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        Ok(FileDigest { bytes, sha256 })
    }

    /// Checks that the file at `path` is still the one this digest was
    /// taken of.
    pub fn verify(&self, path: &Path) -> Result<(), RunError> {
        let found = FileDigest::of(path)?;
        if found != *self {
            return Err(RunError::Damaged {
                path: path.to_path_buf(),
                recorded: self.clone(),
                found,
            });
        }
        Ok(())
    }
}

/// One greedy validation check during training (a row of
/// `validation.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValidationRow {
    /// Training episodes done when it ran.
    pub episode: u64,
    /// Training environment steps done when it ran.
    pub env_steps: u64,
    /// Mean score over the validation episodes it played.
    pub score: f64,
    /// Fraction of them scoring at least 200.
    pub success: f64,
    /// Validation episodes played when racing (`[validation.race]`)
    /// stopped the check before its last one, because it could no longer
    /// plausibly beat the best full check; then `score` and `success` are
    /// over these first episodes only, and the check can never be the
    /// best. Empty (`None`) for a check that played every episode, as
    /// every check did before racing existed, so older files load as full
    /// checks.
    #[serde(default)]
    pub played: Option<u32>,
    /// Environment steps the check's episodes took: what it cost, in a
    /// measure that does not depend on the machine (`None` in files
    /// written before it was recorded).
    #[serde(default)]
    pub steps: Option<u64>,
}

impl ValidationRow {
    /// Whether the check played every validation episode (only such a
    /// check can be the best, and so be selected).
    pub fn is_full(&self) -> bool {
        self.played.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_digest_is_the_files_sha256_and_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.safetensors");
        std::fs::write(&path, b"abc").unwrap();
        let digest = FileDigest::of(&path).unwrap();
        assert_eq!(
            digest,
            FileDigest {
                bytes: 3,
                sha256: "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad".into(),
            }
        );
        digest.verify(&path).unwrap();
    }

    #[test]
    fn a_truncated_file_is_refused_with_both_checksums() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.safetensors");
        std::fs::write(&path, b"abcdef").unwrap();
        let digest = FileDigest::of(&path).unwrap();
        std::fs::write(&path, b"abc").unwrap();
        let err = digest.verify(&path).unwrap_err().to_string();
        for part in [
            path.display().to_string(),
            digest.sha256.clone(),
            FileDigest::of(&path).unwrap().sha256,
            "6 bytes".into(),
            "3 bytes".into(),
        ] {
            assert!(err.contains(&part), "{part} missing from: {err}");
        }
    }

    #[test]
    fn a_check_written_before_racing_loads_as_a_full_check() {
        let old = r#"{"episode":30,"env_steps":2746,"score":-304.0,"success":0.0}"#;
        let row: ValidationRow = serde_json::from_str(old).unwrap();
        assert!(row.is_full());
        assert_eq!((row.played, row.steps), (None, None));
        let raced = r#"{"episode":60,"env_steps":6008,"score":-573.2,"success":0.0,"played":5,"steps":812}"#;
        let row: ValidationRow = serde_json::from_str(raced).unwrap();
        assert!(!row.is_full());
        assert_eq!((row.played, row.steps), (Some(5), Some(812)));
    }
}
