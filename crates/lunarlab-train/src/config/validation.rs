//! The `[validation]` table: greedy checks during training, which weights
//! count, and the racing that cuts short checks that cannot win.

use lunarlab_env::ConfigError;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::TrainError;

/// Which weights a run is evaluated (and drawn, and loaded) with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Select {
    /// The weights training ended with (the paper's protocol).
    Final,
    /// The weights of the best greedy validation score.
    BestValidated,
}

/// The `[validation]` table: greedy checks during training on episodes of
/// their own reset seeds (from [`lunarlab_env::seeds::VALIDATION_SEED_BASE`], apart from
/// the training seeds, below 2^32, and the test seeds, from 2^40).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Training episodes between two checks; 0 never validates (the
    /// paper's protocol).
    #[serde(default)]
    pub every: u64,
    /// Env steps between two checks, counted at episode ends: a check
    /// follows the episode that passes each multiple of it (0: off). With
    /// `every` too, either is due.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub every_steps: u64,
    /// Greedy episodes per check; every check plays the same ones.
    #[serde(default = "default_validation_episodes")]
    pub episodes: usize,
    /// Which weights evaluation uses.
    #[serde(default = "default_select")]
    pub select: Select,
    /// Racing checks: stop a check early once it can no longer plausibly
    /// beat the best full check. Absent, every check plays every episode
    /// (as before racing existed; such a configuration writes no
    /// `[validation.race]` table, so its `config.toml` is unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub race: Option<Race>,
}

/// `validation.race = true` races with the default constants and `false`
/// plays every check in full, so `--set validation.race=false` turns off
/// the racing a protocol file sets; a table is left as it is.
pub(super) fn race_switch(mut validation: Value) -> Value {
    if let Some(table) = validation.as_table_mut() {
        match table.get("race") {
            Some(Value::Boolean(true)) => {
                table.insert("race".into(), Value::Table(Table::new()));
            }
            Some(Value::Boolean(false)) => {
                table.remove("race");
            }
            _ => {}
        }
    }
    validation
}

/// The `[validation.race]` table: how a check races the best one.
///
/// A check plays its episodes in their fixed order. After its first
/// `first` episodes, and after every later one, it stops if even an
/// optimistic guess of its full mean stays below the best full check so
/// far: with `n` of `N` episodes played, mean `m` and sample standard
/// deviation `s`, it stops when `m + z * s / sqrt(n) * sqrt(1 - n / N)`
/// is below the best score. The last factor (sampling without replacement
/// from the fixed `N` episodes) is why the bound closes on the full mean
/// as `n` nears `N`. Only full checks can become the best, so selection
/// still compares full-length scores; racing saves the episodes of the
/// checks that would lose anyway, most of all the mid-training ones whose
/// greedy policy hovers to the time limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Race {
    /// Episodes every check plays before it may stop: the sample the
    /// first standard deviation is estimated from.
    #[serde(default = "default_race_first")]
    pub first: usize,
    /// Standard errors above its partial mean that a check may still
    /// reach: larger stops fewer checks (and fewer that could have won).
    #[serde(default = "default_race_z")]
    pub z: f64,
}

fn default_race_first() -> usize {
    5
}

fn default_race_z() -> f64 {
    2.0
}

impl Default for Race {
    fn default() -> Self {
        Race {
            first: default_race_first(),
            z: default_race_z(),
        }
    }
}

impl Race {
    /// Whether a check that has played the episodes scoring `scores` (in
    /// order), of `of` in all, stops: it has played at least `first` but
    /// not all, and the optimistic bound on its full mean is below
    /// `target` (the best full score, or a lower threshold that a check
    /// reaching it must be seen to reach).
    pub fn stops(&self, scores: &[f64], of: usize, target: f64) -> bool {
        let n = scores.len();
        if n < self.first.max(2) || n >= of {
            return false;
        }
        let count = n as f64;
        let mean = scores.iter().sum::<f64>() / count;
        let var = scores.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (count - 1.0);
        let left = 1.0 - count / of as f64;
        mean + self.z * (var / count * left).sqrt() < target
    }

    /// A `first` of `validation.episodes` or more is allowed and stops no
    /// check, so that a protocol file's racing composes with a smaller
    /// `validation.episodes` set over it (a test's tiny runs).
    fn validate(&self) -> Result<(), TrainError> {
        if !(2..=10_000).contains(&self.first) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.race.first",
                self.first,
                "2 to 10000 (a check needs two episodes for a spread)",
            )));
        }
        if !(self.z.is_finite() && self.z >= 0.0 && self.z <= 10.0) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.race.z",
                self.z,
                "0 to 10",
            )));
        }
        Ok(())
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

fn default_validation_episodes() -> usize {
    10
}

fn default_select() -> Select {
    Select::Final
}

impl Default for Validation {
    fn default() -> Self {
        Validation {
            every: 0,
            every_steps: 0,
            episodes: default_validation_episodes(),
            select: default_select(),
            race: None,
        }
    }
}

impl Validation {
    /// Whether the run validates at all.
    pub fn is_on(&self) -> bool {
        self.every > 0 || self.every_steps > 0
    }

    /// Whether a check follows the episode that ended after `episodes`
    /// episodes and `env_steps` env steps, the last check having been
    /// taken at `last_check_steps` env steps (0 before any).
    pub fn due(&self, episodes: u64, env_steps: u64, last_check_steps: u64) -> bool {
        let by_episodes = self.every > 0 && episodes.is_multiple_of(self.every);
        let by_steps = self.every_steps > 0
            && env_steps / self.every_steps > last_check_steps / self.every_steps;
        by_episodes || by_steps
    }

    pub(super) fn validate(&self) -> Result<(), TrainError> {
        if self.every_steps > 100_000_000 {
            return Err(TrainError::Range(ConfigError::new(
                "validation.every_steps",
                self.every_steps,
                "0 to 100000000 (0: off)",
            )));
        }
        if !(1..=10_000).contains(&self.episodes) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.episodes",
                self.episodes,
                "1 to 10000",
            )));
        }
        if self.select == Select::BestValidated && !self.is_on() {
            return Err(TrainError::Range(ConfigError::new(
                "validation.select",
                "\"best-validated\"",
                "\"best-validated\" only with validation.every or validation.every_steps >= 1",
            )));
        }
        // A race without checks (every = 0) is allowed and does nothing, as
        // `episodes` is: `--set validation.every=0` over a protocol file
        // that races turns validation off without a second key.
        if let Some(race) = &self.race {
            race.validate()?;
        }
        Ok(())
    }
}
