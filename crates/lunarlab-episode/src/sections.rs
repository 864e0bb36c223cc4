//! The sections every agent's configuration shares, `[heuristic]` and
//! `[env]`, checked once for every family.

use lunarlab_env::{ConfigError, EnvError, LunarLanderConfig};
use lunarlab_shaping::HeuristicConfig;

/// Checks an agent's `[heuristic]` and `[env]`: every value in range, and
/// the kind of action the agent takes (`continuous_actions`: gymnasium's
/// Box, else the four discrete actions). The error's key is dotted
/// (`heuristic.decay`, `env.gravity`).
pub fn check_shared_sections(
    heuristic: &HeuristicConfig,
    env: &LunarLanderConfig,
    continuous_actions: bool,
) -> Result<(), ConfigError> {
    heuristic
        .validate()
        .map_err(|e| e.0.in_table("heuristic"))?;
    env.validate().map_err(|e| match e {
        EnvError::Config(e) => e.in_table("env"),
        other => ConfigError::new("env", other, "gymnasium's ranges"),
    })?;
    if env.continuous != continuous_actions {
        let allowed = match continuous_actions {
            true => "true (the agent's actions are gymnasium's Box(-1, 1, (2,)))",
            false => "false (the agents choose among the four discrete actions)",
        };
        return Err(ConfigError::new("env.continuous", env.continuous, allowed));
    }
    Ok(())
}

/// Checks a deep agent's `hidden` layer widths: 1 to 8 layers of 1 to 4096
/// units (the network's sizes are the input, these, and the outputs).
pub fn check_hidden(hidden: &[usize]) -> Result<(), ConfigError> {
    ConfigError::check(
        !hidden.is_empty() && hidden.len() <= 8 && hidden.iter().all(|&h| (1..=4096).contains(&h)),
        "hidden",
        format!("{hidden:?}"),
        "1 to 8 layers, each 1 to 4096 units",
    )
}
