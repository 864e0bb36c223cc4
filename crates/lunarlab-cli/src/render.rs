//! `lunarlab render`: one scripted episode as a GIF and/or a PNG strip.

use std::cell::RefCell;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use lunarlab_env::{LunarLander, Policy};
use lunarlab_render::{Recorded, Recording, Targets};
use lunarlab_train::Run;

use crate::episode::{self, Agent, EpisodeArgs};

/// Examples shown by `lunarlab render --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab render --seed 0 --policy heuristic --gif lander.gif --strip lander.png --every 40
  lunarlab render --seed 4 --policy random --continuous --gif random.gif
  lunarlab render runs/dqn-h --seed 7 --gif agent.gif --strip agent.png

The strip holds frames 0, K, 2K, ... and the episode's last frame, labelled
with their step, as the paper's figures show them.";

/// Flags of `lunarlab render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A trained run to fly (instead of --policy); its environment settings
    /// replace the environment flags.
    run: Option<PathBuf>,
    /// Which seed of the run.
    #[arg(long, default_value_t = 0, requires = "run")]
    run_seed: u64,
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Write the whole episode as an animated GIF (50 frames per second).
    #[arg(long, value_name = "FILE")]
    gif: Option<PathBuf>,
    /// Write a PNG strip of every K-th frame (see --every).
    #[arg(long, value_name = "FILE")]
    strip: Option<PathBuf>,
    /// Step between strip frames.
    #[arg(long, value_name = "K", default_value_t = 40, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Frames per row in the strip.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u16).range(1..))]
    columns: u16,
}

/// What one rendered episode amounted to.
#[derive(Debug, Clone, Copy)]
pub struct Rendered {
    /// Steps played.
    pub steps: u32,
    /// The episode's return.
    pub total_reward: f64,
    /// What was written.
    pub recorded: Recorded,
}

/// Plays one episode as `episode` (and `agent`, if given) say, and writes it
/// to `targets`.
pub fn record(episode: &EpisodeArgs, agent: Option<Agent>, targets: Targets) -> Result<Rendered> {
    if targets.gif.is_none() && targets.strip.is_none() {
        bail!("nothing to write: give --gif FILE and/or --strip FILE");
    }
    let recording = RefCell::new(Recording::new(targets)?);
    let draw = |env: &LunarLander| -> Result<()> {
        let scene = env.scene().context("no episode to draw")?;
        Ok(recording.borrow_mut().frame(&scene)?)
    };
    let mut total_reward = 0.0;
    let mut steps = 0;
    episode::play(
        episode,
        agent,
        |env, _| draw(env),
        |env, _, step| {
            total_reward += step.reward;
            steps += 1;
            draw(env)
        },
    )?;
    Ok(Rendered {
        steps,
        total_reward,
        recorded: recording.into_inner().finish()?,
    })
}

/// Runs `lunarlab render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let run = args.run.as_deref().map(Run::open).transpose()?;
    let trained = match &run {
        Some(run) => Some((run.load_seed(args.run_seed)?, run.config().agent.env())),
        None => None,
    };
    let mut policy = trained.as_ref().map(|(t, env)| (t.policy(0.0), *env));
    let agent = policy
        .as_mut()
        .map(|(p, config)| (p.as_mut() as &mut dyn Policy, *config));
    let rendered = record(
        &args.episode,
        agent,
        Targets {
            gif: args.gif.as_deref(),
            strip: args.strip.as_deref(),
            every: args.every,
            columns: usize::from(args.columns),
        },
    )?;
    if let (Some(path), Some(frames)) = (&args.gif, rendered.recorded.gif_frames) {
        eprintln!("wrote {} ({frames} frames)", path.display());
    }
    if let (Some(path), Some(frames)) = (&args.strip, rendered.recorded.strip_frames) {
        eprintln!("wrote {} ({frames} frames)", path.display());
    }
    eprintln!(
        "episode: {} steps, return {:.2}",
        rendered.steps, rendered.total_reward
    );
    Ok(())
}
