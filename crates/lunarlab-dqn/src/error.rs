//! [`DqnError`]: everything that can go wrong in this crate, said plainly.

use std::path::PathBuf;

use lunarlab_env::{ConfigError, EnvError};
use lunarlab_nn::NnError;
use lunarlab_shaping::ShapingError;
use thiserror::Error;

/// An error of configuration, training, or checkpoint I/O.
#[derive(Debug, Error)]
pub enum DqnError {
    /// A configuration value is out of range.
    #[error("invalid DQN config: {0}")]
    Config(ConfigError),
    /// The TOML could not be parsed (unknown key, wrong type, syntax).
    #[error("cannot parse DQN config: {0}")]
    ConfigParse(String),
    /// The heuristic configuration is out of range.
    #[error(transparent)]
    Shaping(#[from] ShapingError),
    /// The environment refused a step.
    #[error("the environment refused a step")]
    Env(#[from] EnvError),
    /// A network of the wrong shape was given or loaded.
    #[error("network shape mismatch: {0}")]
    Shape(String),
    /// The network code refused: a network of the wrong shape, a
    /// `LUNARLAB_KERNELS` this build or CPU cannot run, or a checkpoint or
    /// weights file that is unreadable, corrupt or does not fit this run.
    #[error(transparent)]
    Nn(#[from] NnError),
    /// The loss became NaN or infinite; training stopped.
    #[error(
        "training diverged: the loss became {loss} at update {update} (episode {episode}, env step {env_step}); \
         the last checkpoint written, if any, is the last good state"
    )]
    NonFiniteLoss {
        /// The loss value (NaN or infinite).
        loss: f32,
        /// Updates done before this one.
        update: u64,
        /// The episode in progress (0-based).
        episode: u64,
        /// Environment steps taken so far.
        env_step: u64,
    },
    /// A file could not be read or written.
    #[error("{action} {path}")]
    Io {
        /// What was being done ("cannot read", "cannot write").
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The run seed is out of range.
    #[error("run seed {0} is out of range: run seeds must be below 2^32")]
    Seed(u64),
    /// `guide.demos` names a file, but its episodes were not handed over.
    #[error(
        "guide.demos = {0:?}: its demonstrations were not loaded (DqnLearner::set_demonstrations)"
    )]
    DemosMissing(String),
    /// The demonstrations handed over cannot be taken: too few, or of
    /// the other kind of action.
    #[error(transparent)]
    Demos(#[from] lunarlab_demos::TakeError),
}
