//! Gymnasium's `LunarLander-v3` keyword arguments, parsed once into the
//! environment's typed configuration.

use lunarlab_env::LunarLanderConfig;
use pyo3::prelude::*;

use crate::errors;

/// `max_episode_steps` when none is given: gymnasium's raw environment has
/// no time limit (the `TimeLimit` wrapper that `make` adds provides it).
const NO_LIMIT: u32 = u32::MAX;

/// The kwargs of `gymnasium.make("LunarLander-v3", ...)` (and the
/// `max_episode_steps` that `make_vec` adds): the env's own constructor
/// fills them from its arguments; the vector env's arrive as a dict from
/// `lunarlab.LunarLanderVectorEnv`, whose signature holds the defaults.
#[derive(Debug, Clone, Copy, FromPyObject)]
#[pyo3(from_item_all)]
pub(crate) struct EnvKwargs {
    pub continuous: bool,
    pub gravity: f64,
    pub enable_wind: bool,
    pub wind_power: f64,
    pub turbulence_power: f64,
    pub max_episode_steps: Option<u64>,
}

impl EnvKwargs {
    /// The environment's configuration, checked as gymnasium checks it:
    /// gravity must lie in (-12, 0); wind and turbulence outside their
    /// recommended ranges only warn (see `LunarLanderConfig::warnings`).
    pub(crate) fn config(self, py: Python<'_>) -> PyResult<LunarLanderConfig> {
        let max_episode_steps =
            match self.max_episode_steps {
                None => NO_LIMIT,
                Some(0) => return Err(errors::value_error(
                    "invalid config: max_episode_steps = 0 is out of range; allowed: at least 1",
                )),
                Some(n) => u32::try_from(n).unwrap_or(NO_LIMIT),
            };
        let config = LunarLanderConfig {
            continuous: self.continuous,
            gravity: self.gravity,
            enable_wind: self.enable_wind,
            wind_power: self.wind_power,
            turbulence_power: self.turbulence_power,
            max_episode_steps,
        };
        config
            .validate_as_gymnasium()
            .map_err(|err| errors::env_error(py, err))?;
        Ok(config)
    }
}
