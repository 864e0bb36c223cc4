//! Environment configuration, validated the way gymnasium validates it (and a
//! little stricter: values gymnasium only warns about are refused here).

use serde::{Deserialize, Serialize};

use crate::{ConfigError, EnvError};

/// The knobs of `gymnasium.make("LunarLander-v3", ...)`, plus the `TimeLimit`
/// wrapper's `max_episode_steps`.
/// Serialisable (for run folders and TOML configs); unknown keys are refused
/// and missing ones take gymnasium's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LunarLanderConfig {
    /// Continuous actions (two throttles) instead of the four discrete ones.
    pub continuous: bool,
    /// Gravity along y, strictly inside (-12, 0). Gymnasium's default is -10.
    pub gravity: f64,
    /// Whether wind and turbulence act on the lander while no leg touches.
    pub enable_wind: bool,
    /// Peak linear wind force, in [0, 20] (gymnasium only warns outside it).
    pub wind_power: f64,
    /// Peak turbulence torque, in [0, 2] (gymnasium only warns outside it).
    pub turbulence_power: f64,
    /// Episode length after which `truncated` is set (gymnasium's `TimeLimit`).
    pub max_episode_steps: u32,
}

impl Default for LunarLanderConfig {
    fn default() -> Self {
        LunarLanderConfig {
            continuous: false,
            gravity: -10.0,
            enable_wind: false,
            wind_power: 15.0,
            turbulence_power: 1.5,
            max_episode_steps: 1000,
        }
    }
}

impl LunarLanderConfig {
    /// Checks every field and says which one is wrong and what is allowed:
    /// what gymnasium refuses ([`LunarLanderConfig::validate_as_gymnasium`])
    /// and also what it only warns about ([`LunarLanderConfig::warnings`]).
    pub fn validate(&self) -> Result<(), EnvError> {
        self.validate_as_gymnasium()?;
        if !(0.0..=20.0).contains(&self.wind_power) {
            return Err(EnvError::Config(ConfigError::new(
                "wind_power",
                self.wind_power,
                "between 0 and 20 (gymnasium's recommended range)",
            )));
        }
        if !(0.0..=2.0).contains(&self.turbulence_power) {
            return Err(EnvError::Config(ConfigError::new(
                "turbulence_power",
                self.turbulence_power,
                "between 0 and 2 (gymnasium's recommended range)",
            )));
        }
        Ok(())
    }

    /// What gymnasium itself refuses (gravity outside (-12, 0)), plus what
    /// would only give NaN observations (non-finite wind or turbulence) and
    /// a time limit of zero steps.
    pub fn validate_as_gymnasium(&self) -> Result<(), EnvError> {
        if !(self.gravity > -12.0 && self.gravity < 0.0) {
            return Err(EnvError::Config(ConfigError::new(
                "gravity",
                self.gravity,
                "strictly between -12 and 0 (gymnasium asserts this)",
            )));
        }
        for (field, value) in [
            ("wind_power", self.wind_power),
            ("turbulence_power", self.turbulence_power),
        ] {
            if !value.is_finite() {
                return Err(EnvError::Config(ConfigError::new(
                    field,
                    value,
                    "a finite number",
                )));
            }
        }
        if self.max_episode_steps == 0 {
            return Err(EnvError::Config(ConfigError::new(
                "max_episode_steps",
                0.0,
                "at least 1",
            )));
        }
        Ok(())
    }

    /// Gymnasium's warnings, word for word, for wind and turbulence outside
    /// its recommended ranges (it warns whether or not wind is enabled).
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        if !(0.0..=20.0).contains(&self.wind_power) {
            warnings.push(format!(
                "wind_power value is recommended to be between 0.0 and 20.0, (current value: {})",
                python_float(self.wind_power)
            ));
        }
        if !(0.0..=2.0).contains(&self.turbulence_power) {
            warnings.push(format!(
                "turbulence_power value is recommended to be between 0.0 and 2.0, (current value: {})",
                python_float(self.turbulence_power)
            ));
        }
        warnings
    }
}

/// A float as Python's `str` prints it when it is integral (`25.0`, not `25`).
fn python_float(value: f64) -> String {
    if value.fract() == 0.0 && value.abs() < 1e16 {
        format!("{value:.1}")
    } else {
        value.to_string()
    }
}
