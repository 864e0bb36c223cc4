//! `lunarlab render`: one scripted episode as a GIF and/or a PNG strip.

use anyhow::Result;
use clap::Args;

use crate::episode::EpisodeArgs;

/// Examples shown by `lunarlab render --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab render --seed 0 --policy heuristic --gif lander.gif --strip lander.png --every 40";

/// Flags of `lunarlab render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    #[command(flatten)]
    episode: EpisodeArgs,
}

/// Runs `lunarlab render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let _ = &args.episode;
    anyhow::bail!("render: being written")
}
