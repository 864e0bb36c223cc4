//! The sections every agent's configuration shares, `[heuristic]` and
//! `[env]`, checked once for both families.

use lunarlab_env::{EnvError, LunarLanderConfig};
use lunarlab_shaping::HeuristicConfig;

/// A key of a shared section out of range: its dotted name
/// (`heuristic.decay`, `env.gravity`), the value given and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidKey {
    /// The dotted key.
    pub key: String,
    /// The value given.
    pub value: String,
    /// What is accepted.
    pub allowed: &'static str,
}

/// Checks an agent's `[heuristic]` and `[env]`: every value in range, and
/// discrete actions (the agents choose among four).
pub fn check_shared_sections(
    heuristic: &HeuristicConfig,
    env: &LunarLanderConfig,
) -> Result<(), InvalidKey> {
    heuristic.validate().map_err(|e| InvalidKey {
        key: format!("heuristic.{}", e.key),
        value: e.value.to_string(),
        allowed: e.allowed,
    })?;
    env.validate().map_err(|e| match e {
        EnvError::Config {
            field,
            value,
            allowed,
        } => InvalidKey {
            key: format!("env.{field}"),
            value: value.to_string(),
            allowed,
        },
        other => InvalidKey {
            key: "env".into(),
            value: other.to_string(),
            allowed: "gymnasium's ranges",
        },
    })?;
    if env.continuous {
        return Err(InvalidKey {
            key: "env.continuous".into(),
            value: "true".into(),
            allowed: "false (the agents choose among the four discrete actions)",
        });
    }
    Ok(())
}
