//! The one error type of the environment crate.

use thiserror::Error;

/// A configuration value out of its range: the key that holds it, the value
/// given and what is allowed. The one shape of a configuration error in
/// lunarlab: the environment's, the heuristic's, the agents' and the runs'
/// errors each carry one, under their own prefix.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{key} = {value} is out of range; allowed: {allowed}")]
pub struct ConfigError {
    /// The key (dotted for tables: `heuristic.decay`, `env.gravity`).
    pub key: String,
    /// The value given, as written.
    pub value: String,
    /// What is accepted.
    pub allowed: String,
}

impl ConfigError {
    /// `key = value` is out of range; `allowed` says what is not.
    pub fn new(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> ConfigError {
        ConfigError {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// `Ok` if `ok`, else the error naming `key`, its `value` and what is
    /// `allowed`: how every configuration checks a value.
    pub fn check(
        ok: bool,
        key: &str,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Result<(), ConfigError> {
        match ok {
            true => Ok(()),
            false => Err(ConfigError::new(key, value, allowed)),
        }
    }

    /// The same error with its key inside `table` (`decay` becomes
    /// `heuristic.decay`).
    pub fn in_table(self, table: &str) -> ConfigError {
        ConfigError {
            key: format!("{table}.{}", self.key),
            ..self
        }
    }
}

/// Everything that can go wrong when building or stepping a Lunar Lander.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnvError {
    /// A configuration value is out of range.
    #[error("invalid config: {0}")]
    Config(ConfigError),
    /// A discrete action outside 0..=3.
    #[error("invalid action {0}: discrete actions are 0 (noop), 1 (left), 2 (main), 3 (right)")]
    DiscreteActionOutOfRange(i64),
    /// A continuous action with a NaN or infinite component.
    #[error("invalid action [{0}, {1}]: continuous actions must be finite numbers")]
    NonFiniteAction(f64, f64),
    /// A discrete action given to a continuous environment or the reverse.
    #[error("wrong action kind: this environment is {expected}, got a {got} action")]
    WrongActionKind {
        /// The environment's action kind.
        expected: &'static str,
        /// The kind of action that was passed.
        got: &'static str,
    },
    /// `step` was called before the first `reset`.
    #[error("step called before reset: call reset(seed) first")]
    StepBeforeReset,
    /// `step` was called after the episode ended.
    #[error("the episode is over (terminated or truncated): call reset before stepping again")]
    EpisodeOver,
    /// A vector environment with auto-reset disabled was asked to step a
    /// copy whose episode is over.
    #[error("sub-environment {index}'s episode is over and autoreset is disabled: reset it (reset with a mask selecting it) before stepping it again")]
    CopyEpisodeOver {
        /// The copy's index.
        index: usize,
    },
    /// A vector environment was built from copies of different configurations.
    #[error("the sub-environments of a vector environment must share one configuration")]
    MixedConfigs,
    /// A vector environment got the wrong number of actions or seeds.
    #[error("expected {expected} {what} (one per sub-environment), got {got}")]
    BatchSize {
        /// What was counted ("actions" or "seeds").
        what: &'static str,
        /// Number of sub-environments.
        expected: usize,
        /// Number given.
        got: usize,
    },
}
