//! The `[stop]` table: when a run stops training besides its episode
//! budget, and the checks that keep its keys in range.

use lunarlab_env::ConfigError;
use serde::{Deserialize, Serialize};

use super::{Family, Validation};
use crate::TrainError;

/// When a run stops training, besides its episode budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopKind {
    /// Train the whole budget of `episodes`.
    Budget,
    /// The paper's early stop: at the first episode whose trailing
    /// `window`-episode mean training return reaches `threshold`.
    Paper,
    /// A fixed budget of environment steps: stop after the episode that
    /// reaches `env_steps`.
    EnvSteps,
    /// Stop once `checks` greedy validations in a row score at least
    /// `threshold` (needs `[validation]`).
    Validated,
}

/// The `[stop]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopRule {
    /// Which rule.
    pub rule: StopKind,
    /// The score the paper rule's training mean, or the validated rule's
    /// validation scores, must reach (the paper's base code: 200).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// The paper rule's window, in episodes (its base code: 100).
    #[serde(default = "default_window")]
    pub window: usize,
    /// The env-steps rule's budget.
    #[serde(default = "default_env_steps")]
    pub env_steps: u64,
    /// The validated rule's number of checks in a row.
    #[serde(default = "default_checks")]
    pub checks: usize,
}

fn default_threshold() -> f64 {
    200.0
}

fn default_window() -> usize {
    100
}

fn default_env_steps() -> u64 {
    500_000
}

fn default_checks() -> usize {
    3
}

impl StopRule {
    /// What a family does when `[stop]` is not given: the deep agents stop
    /// as the paper's base code does, the tabular ones train their budget
    /// (the paper's tables train 5000 episodes).
    pub fn default_for(family: Family) -> StopRule {
        StopRule {
            rule: match family {
                Family::Tabular => StopKind::Budget,
                Family::Dqn => StopKind::Paper,
                // The paper has no continuous agents: their budget.
                Family::Continuous => StopKind::Budget,
            },
            threshold: default_threshold(),
            window: default_window(),
            env_steps: default_env_steps(),
            checks: default_checks(),
        }
    }

    pub(super) fn validate(&self, validation: &Validation) -> Result<(), TrainError> {
        let range = |key, value: String, allowed| {
            Err(TrainError::Range(ConfigError::new(key, value, allowed)))
        };
        if !self.threshold.is_finite() {
            return range(
                "stop.threshold",
                self.threshold.to_string(),
                "a finite number",
            );
        }
        if !(1..=100_000).contains(&self.window) {
            return range(
                "stop.window",
                self.window.to_string(),
                "1 to 100000 episodes",
            );
        }
        if !(1..=1_000_000_000).contains(&self.env_steps) {
            return range("stop.env_steps", self.env_steps.to_string(), "1 to 10^9");
        }
        if !(1..=1000).contains(&self.checks) {
            return range("stop.checks", self.checks.to_string(), "1 to 1000");
        }
        if self.rule == StopKind::Validated && !validation.is_on() {
            return range(
                "stop.rule",
                "\"validated\"".into(),
                "\"validated\" only with validation.every or validation.every_steps >= 1",
            );
        }
        Ok(())
    }
}
