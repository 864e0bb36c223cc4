//! The sections every agent's configuration shares, `[heuristic]` and
//! `[env]`, checked once for both families.

use lunarlab_env::{ConfigError, EnvError, LunarLanderConfig};
use lunarlab_shaping::HeuristicConfig;

/// Checks an agent's `[heuristic]` and `[env]`: every value in range, and
/// discrete actions (the agents choose among four). The error's key is
/// dotted (`heuristic.decay`, `env.gravity`).
pub fn check_shared_sections(
    heuristic: &HeuristicConfig,
    env: &LunarLanderConfig,
) -> Result<(), ConfigError> {
    heuristic
        .validate()
        .map_err(|e| e.0.in_table("heuristic"))?;
    env.validate().map_err(|e| match e {
        EnvError::Config(e) => e.in_table("env"),
        other => ConfigError::new("env", other, "gymnasium's ranges"),
    })?;
    if env.continuous {
        return Err(ConfigError::new(
            "env.continuous",
            true,
            "false (the agents choose among the four discrete actions)",
        ));
    }
    Ok(())
}
