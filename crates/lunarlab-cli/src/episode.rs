//! The flags that choose an environment and a scripted policy, shared by
//! `rollout` and `render`, and the episode they describe.

use lunarlab_env::seeds::{EVAL_SEED_BASE, RANDOM_POLICY_SEED_OFFSET};
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use lunarlab_env::{
    Action, BaselinePolicy, EnvError, Episode, LunarLander, LunarLanderConfig, Observation, Pilot,
    PlayError, Policy, Step,
};

use crate::actions_file;

/// Which environment to build and who flies the lander.
#[derive(Debug, Args)]
pub struct EpisodeArgs {
    /// Seed passed to reset, as `env.reset(seed=S)` in gymnasium
    /// [default: 0; for a trained run, 2^40, the first held-out seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Scripted policy: heuristic (gymnasium's controller), random or noop.
    #[arg(long, default_value = "heuristic", value_parser = ["heuristic", "random", "noop"])]
    pub policy: String,
    /// Seed of the random policy's own stream [default: seed + 1000000].
    #[arg(long)]
    pub policy_seed: Option<u64>,
    /// Replay actions from a file instead of a policy: one per line, an
    /// integer 0..=3, or two floats separated by a space for --continuous
    /// (blank lines and # comments are skipped). The episode stops when it
    /// ends or the file runs out; extra actions are ignored.
    #[arg(long, value_name = "FILE", conflicts_with = "policy")]
    pub actions: Option<PathBuf>,
    /// Continuous actions (LunarLanderContinuous).
    #[arg(long)]
    pub continuous: bool,
    /// Gravity, strictly between -12 and 0.
    #[arg(long, default_value_t = -10.0, allow_negative_numbers = true)]
    pub gravity: f64,
    /// Enable wind with this peak force (0..=20).
    #[arg(long, value_name = "W", allow_negative_numbers = true)]
    pub wind: Option<f64>,
    /// Turbulence peak torque (0..=2); enables wind (power 15 unless --wind).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub turbulence: Option<f64>,
    /// Time limit in steps (gymnasium's TimeLimit).
    #[arg(long, default_value_t = 1000)]
    pub max_steps: u32,
}

impl EpisodeArgs {
    /// The environment configuration these flags describe.
    pub fn config(&self) -> LunarLanderConfig {
        let defaults = LunarLanderConfig::default();
        LunarLanderConfig {
            continuous: self.continuous,
            gravity: self.gravity,
            enable_wind: self.wind.is_some() || self.turbulence.is_some(),
            wind_power: self.wind.unwrap_or(defaults.wind_power),
            turbulence_power: self.turbulence.unwrap_or(defaults.turbulence_power),
            max_episode_steps: self.max_steps,
        }
    }
}

/// Prefixes a configuration error with the flag that set the field, since
/// the environment names its own field (`wind_power`), not the flag (`--wind`).
fn flag_error(err: EnvError) -> anyhow::Error {
    let flag = match &err {
        EnvError::Config(c) => match c.key.as_str() {
            "gravity" => Some("--gravity"),
            "wind_power" => Some("--wind"),
            "turbulence_power" => Some("--turbulence"),
            "max_episode_steps" => Some("--max-steps"),
            _ => None,
        },
        _ => None,
    };
    match flag {
        Some(flag) => anyhow::Error::new(err).context(flag),
        None => err.into(),
    }
}

/// A trained agent to fly instead of the scripted policy, and the
/// environment it was trained in.
pub type Agent<'a> = (&'a mut dyn Policy, LunarLanderConfig);

/// The episode the flags (or `agent`, if given) describe: its environment,
/// reset seed and pilot, with the flags checked and an actions file read.
pub fn episode<'a>(args: &EpisodeArgs, agent: Option<Agent<'a>>) -> Result<Episode<'a>> {
    let config = agent
        .as_ref()
        .map_or_else(|| args.config(), |(_, config)| *config);
    if args.policy_seed.is_some() && (args.policy != "random" || args.actions.is_some()) {
        anyhow::bail!("--policy-seed only applies to --policy random");
    }
    // Checked here too (play builds the environment), so a bad flag is
    // named before the actions file is read.
    config.validate().map_err(flag_error)?;
    let seed = args
        .seed
        .unwrap_or(if agent.is_some() { EVAL_SEED_BASE } else { 0 });
    let pilot = match (&args.actions, agent) {
        (_, Some((policy, _))) => Pilot::Policy(Box::new(policy)),
        (Some(path), None) => Pilot::Replay(actions_file::read(path, config.continuous)?),
        (None, None) => {
            let seed = args
                .policy_seed
                .unwrap_or(seed.wrapping_add(RANDOM_POLICY_SEED_OFFSET));
            Pilot::Policy(Box::new(
                BaselinePolicy::by_name(&args.policy, seed, config.continuous)
                    .with_context(|| format!("unknown policy {:?}", args.policy))?,
            ))
        }
    };
    Ok(Episode {
        config,
        seed,
        pilot,
    })
}

/// An episode's error in the flags' words: a configuration error names its
/// flag.
pub fn play_error<E: Into<anyhow::Error>>(err: PlayError<E>) -> anyhow::Error {
    match err {
        PlayError::Config(err) => flag_error(err),
        PlayError::Step(err) => err.into(),
        PlayError::Callback(err) => err.into(),
    }
}

/// Plays the episode the flags (or `agent`) describe, calling `on_reset`
/// with the first observation and `on_step` after every step (see
/// [`lunarlab_env::play`]).
pub fn play(
    args: &EpisodeArgs,
    agent: Option<Agent>,
    on_reset: impl FnMut(&LunarLander, &Observation) -> Result<()>,
    on_step: impl FnMut(&LunarLander, &Action, &Step) -> Result<()>,
) -> Result<()> {
    lunarlab_env::play(episode(args, agent)?, on_reset, on_step).map_err(play_error)
}
