//! Run folders: everything needed to reproduce, resume, evaluate and plot a
//! training run, in one directory.
//!
//! ```text
//! runs/NAME/
//!   run.toml            manifest: folder format, algorithm, seeds, lunarlab version, git commit, command
//!   config.toml         the fully resolved configuration (`lunarlab_train::RunConfig`)
//!   seed-0/
//!     episodes.csv      per-episode training log (`lunarlab_episode::EpisodeLog` rows)
//!     episodes.jsonl    the same, one JSON object per line
//!     validation.csv    greedy validation checks during training, if any (and .jsonl)
//!     best.safetensors  the best-validated network (DQN; tabular: best.bin)
//!     checkpoint.bin    the agent's checkpoint (format owned by the agent crate)
//!     model.safetensors the trained network (DQN)
//!     result.json       the held-out evaluation, episodes to 200, and the
//!                       size and sha256 of each file above the agent is
//!                       loaded from (checked before it is loaded)
//!     train.lock        locked by the process training the seed, naming it
//!   summary.json        the four metrics across seeds, per seed results
//!   eval.json           the latest `lunarlab eval`
//! ```
//!
//! Every file is written atomically (through `lunarlab-io`), so a crash or
//! Ctrl-C leaves the previous version or the new one, never a torn file. The
//! logs are rewritten whole at each checkpoint, so they always agree with the
//! checkpoint a resumed run starts from. An existing run is never replaced
//! unless asked. One process at a time trains a seed: it holds the seed's
//! `train.lock` ([`RunDir::try_lock_seed`]) as long as it does.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod result;

pub use lunarlab_io::{FileLock, Holder};
pub use result::{FileDigest, SeedResult, ValidationRow};

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The manifest file of a run folder.
pub const MANIFEST: &str = "run.toml";
/// The resolved configuration of a run.
pub const CONFIG: &str = "config.toml";
/// A finished seed's result, in its seed folder.
pub const RESULT: &str = "result.json";
/// The lock file of a seed folder, held by the process training the seed.
pub const SEED_LOCK: &str = "train.lock";

/// What went wrong with a run folder, always naming the path.
#[derive(Debug, Error)]
pub enum RunError {
    /// The folder exists and holds a run (or other files).
    #[error("{path} already exists; choose another --out, or pass --force to replace it")]
    Exists {
        /// The folder.
        path: PathBuf,
    },
    /// No run at this path.
    #[error(
        "no run at {path}: {MANIFEST} is missing (create one with `lunarlab train --out {path}`)"
    )]
    Missing {
        /// The folder.
        path: PathBuf,
    },
    /// Reading or writing failed.
    #[error("cannot read or write {path}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file a finished seed recorded is no longer the one it wrote.
    #[error("{path} is damaged: its seed's {RESULT} records {} bytes with sha256 {}, but the file has {} bytes with sha256 {}; restore it, or train the seed again", recorded.bytes, recorded.sha256, found.bytes, found.sha256)]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What `result.json` recorded.
        recorded: FileDigest,
        /// What the file is now.
        found: FileDigest,
    },
    /// A file exists but does not parse.
    #[error("{path} is not a valid {what}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What it should have been.
        what: &'static str,
        /// The parser's message.
        message: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The run-folder format this build writes and reads. Format 2 (lunarlab
/// 0.1 after the training seam) has one configuration vocabulary for both
/// families, one log row and one episode-seed rule; folders of format 1
/// (no `format` key) are refused with the command that retrains them.
pub const RUN_FORMAT: u32 = 2;

/// Who made a run and with what.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The run-folder format ([`RUN_FORMAT`]; 1 for folders without it).
    #[serde(default = "first_format")]
    pub format: u32,
    /// Algorithm name as given to `--algo`.
    pub algo: String,
    /// Heuristic mode (`off`, `vanishing`, `potential`).
    pub heuristic: String,
    /// Preset the configuration started from, if any.
    pub preset: Option<String>,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Version of lunarlab that made it.
    pub lunarlab_version: String,
    /// Git commit of the source it was built from ("unknown" outside git).
    pub git_commit: String,
    /// The command line.
    pub command: Vec<String>,
}

fn first_format() -> u32 {
    1
}

/// A run folder on disk.
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Creates a new run folder. An existing non-empty folder is refused
    /// unless `force`, in which case its contents are removed first.
    pub fn create(path: impl AsRef<Path>, force: bool) -> Result<RunDir, RunError> {
        let path = path.as_ref().to_path_buf();
        let occupied = std::fs::read_dir(&path).is_ok_and(|mut entries| entries.next().is_some());
        if occupied {
            if !force {
                return Err(RunError::Exists { path });
            }
            std::fs::remove_dir_all(&path).map_err(io(&path))?;
        }
        std::fs::create_dir_all(&path).map_err(io(&path))?;
        Ok(RunDir { path })
    }

    /// Opens an existing run (it must have a manifest).
    pub fn open(path: impl AsRef<Path>) -> Result<RunDir, RunError> {
        let path = path.as_ref().to_path_buf();
        if !path.join(MANIFEST).is_file() {
            return Err(RunError::Missing { path });
        }
        Ok(RunDir { path })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The folder of one seed, created if needed.
    pub fn seed_dir(&self, seed: u64) -> Result<PathBuf, RunError> {
        let dir = self.path.join(format!("seed-{seed}"));
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        Ok(dir)
    }

    /// Writes `value` as TOML to `name` in the run folder.
    pub fn write_toml<T: Serialize>(&self, name: &str, value: &T) -> Result<(), RunError> {
        let path = self.path.join(name);
        let text = toml::to_string_pretty(value).map_err(|e| RunError::Parse {
            path: path.clone(),
            what: "TOML value",
            message: e.to_string(),
        })?;
        lunarlab_io::write_atomic(&path, text.as_bytes()).map_err(io(&path))
    }

    /// Reads `name` from the run folder as TOML.
    pub fn read_toml<T: DeserializeOwned>(&self, name: &str) -> Result<T, RunError> {
        let path = self.path.join(name);
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        toml::from_str(&text).map_err(|e| RunError::Parse {
            path,
            what: "TOML file",
            message: e.to_string(),
        })
    }

    /// The manifest.
    pub fn manifest(&self) -> Result<Manifest, RunError> {
        self.read_toml(MANIFEST)
    }

    /// Writes `value` as pretty JSON to the relative path `name`.
    pub fn write_json<T: Serialize>(
        &self,
        name: impl AsRef<Path>,
        value: &T,
    ) -> Result<(), RunError> {
        let path = self.path.join(name);
        let mut text = serde_json::to_string_pretty(value).map_err(|e| RunError::Parse {
            path: path.clone(),
            what: "JSON value",
            message: e.to_string(),
        })?;
        text.push('\n');
        lunarlab_io::write_atomic(&path, text.as_bytes()).map_err(io(&path))
    }

    /// Reads the relative path `name` as JSON.
    pub fn read_json<T: DeserializeOwned>(&self, name: impl AsRef<Path>) -> Result<T, RunError> {
        let path = self.path.join(name);
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        serde_json::from_str(&text).map_err(|e| RunError::Parse {
            path,
            what: "JSON file",
            message: e.to_string(),
        })
    }

    /// A seed's `result.json`: `None` if the seed has not finished, an
    /// error if the file is there but does not parse (a damaged result is
    /// never taken for an unfinished seed by those who load its agent).
    pub fn read_result(&self, seed: u64) -> Result<Option<SeedResult>, RunError> {
        let name = Path::new(&format!("seed-{seed}")).join(RESULT);
        if !self.path.join(&name).exists() {
            return Ok(None);
        }
        self.read_json(name).map(Some)
    }

    /// Checks every file `result` recorded in seed `seed`'s folder against
    /// its size and checksum.
    pub fn verify_exports(&self, seed: u64, result: &SeedResult) -> Result<(), RunError> {
        let dir = self.path.join(format!("seed-{seed}"));
        result
            .exports
            .iter()
            .try_for_each(|(name, digest)| digest.verify(&dir.join(name)))
    }

    /// The size and checksum of each of `names` in seed `seed`'s folder,
    /// for its `result.json`.
    pub fn digests(
        &self,
        seed: u64,
        names: &[&str],
    ) -> Result<std::collections::BTreeMap<String, FileDigest>, RunError> {
        let dir = self.path.join(format!("seed-{seed}"));
        names
            .iter()
            .map(|&name| Ok((name.to_string(), FileDigest::of(&dir.join(name))?)))
            .collect()
    }

    /// Takes seed `seed`'s lock (creating its folder) if no process holds
    /// it; `Ok(Err(holder))` names the one that does.
    pub fn try_lock_seed(&self, seed: u64) -> Result<Result<FileLock, Holder>, RunError> {
        let path = self.seed_dir(seed)?.join(SEED_LOCK);
        FileLock::try_acquire(&path).map_err(io(&path))
    }

    /// Rewrites a seed's training log whole, as `episodes.csv` and
    /// `episodes.jsonl`, atomically.
    pub fn write_log<T: Serialize>(&self, seed: u64, rows: &[T]) -> Result<(), RunError> {
        self.write_rows(seed, "episodes", rows)
    }

    /// Reads a seed's training log from `episodes.jsonl`.
    pub fn read_log<T: DeserializeOwned>(&self, seed: u64) -> Result<Vec<T>, RunError> {
        self.read_rows(seed, "episodes")
    }

    /// Rewrites the table `stem` of a seed whole, as `stem.csv` and
    /// `stem.jsonl`, atomically.
    pub fn write_rows<T: Serialize>(
        &self,
        seed: u64,
        stem: &str,
        rows: &[T],
    ) -> Result<(), RunError> {
        let dir = self.seed_dir(seed)?;
        let csv_path = dir.join(format!("{stem}.csv"));
        let mut csv = csv::Writer::from_writer(Vec::new());
        for row in rows {
            csv.serialize(row).map_err(|e| RunError::Parse {
                path: csv_path.clone(),
                what: "CSV row",
                message: e.to_string(),
            })?;
        }
        let bytes = csv.into_inner().map_err(|e| RunError::Parse {
            path: csv_path.clone(),
            what: "CSV file",
            message: e.to_string(),
        })?;
        lunarlab_io::write_atomic(&csv_path, &bytes).map_err(io(&csv_path))?;

        let jsonl_path = dir.join(format!("{stem}.jsonl"));
        let mut lines = Vec::new();
        for row in rows {
            serde_json::to_writer(&mut lines, row).map_err(|e| RunError::Parse {
                path: jsonl_path.clone(),
                what: "JSON line",
                message: e.to_string(),
            })?;
            lines.push(b'\n');
        }
        lunarlab_io::write_atomic(&jsonl_path, &lines).map_err(io(&jsonl_path))
    }

    /// Reads the table `stem` of a seed from `stem.jsonl`.
    pub fn read_rows<T: DeserializeOwned>(
        &self,
        seed: u64,
        stem: &str,
    ) -> Result<Vec<T>, RunError> {
        let path = self
            .path
            .join(format!("seed-{seed}"))
            .join(format!("{stem}.jsonl"));
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        text.lines()
            .enumerate()
            .filter(|(_, line)| !line.trim().is_empty())
            .map(|(i, line)| {
                serde_json::from_str(line).map_err(|e| RunError::Parse {
                    path: path.clone(),
                    what: "log line",
                    message: format!("line {}: {e}", i + 1),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Row {
        episode: u64,
        score: f64,
        loss: Option<f64>,
    }

    fn manifest() -> Manifest {
        Manifest {
            format: RUN_FORMAT,
            algo: "dqn".into(),
            heuristic: "vanishing".into(),
            preset: Some("table1-dqn-heuristic".into()),
            seeds: vec![0, 1],
            lunarlab_version: "0.1.0".into(),
            git_commit: "abc".into(),
            command: vec!["lunarlab".into(), "train".into()],
        }
    }

    #[test]
    fn a_run_round_trips_its_manifest_and_logs() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(dir.path().join("r"), false).unwrap();
        run.write_toml(MANIFEST, &manifest()).unwrap();
        let rows = vec![
            Row {
                episode: 0,
                score: -120.5,
                loss: None,
            },
            Row {
                episode: 1,
                score: 33.25,
                loss: Some(0.5),
            },
        ];
        run.write_log(0, &rows).unwrap();
        let reopened = RunDir::open(run.path()).unwrap();
        assert_eq!(reopened.manifest().unwrap(), manifest());
        assert_eq!(reopened.read_log::<Row>(0).unwrap(), rows);
        let csv = std::fs::read_to_string(run.path().join("seed-0/episodes.csv")).unwrap();
        assert_eq!(csv, "episode,score,loss\n0,-120.5,\n1,33.25,0.5\n");
    }

    #[test]
    fn existing_runs_are_kept_unless_forced_and_missing_ones_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r");
        let run = RunDir::create(&path, false).unwrap();
        run.write_toml(MANIFEST, &manifest()).unwrap();
        let err = RunDir::create(&path, false).unwrap_err();
        assert!(err.to_string().contains("--force"), "{err}");
        assert!(
            path.join(MANIFEST).exists(),
            "refusing leaves the run untouched"
        );
        RunDir::create(&path, true).unwrap();
        assert!(!path.join(MANIFEST).exists());
        let err = RunDir::open(dir.path().join("nope")).unwrap_err();
        assert!(
            err.to_string().contains("nope") && err.to_string().contains(MANIFEST),
            "{err}"
        );
    }

    #[test]
    fn corrupt_files_are_reported_with_their_path() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(dir.path().join("r"), false).unwrap();
        std::fs::write(run.path().join(MANIFEST), "algo = [").unwrap();
        let err = run.manifest().unwrap_err();
        assert!(err.to_string().contains("run.toml"), "{err}");
        run.seed_dir(3).unwrap();
        std::fs::write(
            run.path().join("seed-3/episodes.jsonl"),
            "{\"episode\":0,\"score\":1.0,\"loss\":null}\n{bad\n",
        )
        .unwrap();
        let err = run.read_log::<Row>(3).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }
}
