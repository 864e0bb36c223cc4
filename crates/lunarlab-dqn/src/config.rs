//! [`DqnConfig`]: every hyperparameter of a run, the paper's setup by default.

use std::path::Path;

use lunarlab_env::LunarLanderConfig;
use lunarlab_eval::check_shared_sections;
use lunarlab_shaping::HeuristicConfig;
use serde::{Deserialize, Serialize};

use crate::{DqnError, TargetRule};

/// Every hyperparameter of a DQN run. `Default` is the paper's setup (its
/// "Neural Network Setup" section and its base code); any subset can be
/// given in TOML, the rest keeps the defaults.
///
/// ```
/// let config = lunarlab_dqn::DqnConfig::from_toml_str(
///     "algorithm = \"clipped-dqn\"\nbatch_size = 128\n[heuristic]\nmode = \"vanishing\"\n",
/// ).unwrap();
/// assert_eq!(config.batch_size, 128);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DqnConfig {
    /// The algorithm: how `x'` is valued in the TD target (DQN, Double DQN,
    /// Clipped Double Q).
    pub algorithm: TargetRule,
    /// Hidden layer widths, input 8 and output 4 implied (paper: 256, 128, 64).
    pub hidden: Vec<usize>,
    /// Adam step size (paper: 1e-4 to 1e-3; base code 5e-4).
    pub learning_rate: f64,
    /// Replay buffer capacity (paper: 1e4).
    pub replay_capacity: usize,
    /// Minibatch size (paper: 64; also 128 and 1024).
    pub batch_size: usize,
    /// Soft target update rate `theta' <- tau theta + (1 - tau) theta'` (paper: 1e-3).
    pub tau: f64,
    /// Environment steps between two updates (base code: 4).
    pub learn_every: u64,
    /// Discount factor (base code: 0.99).
    pub gamma: f64,
    /// Exploration rate of the first episode (base code: 1.0).
    pub epsilon_start: f64,
    /// Factor applied to epsilon after every episode (base code: 0.995).
    pub epsilon_decay: f64,
    /// Floor of epsilon (base code: 0.01).
    pub epsilon_min: f64,
    /// Training episodes at most (base code: 2000); the run's stop rule
    /// (`lunarlab-train`) may end it sooner.
    pub episodes: u64,
    /// Flush subnormal floats to zero (x86 MXCSR FTZ and DAZ) while the
    /// network computes; never while the physics runs. Same setting, same
    /// bits; it only changes values below 1.2e-38 and saves about 25% of an
    /// update, which otherwise stalls on subnormal Adam moments.
    pub flush_denormals: bool,
    /// The heuristic: off, the paper's vanishing bias, or potential-based.
    pub heuristic: HeuristicConfig,
    /// The environment (gymnasium's defaults; discrete actions).
    pub env: LunarLanderConfig,
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            algorithm: TargetRule::Dqn,
            hidden: vec![256, 128, 64],
            learning_rate: 5e-4,
            replay_capacity: 10_000,
            batch_size: 64,
            tau: 1e-3,
            learn_every: 4,
            gamma: 0.99,
            epsilon_start: 1.0,
            epsilon_decay: 0.995,
            epsilon_min: 0.01,
            episodes: 2000,
            flush_denormals: true,
            heuristic: HeuristicConfig::default(),
            env: LunarLanderConfig::default(),
        }
    }
}

fn check(ok: bool, key: &str, value: impl ToString, allowed: &'static str) -> Result<(), DqnError> {
    if ok {
        Ok(())
    } else {
        Err(DqnError::Config {
            key: key.to_string(),
            value: value.to_string(),
            allowed,
        })
    }
}

impl DqnConfig {
    /// Parses TOML (missing keys keep their defaults) and validates it.
    pub fn from_toml_str(text: &str) -> Result<DqnConfig, DqnError> {
        let config: DqnConfig =
            toml::from_str(text).map_err(|e| DqnError::ConfigParse(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<DqnConfig, DqnError> {
        let text = std::fs::read_to_string(path).map_err(|e| DqnError::Io {
            action: "cannot read",
            path: path.to_path_buf(),
            source: e,
        })?;
        DqnConfig::from_toml_str(&text).map_err(|e| match e {
            DqnError::ConfigParse(msg) => {
                DqnError::ConfigParse(format!("{}: {msg}", path.display()))
            }
            other => other,
        })
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a DqnConfig always serialises")
    }

    /// Layer sizes of the network: 8, the hidden widths, 4.
    pub fn layer_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![8];
        sizes.extend(&self.hidden);
        sizes.push(4);
        sizes
    }

    /// Epsilon of episode `episode` (0-based): `max(min, start * decay^episode)`.
    pub fn epsilon_at(&self, episode: u64) -> f64 {
        (self.epsilon_start * self.epsilon_decay.powf(episode as f64)).max(self.epsilon_min)
    }

    /// Checks every value; the error names the key and the allowed range.
    pub fn validate(&self) -> Result<(), DqnError> {
        let lr = self.learning_rate;
        check(
            (1e-5..=1e-2).contains(&lr),
            "learning_rate",
            lr,
            "1e-5 to 1e-2 (the paper uses 1e-4 to 1e-3)",
        )?;
        check(
            !self.hidden.is_empty()
                && self.hidden.len() <= 8
                && self.hidden.iter().all(|&h| (1..=4096).contains(&h)),
            "hidden",
            format!("{:?}", self.hidden),
            "1 to 8 layers, each 1 to 4096 units",
        )?;
        check(
            (1..=10_000_000).contains(&self.replay_capacity),
            "replay_capacity",
            self.replay_capacity,
            "1 to 10000000 (the paper uses 10000)",
        )?;
        check(
            (1..=8192).contains(&self.batch_size) && self.batch_size <= self.replay_capacity,
            "batch_size",
            self.batch_size,
            "1 to 8192 and at most replay_capacity (the paper uses 64, 128, 1024)",
        )?;
        check(
            (0.0..=1.0).contains(&self.tau) && self.tau > 0.0,
            "tau",
            self.tau,
            "in (0, 1]",
        )?;
        check(
            (1..=10_000).contains(&self.learn_every),
            "learn_every",
            self.learn_every,
            "1 to 10000",
        )?;
        check(
            (0.0..1.0).contains(&self.gamma),
            "gamma",
            self.gamma,
            "in [0, 1)",
        )?;
        check(
            (0.0..=1.0).contains(&self.epsilon_start),
            "epsilon_start",
            self.epsilon_start,
            "in [0, 1]",
        )?;
        check(
            self.epsilon_decay > 0.0 && self.epsilon_decay <= 1.0,
            "epsilon_decay",
            self.epsilon_decay,
            "in (0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&self.epsilon_min) && self.epsilon_min <= self.epsilon_start,
            "epsilon_min",
            self.epsilon_min,
            "in [0, epsilon_start]",
        )?;
        check(
            (1..=1_000_000).contains(&self.episodes),
            "episodes",
            self.episodes,
            "1 to 1000000",
        )?;
        check_shared_sections(&self.heuristic, &self.env).map_err(|e| DqnError::Config {
            key: e.key,
            value: e.value,
            allowed: e.allowed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_papers_setup_and_valid() {
        let c = DqnConfig::default();
        c.validate().unwrap();
        assert_eq!(c.layer_sizes(), vec![8, 256, 128, 64, 4]);
        assert_eq!(
            (c.learning_rate, c.replay_capacity, c.batch_size),
            (5e-4, 10_000, 64)
        );
        assert_eq!((c.tau, c.learn_every, c.gamma), (1e-3, 4, 0.99));
    }

    #[test]
    fn toml_round_trip() {
        let c = DqnConfig {
            algorithm: TargetRule::DoubleDqnPaper,
            batch_size: 1024,
            ..DqnConfig::default()
        };
        assert_eq!(DqnConfig::from_toml_str(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn out_of_range_values_name_the_key_and_range() {
        let err = DqnConfig::from_toml_str("learning_rate = 0.5")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("learning_rate") && err.contains("1e-5 to 1e-2"),
            "{err}"
        );
        let err = DqnConfig::from_toml_str("gamma = 1.0")
            .unwrap_err()
            .to_string();
        assert!(err.contains("gamma"), "{err}");
        let err = DqnConfig::from_toml_str("batch_size = 20000")
            .unwrap_err()
            .to_string();
        assert!(err.contains("batch_size"), "{err}");
        let err = DqnConfig::from_toml_str("[heuristic]\ndecay = 2.0")
            .unwrap_err()
            .to_string();
        assert!(err.contains("decay"), "{err}");
    }

    #[test]
    fn unknown_keys_are_refused() {
        let err = DqnConfig::from_toml_str("learning_rat = 0.001")
            .unwrap_err()
            .to_string();
        assert!(err.contains("learning_rat"), "{err}");
    }

    #[test]
    fn epsilon_decays_per_episode_to_the_floor() {
        let c = DqnConfig::default();
        assert_eq!(c.epsilon_at(0), 1.0);
        assert!((c.epsilon_at(1) - 0.995).abs() < 1e-12);
        assert_eq!(c.epsilon_at(5000), 0.01);
    }
}
