//! [`AcConfig`]: every hyperparameter of a continuous-action run. `Default`
//! is Stable-Baselines3's SAC (2.x: `[256, 256]` networks, batch 256, one
//! update per env step); the presets (`configs/continuous/`) set RL Zoo's
//! tuned values for LunarLanderContinuous.

use lunarlab_env::{ConfigError, LunarLanderConfig};
use lunarlab_episode::{check_hidden, check_shared_sections};
use lunarlab_shaping::HeuristicConfig;
use serde::{Deserialize, Deserializer, Serialize};

use crate::AcError;

/// The continuous agent's algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Soft actor-critic (Haarnoja et al. 2018): a tanh-squashed Gaussian
    /// actor, twin critics, a learned entropy coefficient.
    Sac,
    /// Twin delayed DDPG (Fujimoto et al. 2018): a deterministic actor,
    /// target policy smoothing, clipped double Q, delayed actor updates.
    Td3,
}

impl Algorithm {
    /// Its name, as `--algo` and `algorithm = ...` give it.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Sac => "sac",
            Algorithm::Td3 => "td3",
        }
    }
}

/// SAC's entropy coefficient (SB3's `ent_coef = "auto"` by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacConfig {
    /// The entropy coefficient's first value (SB3: 1.0).
    pub alpha_init: f64,
    /// Whether the coefficient is learned toward `target_entropy` (SB3's
    /// `"auto"`); if not, it stays at `alpha_init`.
    pub learn_alpha: bool,
    /// The entropy the coefficient steers toward (SB3: `-dim(A)` = -2).
    pub target_entropy: f64,
}

impl Default for SacConfig {
    fn default() -> Self {
        SacConfig {
            alpha_init: 1.0,
            learn_alpha: true,
            target_entropy: -2.0,
        }
    }
}

/// TD3's noises and delay (SB3's defaults, and RL Zoo's action noise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Td3Config {
    /// Critic updates per actor update (and target update).
    pub policy_delay: u64,
    /// Standard deviation of the target policy's smoothing noise.
    pub target_noise: f64,
    /// The smoothing noise is clipped to plus or minus this.
    pub target_noise_clip: f64,
    /// Standard deviation of the Gaussian exploration noise added to the
    /// actor's action while training (RL Zoo: 0.1).
    pub action_noise: f64,
}

impl Default for Td3Config {
    fn default() -> Self {
        Td3Config {
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            action_noise: 0.1,
        }
    }
}

/// The continuous landing controller as a teacher (all off by default):
/// its demonstrations in a buffer of their own, whose share of each batch
/// fades; a behaviour-cloning term in the actor's loss whose weight fades
/// to 0, optionally Q-filtered; pretraining on the demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuideConfig {
    /// Episodes the controller flies first, into the demonstration buffer
    /// (their env steps count toward the budget).
    pub demo_episodes: u32,
    /// The episode file the demonstrations come from instead (lunarlab's
    /// format, continuous actions; empty: the controller flies them): its
    /// first `demo_episodes` episodes, each in the place of a controller
    /// episode. The proposals (`propose`) stay the controller's.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub demos: String,
    /// Share of each batch drawn from the demonstrations at env step 0.
    pub demo_share: f64,
    /// Env steps over which that share falls linearly to 0 (0: never).
    pub demo_decay_steps: u64,
    /// Weight of the behaviour-cloning term at env step 0, relative to the
    /// critic's scale as in TD3+BC (Fujimoto and Gu 2021): the actor's loss
    /// gains `bc_weight * mean|Q| * mean ||pi(s) - a_demo||^2` over the
    /// batch's demonstration rows (TD3+BC's alpha = 2.5 is 0.4 here).
    pub bc_weight: f64,
    /// Env steps over which that weight falls linearly to 0 (0: never).
    pub bc_decay_steps: u64,
    /// Clone the teacher only where the critic values its action above the
    /// actor's (Nair et al. 2018).
    pub q_filter: bool,
    /// Updates on the demonstrations alone after the last demonstration
    /// episode, before the agent's first env step.
    pub pretrain_updates: u64,
    /// Probability at env step 0 that the controller's action is proposed
    /// beside the agent's while it trains; the critics then choose the one
    /// they value more (min of the two), as IBRL's actor proposals do (Hu
    /// et al. 2023), here with the controller as the proposer.
    pub propose: f64,
    /// Env steps over which that probability falls linearly to 0 (0: never).
    pub propose_decay_steps: u64,
}

impl Default for GuideConfig {
    fn default() -> Self {
        GuideConfig {
            demo_episodes: 0,
            demos: String::new(),
            demo_share: 0.0,
            demo_decay_steps: 0,
            bc_weight: 0.0,
            bc_decay_steps: 0,
            q_filter: false,
            pretrain_updates: 0,
            propose: 0.0,
            propose_decay_steps: 0,
        }
    }
}

/// `start`, falling linearly to 0 over `decay_steps` env steps (constant
/// when `decay_steps` is 0).
fn fading(start: f64, decay_steps: u64, env_steps: u64) -> f64 {
    if decay_steps == 0 {
        return start;
    }
    start * (1.0 - env_steps as f64 / decay_steps as f64).max(0.0)
}

impl GuideConfig {
    /// The demonstrations' share of a batch after `env_steps` env steps.
    pub fn demo_share_at(&self, env_steps: u64) -> f64 {
        fading(self.demo_share, self.demo_decay_steps, env_steps)
    }

    /// The behaviour-cloning weight after `env_steps` env steps.
    pub fn bc_weight_at(&self, env_steps: u64) -> f64 {
        fading(self.bc_weight, self.bc_decay_steps, env_steps)
    }

    /// The probability that the controller's action is proposed after
    /// `env_steps` env steps.
    pub fn propose_at(&self, env_steps: u64) -> f64 {
        fading(self.propose, self.propose_decay_steps, env_steps)
    }

    /// Whether the controller flies episode `episode` (0-based).
    pub fn is_demo_episode(&self, episode: u64) -> bool {
        episode < u64::from(self.demo_episodes)
    }
}

/// Every hyperparameter of a continuous-action run; any subset can be
/// given in TOML, the rest keeps the defaults.
///
/// ```
/// let config = lunarlab_ac::AcConfig::from_toml_str(
///     "algorithm = \"td3\"\nhidden = [400, 300]\nlearning_rate = 1e-3\n",
/// ).unwrap();
/// assert_eq!(config.hidden, [400, 300]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AcConfig {
    /// SAC or TD3.
    pub algorithm: Algorithm,
    /// Hidden layer widths of the actor and of each critic (SB3's SAC:
    /// `[256, 256]`; RL Zoo's LunarLanderContinuous: `[400, 300]`).
    pub hidden: Vec<usize>,
    /// Adam's step size for the actor, the critics and SAC's entropy
    /// coefficient.
    pub learning_rate: f64,
    /// Env steps over which the step size falls linearly to 0 (RL Zoo's
    /// `lin_7.3e-4` over its 500,000 steps); 0 keeps it constant.
    pub learning_rate_decay_steps: u64,
    /// Replay buffer capacity.
    pub buffer_size: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Discount factor.
    pub gamma: f64,
    /// Soft target update rate.
    pub tau: f64,
    /// Env steps of uniformly random actions before the first update.
    pub learning_starts: u64,
    /// Env steps between two rounds of updates.
    pub train_every: u64,
    /// Updates per round.
    pub gradient_steps: u32,
    /// Training episodes at most; the run's stop rule may end it sooner.
    pub episodes: u64,
    /// Flush subnormal floats to zero while the networks compute.
    pub flush_denormals: bool,
    /// SAC's entropy coefficient.
    pub sac: SacConfig,
    /// TD3's noises and delay.
    pub td3: Td3Config,
    /// The controller as a teacher.
    pub guide: GuideConfig,
    /// The heuristic (the paper's vanishing bias on the reward, or off).
    pub heuristic: HeuristicConfig,
    /// The environment: gymnasium's defaults with continuous actions
    /// (`continuous` may be left out).
    #[serde(deserialize_with = "continuous_env")]
    pub env: LunarLanderConfig,
}

impl Default for AcConfig {
    fn default() -> Self {
        AcConfig {
            algorithm: Algorithm::Sac,
            hidden: vec![256, 256],
            learning_rate: 3e-4,
            learning_rate_decay_steps: 0,
            buffer_size: 1_000_000,
            batch_size: 256,
            gamma: 0.99,
            tau: 0.005,
            learning_starts: 100,
            train_every: 1,
            gradient_steps: 1,
            episodes: 1000,
            flush_denormals: true,
            sac: SacConfig::default(),
            td3: Td3Config::default(),
            guide: GuideConfig::default(),
            heuristic: HeuristicConfig::default(),
            env: LunarLanderConfig {
                continuous: true,
                ..LunarLanderConfig::default()
            },
        }
    }
}

/// `[env]` with `continuous = true` unless the table says otherwise (and
/// then validation refuses it, naming the key).
fn continuous_env<'de, D: Deserializer<'de>>(d: D) -> Result<LunarLanderConfig, D::Error> {
    let mut table = toml::Table::deserialize(d)?;
    table
        .entry("continuous")
        .or_insert(toml::Value::Boolean(true));
    toml::Value::Table(table)
        .try_into()
        .map_err(serde::de::Error::custom)
}

/// [`ConfigError::check`] as this crate's error.
fn check(
    ok: bool,
    key: &str,
    value: impl std::fmt::Display,
    allowed: &'static str,
) -> Result<(), AcError> {
    ConfigError::check(ok, key, value, allowed).map_err(AcError::Config)
}

impl AcConfig {
    /// Parses TOML (missing keys keep their defaults) and validates it.
    pub fn from_toml_str(text: &str) -> Result<AcConfig, AcError> {
        let config: AcConfig =
            toml::from_str(text).map_err(|e| AcError::ConfigParse(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("an AcConfig always serialises")
    }

    /// The actor's layer sizes: 8 inputs, the hidden widths, and 4 outputs
    /// for SAC (each action's mean, then each one's log standard
    /// deviation) or 2 for TD3 (the action before its tanh).
    pub fn actor_sizes(&self) -> Vec<usize> {
        let outputs = match self.algorithm {
            Algorithm::Sac => 2 * crate::ACTION_DIM,
            Algorithm::Td3 => crate::ACTION_DIM,
        };
        let mut sizes = vec![crate::OBS_DIM];
        sizes.extend(&self.hidden);
        sizes.push(outputs);
        sizes
    }

    /// Each critic's layer sizes: the observation and the action in, one
    /// value out.
    pub fn critic_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![crate::OBS_DIM + crate::ACTION_DIM];
        sizes.extend(&self.hidden);
        sizes.push(1);
        sizes
    }

    /// Updates per env step.
    pub fn replay_ratio(&self) -> f64 {
        f64::from(self.gradient_steps) / self.train_every as f64
    }

    /// Adam's step size after `env_steps` env steps.
    pub fn learning_rate_at(&self, env_steps: u64) -> f64 {
        fading(
            self.learning_rate,
            self.learning_rate_decay_steps,
            env_steps,
        )
    }

    /// Checks every value; the error names the key, the value and the
    /// allowed range.
    pub fn validate(&self) -> Result<(), AcError> {
        let lr = self.learning_rate;
        check(
            (1e-6..=1e-2).contains(&lr),
            "learning_rate",
            lr,
            "1e-6 to 1e-2",
        )?;
        check_hidden(&self.hidden).map_err(AcError::Config)?;
        check(
            (1..=10_000_000).contains(&self.buffer_size),
            "buffer_size",
            self.buffer_size,
            "1 to 10000000",
        )?;
        check(
            (2..=8192).contains(&self.batch_size),
            "batch_size",
            self.batch_size,
            "2 to 8192",
        )?;
        check(
            (0.0..1.0).contains(&self.gamma),
            "gamma",
            self.gamma,
            "[0, 1)",
        )?;
        check(self.tau > 0.0 && self.tau <= 1.0, "tau", self.tau, "(0, 1]")?;
        check(
            (1..=1000).contains(&self.train_every),
            "train_every",
            self.train_every,
            "1 to 1000",
        )?;
        check(
            (1..=1000).contains(&self.gradient_steps),
            "gradient_steps",
            self.gradient_steps,
            "1 to 1000",
        )?;
        check(self.episodes >= 1, "episodes", self.episodes, "at least 1")?;
        self.validate_sections()?;
        check_shared_sections(&self.heuristic, &self.env, true).map_err(AcError::Config)
    }

    fn validate_sections(&self) -> Result<(), AcError> {
        let sac = &self.sac;
        check(
            sac.alpha_init > 0.0 && sac.alpha_init <= 100.0,
            "sac.alpha_init",
            sac.alpha_init,
            "(0, 100]",
        )?;
        check(
            (-10.0..=10.0).contains(&sac.target_entropy),
            "sac.target_entropy",
            sac.target_entropy,
            "-10 to 10 (SB3: -2, minus the action's dimension)",
        )?;
        let td3 = &self.td3;
        check(
            (1..=100).contains(&td3.policy_delay),
            "td3.policy_delay",
            td3.policy_delay,
            "1 to 100",
        )?;
        for (key, value) in [
            ("td3.target_noise", td3.target_noise),
            ("td3.target_noise_clip", td3.target_noise_clip),
            ("td3.action_noise", td3.action_noise),
        ] {
            check((0.0..=2.0).contains(&value), key, value, "0 to 2")?;
        }
        self.guide.validate()
    }
}

impl GuideConfig {
    /// Checks the teacher's keys: ranges, and nothing that uses
    /// demonstrations without any.
    fn validate(&self) -> Result<(), AcError> {
        let guide = self;
        check(
            guide.demos.is_empty() || guide.demo_episodes > 0,
            "guide.demos",
            format!("{:?}", guide.demos),
            "\"\" unless guide.demo_episodes >= 1 (how many of its episodes to take)",
        )?;
        check(
            (0.0..=1.0).contains(&guide.demo_share),
            "guide.demo_share",
            guide.demo_share,
            "0 to 1",
        )?;
        check(
            guide.demo_share == 0.0 || guide.demo_episodes > 0,
            "guide.demo_share",
            guide.demo_share,
            "0 unless guide.demo_episodes > 0 (no demonstrations to draw from)",
        )?;
        check(
            (0.0..=100.0).contains(&guide.bc_weight),
            "guide.bc_weight",
            guide.bc_weight,
            "0 to 100 (TD3+BC's alpha 2.5 is 0.4)",
        )?;
        check(
            guide.bc_weight == 0.0 || guide.demo_episodes > 0,
            "guide.bc_weight",
            guide.bc_weight,
            "0 unless guide.demo_episodes > 0 (no demonstrations to clone)",
        )?;
        check(
            guide.pretrain_updates == 0 || guide.demo_episodes > 0,
            "guide.pretrain_updates",
            guide.pretrain_updates,
            "0 unless guide.demo_episodes > 0 (no demonstrations to pretrain on)",
        )?;
        check(
            guide.demo_episodes == 0
                || guide.demo_share > 0.0
                || guide.bc_weight > 0.0
                || guide.pretrain_updates > 0,
            "guide.demo_episodes",
            guide.demo_episodes,
            "0 unless demo_share, bc_weight or pretrain_updates uses the demonstrations",
        )?;
        check(
            (0.0..=1.0).contains(&guide.propose),
            "guide.propose",
            guide.propose,
            "0 to 1",
        )?;
        check(
            !guide.q_filter || guide.bc_weight > 0.0,
            "guide.q_filter",
            guide.q_filter,
            "false unless guide.bc_weight > 0 (it filters the cloning term)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn env_is_continuous_unless_told_otherwise() {
        let c = AcConfig::from_toml_str("[env]\ngravity = -9.0\n").unwrap();
        assert!(c.env.continuous);
        assert_eq!(c.env.gravity, -9.0);
        let e = AcConfig::from_toml_str("[env]\ncontinuous = false\n").unwrap_err();
        assert!(e.to_string().contains("env.continuous"), "{e}");
    }

    #[test]
    fn bad_values_name_key_value_and_range() {
        for (text, key, range) in [
            ("tau = 0.0", "tau = 0", "(0, 1]"),
            ("hidden = []", "hidden = []", "1 to 8 layers"),
            ("guide.bc_weight = 0.5", "guide.bc_weight = 0.5", "0 unless"),
            ("td3.action_noise = -1.0", "td3.action_noise = -1", "0 to 2"),
        ] {
            let text = match text.split_once('.') {
                Some((table, rest)) if table == "guide" || table == "td3" => {
                    format!("[{table}]\n{rest}\n")
                }
                _ => format!("{text}\n"),
            };
            let e = AcConfig::from_toml_str(&text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(range), "{text}: {e}");
        }
        let e = AcConfig::from_toml_str("batch = 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `batch`"), "{e}");
    }

    #[test]
    fn schedules_fade_linearly_to_zero() {
        let g = GuideConfig {
            demo_share: 0.5,
            demo_decay_steps: 100,
            ..GuideConfig::default()
        };
        assert_eq!(g.demo_share_at(0), 0.5);
        assert_eq!(g.demo_share_at(50), 0.25);
        assert_eq!(g.demo_share_at(500), 0.0);
        let c = AcConfig {
            learning_rate_decay_steps: 10,
            ..AcConfig::default()
        };
        assert!((c.learning_rate_at(5) - 1.5e-4).abs() < 1e-12);
    }
}
