//! [`TabularConfig`]: every hyperparameter of a tabular run in one struct,
//! loaded from TOML and validated key by key.
//!
//! Missing keys take the defaults of the paper's Table 1 (Q-learning, one
//! grid of resolution res1, `alpha_0 = 0.9` decayed as `5 / (5 + t)` every
//! 1000 episodes, `gamma = 0.9`, 5000 episodes); unknown keys are errors, so a typo cannot silently
//! fall back to a default.

use std::path::Path;

use lunarlab_env::{ConfigError, LunarLanderConfig};
use lunarlab_episode::check_shared_sections;
use lunarlab_shaping::HeuristicConfig;
use serde::{Deserialize, Serialize};

use crate::table::CoderConfig;
use crate::{TabularError, TieBreak};

/// Which of the paper's algorithms to train.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// The paper's Algorithm "Q Learning": off-policy one-step TD.
    QLearning,
    /// The paper's Algorithm "SARSA": on-policy TD, updated one step late.
    Sarsa,
    /// "Monte Carlo - First Visit": the return from each state-action's first
    /// occurrence in the episode.
    McFirstVisit,
    /// "Monte Carlo - Every Visit": the average of the returns from every
    /// occurrence in the episode, one update per state-action.
    McEveryVisit,
}

/// The paper's learning rate `alpha_t = alpha_0 * c / (c + t)`, where `t`
/// counts completed periods of `decay_every` episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearningRate {
    /// `alpha_0` (paper: 0.9).
    pub alpha0: f64,
    /// The constant `c` (paper: 5).
    pub c: f64,
    /// Episodes per decay period (paper: 1000).
    pub decay_every: u64,
}

impl Default for LearningRate {
    fn default() -> Self {
        LearningRate {
            alpha0: 0.9,
            c: 5.0,
            decay_every: 1000,
        }
    }
}

impl LearningRate {
    /// `alpha_t` for an episode that starts after `episodes_completed`.
    pub fn at(&self, episodes_completed: u64) -> f64 {
        let t = (episodes_completed / self.decay_every) as f64;
        self.alpha0 * self.c / (self.c + t)
    }
}

/// Training exploration: epsilon, optionally moved linearly to a final value.
///
/// The paper gives no training epsilon (it says only that a high one is not
/// needed, because start states are random); the default, 0.01 constant,
/// was chosen by the sweep in `configs/tabular/README.md` (Q-learning on
/// Table 1's setting: 0.2, 0.1, 0.05 and 0.02 did clearly worse; 0, 0.003
/// and 0.01 were within noise of each other).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Exploration {
    /// Epsilon of the first episode.
    pub epsilon: f64,
    /// Epsilon reached after `decay_episodes` episodes (used only when
    /// `decay_episodes > 0`).
    pub epsilon_final: f64,
    /// Episodes over which epsilon moves linearly to `epsilon_final`; 0
    /// keeps it constant.
    pub decay_episodes: u64,
}

impl Default for Exploration {
    fn default() -> Self {
        Exploration {
            epsilon: 0.01,
            epsilon_final: 0.01,
            decay_episodes: 0,
        }
    }
}

impl Exploration {
    /// Epsilon for an episode that starts after `episodes_completed`.
    pub fn at(&self, episodes_completed: u64) -> f64 {
        if self.decay_episodes == 0 {
            return self.epsilon;
        }
        let progress = (episodes_completed as f64 / self.decay_episodes as f64).min(1.0);
        self.epsilon + (self.epsilon_final - self.epsilon) * progress
    }
}

/// Every hyperparameter of one tabular run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TabularConfig {
    /// Q-learning, SARSA, or one of the Monte Carlo variants.
    pub algorithm: Algorithm,
    /// Training episodes (paper: 5000).
    pub episodes: u64,
    /// Discount factor (the paper's "decay factor gamma": 0.9).
    pub gamma: f64,
    /// How argmax ties are broken.
    pub tie_break: TieBreak,
    /// The learning-rate schedule.
    pub learning_rate: LearningRate,
    /// Training epsilon.
    pub exploration: Exploration,
    /// The tile coder.
    pub coder: CoderConfig,
    /// The heuristic (off by default, as in the paper's tabular runs).
    pub heuristic: HeuristicConfig,
    /// The environment (gymnasium's defaults; discrete actions).
    pub env: LunarLanderConfig,
}

impl Default for TabularConfig {
    fn default() -> Self {
        TabularConfig {
            algorithm: Algorithm::QLearning,
            episodes: 5000,
            gamma: 0.9,
            tie_break: TieBreak::Lowest,
            learning_rate: LearningRate::default(),
            exploration: Exploration::default(),
            coder: CoderConfig::default(),
            heuristic: HeuristicConfig::default(),
            env: LunarLanderConfig::default(),
        }
    }
}

fn range_error(key: &str, value: impl std::fmt::Display, allowed: &str) -> TabularError {
    TabularError::Config(ConfigError::new(key, value, allowed))
}

fn check_unit(key: &str, value: f64) -> Result<(), TabularError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(range_error(key, value, "a number from 0 to 1"))
    }
}

fn check_positive(key: &str, value: f64) -> Result<(), TabularError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(range_error(key, value, "a finite number > 0"))
    }
}

impl TabularConfig {
    /// Parses TOML text (`origin` names it in errors) and validates it.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<TabularConfig, TabularError> {
        let config: TabularConfig =
            toml::from_str(text).map_err(|e| TabularError::ConfigParse {
                path: origin.into(),
                message: e.to_string(),
            })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads, parses and validates a TOML file.
    pub fn load(path: &Path) -> Result<TabularConfig, TabularError> {
        let text = std::fs::read_to_string(path).map_err(|source| TabularError::Io {
            action: "cannot read config",
            path: path.to_path_buf(),
            source,
        })?;
        TabularConfig::from_toml_str(&text, &path.display().to_string())
    }

    /// The configuration as TOML (what a run folder records).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("every field serialises to TOML")
    }

    /// Checks every value; the error names the key and the allowed range.
    pub fn validate(&self) -> Result<(), TabularError> {
        if !(1..=1_000_000_000).contains(&self.episodes) {
            return Err(range_error(
                "episodes",
                self.episodes,
                "an integer from 1 to 10^9",
            ));
        }
        check_unit("gamma", self.gamma)?;
        check_positive("learning_rate.alpha0", self.learning_rate.alpha0)?;
        check_positive("learning_rate.c", self.learning_rate.c)?;
        if self.learning_rate.decay_every == 0 {
            return Err(range_error(
                "learning_rate.decay_every",
                0,
                "an integer >= 1 (episodes per decay period)",
            ));
        }
        check_unit("exploration.epsilon", self.exploration.epsilon)?;
        check_unit("exploration.epsilon_final", self.exploration.epsilon_final)?;
        crate::table::Coder::new(&self.coder)?;
        if self.heuristic.mode == lunarlab_shaping::ShapingMode::Hurl {
            return Err(range_error(
                "heuristic.mode",
                "\"hurl\"",
                "off, vanishing or potential (HuRL changes the discount of a deep agent's targets)",
            ));
        }
        check_shared_sections(&self.heuristic, &self.env, false).map_err(TabularError::Config)
    }
}
