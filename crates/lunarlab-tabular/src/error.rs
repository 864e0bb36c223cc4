//! The crate's error types: one for the whole crate, one for checkpoints.

use std::path::PathBuf;

use lunarlab_env::{ConfigError, EnvError};
use thiserror::Error;

/// Everything that can go wrong while configuring, training or checkpointing
/// a tabular agent.
#[derive(Debug, Error)]
pub enum TabularError {
    /// A configuration value is out of range; names the TOML key.
    #[error("invalid config: {0}")]
    Config(ConfigError),
    /// The TOML text could not be parsed into a configuration.
    #[error("cannot parse {path}: {message}")]
    ConfigParse {
        /// Where the text came from (a file, or `<string>`).
        path: String,
        /// The parser's message (it names the line and the key).
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{action} {path}")]
    Io {
        /// What was being done ("cannot read", "cannot write").
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The environment refused a step.
    #[error("the environment refused a step")]
    Env(#[from] EnvError),
    /// The run seed is out of range.
    #[error("run seed {0} is out of range: run seeds must be below 2^32")]
    RunSeed(u64),
    /// A checkpoint could not be loaded.
    #[error("cannot load checkpoint {path}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: CheckpointError,
    },
}

/// What can be wrong with the bytes of a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CheckpointError {
    /// The file does not start with the checkpoint magic: it is not a
    /// lunarlab tabular checkpoint (or was mangled by a text-mode copy).
    #[error("not a lunarlab tabular checkpoint (bad magic header)")]
    NotACheckpoint,
    /// The file was written by a format version this build does not read.
    #[error(
        "checkpoint format version {found} is not supported (this build reads version {supported})"
    )]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },
    /// The file ends before its declared length.
    #[error("checkpoint is truncated: {needed} bytes needed, {available} present")]
    Truncated {
        /// Bytes the header or payload announced.
        needed: u64,
        /// Bytes actually present.
        available: u64,
    },
    /// The payload does not match its checksum: the file is corrupt.
    #[error(
        "checkpoint is corrupt: checksum {found:#018x} does not match the stored {stored:#018x}"
    )]
    Corrupt {
        /// Checksum stored in the header.
        stored: u64,
        /// Checksum of the payload as read.
        found: u64,
    },
    /// The payload passed its checksum but does not decode.
    #[error("checkpoint payload is malformed: {0}")]
    Malformed(String),
}
