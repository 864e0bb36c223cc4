//! [`AcError`]: everything that can go wrong in this crate, said plainly.

use lunarlab_env::{ConfigError, EnvError};
use lunarlab_nn::NnError;
use lunarlab_shaping::ShapingError;
use thiserror::Error;

/// An error of configuration, training, or checkpoint I/O.
#[derive(Debug, Error)]
pub enum AcError {
    /// A configuration value is out of range.
    #[error("invalid continuous-agent config: {0}")]
    Config(ConfigError),
    /// The TOML could not be parsed (unknown key, wrong type, syntax).
    #[error("cannot parse continuous-agent config: {0}")]
    ConfigParse(String),
    /// The heuristic configuration is out of range.
    #[error(transparent)]
    Shaping(#[from] ShapingError),
    /// The environment refused a step.
    #[error("the environment refused a step")]
    Env(#[from] EnvError),
    /// The network code refused: a network of the wrong shape, a kernel
    /// path this CPU cannot run, a checkpoint or weights file that cannot
    /// be used.
    #[error(transparent)]
    Nn(#[from] NnError),
    /// A loss became NaN or infinite; training stopped.
    #[error(
        "training diverged: the {what} loss became {loss} at update {update} (episode {episode}, env step {env_step}); \
         the last checkpoint written, if any, is the last good state"
    )]
    NonFiniteLoss {
        /// Which loss: `critic` or `actor`.
        what: &'static str,
        /// The loss value (NaN or infinite).
        loss: f32,
        /// Updates done before this one.
        update: u64,
        /// The episode in progress (0-based).
        episode: u64,
        /// Environment steps taken so far.
        env_step: u64,
    },
    /// `guide.demos` names a file, but its episodes were not handed over.
    #[error(
        "guide.demos = {0:?}: its demonstrations were not loaded (AcLearner::set_demonstrations)"
    )]
    DemosMissing(String),
    /// The demonstrations handed over cannot be taken: too few, or of
    /// the other kind of action.
    #[error(transparent)]
    Demos(#[from] lunarlab_demos::TakeError),
    /// The run seed is out of range.
    #[error("run seed {0} is out of range: run seeds must be below 2^32")]
    Seed(u64),
}
