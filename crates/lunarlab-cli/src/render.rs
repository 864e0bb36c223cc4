//! `lunarlab render`: one scripted episode as a GIF and/or a PNG strip.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use lunarlab_env::Policy;
use lunarlab_render::Targets;
use lunarlab_train::Run;

use crate::episode::{self, EpisodeArgs};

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
    if args.gif.is_none() && args.strip.is_none() {
        bail!("nothing to write: give --gif FILE and/or --strip FILE");
    }
    let episode = episode::episode(&args.episode, agent)?;
    let rendered = lunarlab_render::record(
        episode,
        Targets {
            gif: args.gif.as_deref(),
            strip: args.strip.as_deref(),
            every: args.every,
            columns: usize::from(args.columns),
        },
    )
    .map_err(episode::play_error)?;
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
