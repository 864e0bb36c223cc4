//! Gymnasium's `LunarLander-v3` keyword arguments, parsed once into the
//! environment's typed configuration.

use lunarlab_env::LunarLanderConfig;
use pyo3::prelude::*;

use crate::errors;

/// `max_episode_steps` when none is given: gymnasium's raw environment has
/// no time limit (the `TimeLimit` wrapper that `make` adds provides it).
const NO_LIMIT: u32 = u32::MAX;

/// The kwargs of `gymnasium.make("LunarLander-v3", ...)`, checked as
/// gymnasium checks them: gravity must lie in (-12, 0); wind and turbulence
/// outside their recommended ranges only warn (see `config_warnings`).
pub(crate) fn env_config(
    py: Python<'_>,
    continuous: bool,
    gravity: f64,
    enable_wind: bool,
    wind_power: f64,
    turbulence_power: f64,
    max_episode_steps: Option<u64>,
) -> PyResult<LunarLanderConfig> {
    let max_episode_steps = match max_episode_steps {
        None => NO_LIMIT,
        Some(0) => {
            return Err(errors::value_error(
                "invalid config: max_episode_steps = 0 is out of range; allowed: at least 1",
            ))
        }
        Some(n) => u32::try_from(n).unwrap_or(NO_LIMIT),
    };
    let config = LunarLanderConfig {
        continuous,
        gravity,
        enable_wind,
        wind_power,
        turbulence_power,
        max_episode_steps,
    };
    config
        .validate_as_gymnasium()
        .map_err(|err| errors::env_error(py, err))?;
    Ok(config)
}
