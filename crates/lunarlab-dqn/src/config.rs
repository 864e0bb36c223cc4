//! [`DqnConfig`]: every hyperparameter of a run, the paper's setup by default.

use std::path::Path;

use lunarlab_env::LunarLanderConfig;
use lunarlab_episode::{check_hidden, check_shared_sections};
use lunarlab_shaping::{HeuristicConfig, ShapingMode};
use serde::{Deserialize, Serialize};

use crate::keys::{check, is_zero};
use crate::{DqnError, GuideConfig, Head, ResetConfig, TargetRule};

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
    /// Rewards per replayed transition (lunarlab's; the paper's 1): targets
    /// `sum_{k<n} gamma^k r_{t+k} + gamma^n V(x_{t+n})`, cut at a terminal
    /// state, bootstrapped at a time-limit truncation.
    #[serde(skip_serializing_if = "is_one")]
    pub n_step: u8,
    /// A dueling head (Wang et al. 2016; lunarlab's): the last layer gives
    /// `V` and four advantages `A`, and `Q(s, a) = V + A_a - mean(A)`.
    #[serde(skip_serializing_if = "is_false")]
    pub dueling: bool,
    /// Layer normalisation in the hidden layers (RLPD, Ball et al. 2023;
    /// lunarlab's): each computes `relu(LN(A W + b))`, `LN(z) = gamma *
    /// (z - mean(z)) / sqrt(var(z) + 1e-5) + beta` per row, `gamma` and
    /// `beta` learned (from 1 and 0). Needs hidden layers of 2 units or more.
    #[serde(skip_serializing_if = "is_false")]
    pub layer_norm: bool,
    /// Proportional prioritized replay (lunarlab's; off in the paper).
    #[serde(skip_serializing_if = "PrioritizedConfig::is_off")]
    pub prioritized: PrioritizedConfig,
    /// Guidance from gymnasium's landing controller (lunarlab's; off in the
    /// paper). Every step the controller flies counts as an env step.
    #[serde(skip_serializing_if = "GuideConfig::is_off")]
    pub guide: GuideConfig,
    /// Gradient steps each time an update is due (lunarlab's; the paper's
    /// 1). The replay ratio, updates per env step, is
    /// `gradient_steps / learn_every`.
    #[serde(skip_serializing_if = "is_one_u32")]
    pub gradient_steps: u32,
    /// Env steps before the first update (lunarlab's; 0: as soon as a
    /// batch's worth of transitions is stored, the paper's).
    #[serde(skip_serializing_if = "is_zero")]
    pub learning_starts: u64,
    /// Epsilon on a schedule of env steps (lunarlab's): linear from
    /// `epsilon_start` to `epsilon_min` over this many env steps, then
    /// flat. 0: the paper's `epsilon_decay` per episode.
    #[serde(skip_serializing_if = "is_zero")]
    pub epsilon_decay_steps: u64,
    /// Hard target updates (lunarlab's): `theta' <- theta` every this many
    /// updates, instead of the soft update by `tau`. 0: soft (the paper's).
    #[serde(skip_serializing_if = "is_zero")]
    pub target_update_every: u64,
    /// Periodic resets of the network (lunarlab's; off in the paper).
    #[serde(skip_serializing_if = "ResetConfig::is_off")]
    pub reset: ResetConfig,
}

fn is_one(n: &u8) -> bool {
    *n == 1
}

fn is_one_u32(n: &u32) -> bool {
    *n == 1
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// The `[prioritized]` table: proportional prioritized replay (Schaul et
/// al. 2016), `P(i) ~ (|delta_i| + epsilon)^alpha`, importance weights
/// `(N P(i))^-beta` with `beta` rising linearly from `beta0` to 1 over
/// `beta_steps` env steps. Its defaults are the paper's proportional variant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrioritizedConfig {
    /// Sample by priority (off: uniform replay, the paper's).
    pub enabled: bool,
    /// Priority exponent (0 is uniform).
    pub alpha: f64,
    /// Importance-weight exponent at the start.
    pub beta0: f64,
    /// Env steps over which beta reaches 1.
    pub beta_steps: u64,
    /// Added to `|delta|`, so no transition's priority is 0.
    pub epsilon: f64,
}

impl Default for PrioritizedConfig {
    fn default() -> Self {
        PrioritizedConfig {
            enabled: false,
            alpha: 0.6,
            beta0: 0.4,
            beta_steps: 500_000,
            epsilon: 1e-3,
        }
    }
}

impl PrioritizedConfig {
    /// Whether it is the default, disabled table (then it is left out of
    /// written configurations, which stay as they were before it existed).
    pub fn is_off(&self) -> bool {
        *self == PrioritizedConfig::default()
    }

    /// Beta after `env_steps` env steps.
    pub fn beta_at(&self, env_steps: u64) -> f64 {
        let progress = (env_steps as f64 / self.beta_steps as f64).min(1.0);
        self.beta0 + (1.0 - self.beta0) * progress
    }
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
            n_step: 1,
            dueling: false,
            layer_norm: false,
            prioritized: PrioritizedConfig::default(),
            guide: GuideConfig::default(),
            gradient_steps: 1,
            learning_starts: 0,
            epsilon_decay_steps: 0,
            target_update_every: 0,
            reset: ResetConfig::default(),
        }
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

    /// Layer sizes of the network: 8, the hidden widths, and 4 outputs (5
    /// with a dueling head: `V`, then the four advantages).
    pub fn layer_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![8];
        sizes.extend(&self.hidden);
        sizes.push(self.head().outputs());
        sizes
    }

    /// How the network's outputs become action values.
    pub fn head(&self) -> Head {
        if self.dueling {
            Head::Dueling
        } else {
            Head::Plain
        }
    }

    /// Epsilon of episode `episode` (0-based): `max(min, start * decay^episode)`.
    pub fn epsilon_at(&self, episode: u64) -> f64 {
        (self.epsilon_start * self.epsilon_decay.powf(episode as f64)).max(self.epsilon_min)
    }

    /// Epsilon at a step of episode `episode` after `env_steps` env steps:
    /// [`DqnConfig::epsilon_at`] per episode, or, with
    /// `epsilon_decay_steps`, linear in env steps to `epsilon_min`.
    pub fn epsilon_now(&self, episode: u64, env_steps: u64) -> f64 {
        if self.epsilon_decay_steps == 0 {
            return self.epsilon_at(episode);
        }
        if env_steps >= self.epsilon_decay_steps {
            return self.epsilon_min;
        }
        let progress = env_steps as f64 / self.epsilon_decay_steps as f64;
        self.epsilon_start + (self.epsilon_min - self.epsilon_start) * progress
    }

    /// Updates per env step: `gradient_steps / learn_every`.
    pub fn replay_ratio(&self) -> f64 {
        f64::from(self.gradient_steps) / self.learn_every as f64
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
        check_hidden(&self.hidden).map_err(DqnError::Config)?;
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
        check_shared_sections(&self.heuristic, &self.env, false).map_err(DqnError::Config)?;
        self.validate_extensions()
    }

    /// Checks lunarlab's additions: `layer_norm`, `n_step`,
    /// `[prioritized]`, `[guide]`, in that order, so a config with several mistakes always reports the
    /// same one first.
    fn validate_extensions(&self) -> Result<(), DqnError> {
        check(
            !self.layer_norm || self.hidden.iter().all(|&h| h >= 2),
            "layer_norm",
            self.layer_norm,
            "false with a hidden layer of 1 unit (its normalisation is constant)",
        )?;
        self.validate_n_step()?;
        self.validate_prioritized()?;
        self.guide.validate(self.env.continuous)?;
        self.validate_efficiency()
    }

    /// The data-efficiency options: the replay ratio, the learning start,
    /// epsilon's step schedule, hard target updates and resets.
    fn validate_efficiency(&self) -> Result<(), DqnError> {
        check(
            (1..=64).contains(&self.gradient_steps),
            "gradient_steps",
            self.gradient_steps,
            "1 to 64 (the paper uses 1)",
        )?;
        for (key, steps) in [
            ("learning_starts", self.learning_starts),
            ("epsilon_decay_steps", self.epsilon_decay_steps),
            ("target_update_every", self.target_update_every),
        ] {
            check(steps <= 100_000_000, key, steps, "0 to 100000000 (0: off)")?;
        }
        self.reset.validate(self.hidden.len() + 1)
    }

    /// `n_step`: short, and only on unshaped rewards.
    fn validate_n_step(&self) -> Result<(), DqnError> {
        check(
            (1..=20).contains(&self.n_step),
            "n_step",
            self.n_step,
            "1 to 20 (the paper uses 1)",
        )?;
        check(
            self.n_step == 1 || self.heuristic.mode == ShapingMode::Off,
            "n_step",
            self.n_step,
            "1 when [heuristic] is on (the heuristic shapes one-step rewards)",
        )
    }

    /// `[prioritized]`: the exponents, the annealing horizon and the floor
    /// added to every priority.
    fn validate_prioritized(&self) -> Result<(), DqnError> {
        let p = &self.prioritized;
        check(
            (0.0..=1.0).contains(&p.alpha),
            "prioritized.alpha",
            p.alpha,
            "in [0, 1]",
        )?;
        check(
            (0.0..=1.0).contains(&p.beta0),
            "prioritized.beta0",
            p.beta0,
            "in [0, 1]",
        )?;
        check(
            (1..=100_000_000).contains(&p.beta_steps),
            "prioritized.beta_steps",
            p.beta_steps,
            "1 to 100000000",
        )?;
        check(
            p.epsilon > 0.0 && p.epsilon <= 1.0,
            "prioritized.epsilon",
            p.epsilon,
            "in (0, 1]",
        )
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
    fn layer_norm_needs_two_units_per_hidden_layer() {
        let err = DqnConfig::from_toml_str("layer_norm = true\nhidden = [64, 1]")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("layer_norm = true") && err.contains("1 unit"),
            "{err}"
        );
        let on = DqnConfig::from_toml_str("layer_norm = true").unwrap();
        assert!(on.layer_norm && on.to_toml().contains("layer_norm = true"));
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
