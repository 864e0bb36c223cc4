//! `lunarlab rollout`: one episode as JSON lines on stdout.

use std::cell::RefCell;
use std::io::{BufWriter, Write};

use anyhow::Result;
use clap::Args;
use lunarlab_env::Action;
use serde::Serialize;

use crate::episode::{self, EpisodeArgs};

/// Examples shown by `lunarlab rollout --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab rollout --seed 0 --policy heuristic
  lunarlab rollout --seed 3 --policy random --continuous --wind 15 --turbulence 1.5
  lunarlab rollout --seed 7 --actions actions.txt --max-steps 200

Line 0 is {\"t\":0,\"obs\":[...]} (the reset observation); every later line is
{\"t\":k,\"action\":...,\"obs\":[...],\"reward\":r,\"terminated\":b,\"truncated\":b}.
Floats are printed in their shortest round-trip form (f32 obs, f64 reward).";

/// Flags of `lunarlab rollout`.
#[derive(Debug, Args)]
pub struct RolloutArgs {
    #[command(flatten)]
    episode: EpisodeArgs,
}

#[derive(Serialize)]
struct ResetLine<'a> {
    t: u32,
    obs: &'a [f32; 8],
}

#[derive(Serialize)]
#[serde(untagged)]
enum JsonAction {
    Discrete(u8),
    Continuous([f64; 2]),
}

#[derive(Serialize)]
struct StepLine<'a> {
    t: u32,
    action: JsonAction,
    obs: &'a [f32; 8],
    reward: f64,
    terminated: bool,
    truncated: bool,
}

/// Runs `lunarlab rollout`. A reader that stops early (`lunarlab rollout |
/// head`) ends the episode quietly rather than as an error.
pub fn run(args: &RolloutArgs) -> Result<()> {
    match write_episode(args) {
        Err(err) if is_broken_pipe(&err) => Ok(()),
        result => result,
    }
}

/// Whether `err` comes from writing to a pipe whose reader has gone.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        let kind = cause
            .downcast_ref::<std::io::Error>()
            .map(std::io::Error::kind)
            .or_else(|| {
                cause
                    .downcast_ref::<serde_json::Error>()
                    .and_then(serde_json::Error::io_error_kind)
            });
        kind == Some(std::io::ErrorKind::BrokenPipe)
    })
}

/// Plays the episode and prints every line.
fn write_episode(args: &RolloutArgs) -> Result<()> {
    let out = RefCell::new(BufWriter::new(std::io::stdout().lock()));
    episode::play(
        &args.episode,
        None,
        |_, obs| write_line(&out, &ResetLine { t: 0, obs }),
        |env, action, step| {
            let action = match *action {
                Action::Discrete(a) => JsonAction::Discrete(a),
                Action::Continuous(a) => JsonAction::Continuous(a),
            };
            let line = StepLine {
                t: env.elapsed_steps(),
                action,
                obs: &step.obs,
                reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
            };
            write_line(&out, &line)
        },
    )?;
    out.borrow_mut().flush()?;
    Ok(())
}

/// Writes one JSON object and a newline.
fn write_line(out: &RefCell<impl Write>, value: &impl Serialize) -> Result<()> {
    let mut out = out.borrow_mut();
    serde_json::to_writer(&mut *out, value)?;
    out.write_all(b"\n")?;
    Ok(())
}
