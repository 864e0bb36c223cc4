//! [`Recording`]: one episode drawn frame by frame into a GIF and/or a
//! strip of every K-th frame, whoever flies it; [`record`] plays and
//! records one.

use std::cell::RefCell;
use std::path::Path;

use lunarlab_env::{Episode, LunarLander, PlayError, Scene};

use crate::{write_strip, Frame, GifRecorder, RenderError, Renderer};

/// Where a recorded episode goes: a GIF and/or a strip of every `every`-th
/// frame (and the last), `columns` to a row.
#[derive(Debug, Clone, Copy)]
pub struct Targets<'a> {
    /// The GIF file.
    pub gif: Option<&'a Path>,
    /// The PNG strip.
    pub strip: Option<&'a Path>,
    /// Step between strip frames (at least 1).
    pub every: u32,
    /// Frames per strip row.
    pub columns: usize,
}

/// What a finished recording wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recorded {
    /// Frames in the GIF, if one was written.
    pub gif_frames: Option<u64>,
    /// Frames in the strip, if one was written.
    pub strip_frames: Option<usize>,
}

/// An episode being recorded: call [`Recording::frame`] with the scene after
/// the reset and after every step, then [`Recording::finish`].
pub struct Recording<'a> {
    targets: Targets<'a>,
    renderer: Renderer,
    gif: Option<GifRecorder>,
    strip: Vec<(u32, Frame)>,
    last: Option<(u32, Frame)>,
}

impl<'a> Recording<'a> {
    /// Starts a recording into `targets` (the GIF is opened now, so a bad
    /// path fails before the episode is played).
    pub fn new(targets: Targets<'a>) -> Result<Recording<'a>, RenderError> {
        Ok(Recording {
            gif: targets.gif.map(GifRecorder::create).transpose()?,
            renderer: Renderer::new(),
            strip: Vec::new(),
            last: None,
            targets,
        })
    }

    /// Draws one scene: into the GIF, and into the strip if its step is a
    /// multiple of `every` (the latest other frame is kept as the last).
    pub fn frame(&mut self, scene: &Scene) -> Result<(), RenderError> {
        let frame = self.renderer.draw(scene);
        if let Some(gif) = &mut self.gif {
            gif.push(&frame)?;
        }
        if scene.step.is_multiple_of(self.targets.every.max(1)) {
            self.strip.push((scene.step, frame));
            self.last = None;
        } else {
            self.last = Some((scene.step, frame));
        }
        Ok(())
    }

    /// Writes the GIF and the strip (with the episode's last frame).
    pub fn finish(mut self) -> Result<Recorded, RenderError> {
        let gif_frames = self.gif.take().map(GifRecorder::finish).transpose()?;
        let strip_frames = match self.targets.strip {
            Some(path) => {
                self.strip.extend(self.last.take());
                write_strip(path, &self.strip, self.targets.columns)?;
                Some(self.strip.len())
            }
            None => None,
        };
        Ok(Recorded {
            gif_frames,
            strip_frames,
        })
    }
}

/// What one recorded episode amounted to.
#[derive(Debug, Clone, Copy)]
pub struct Rendered {
    /// Steps played.
    pub steps: u32,
    /// The episode's return.
    pub total_reward: f64,
    /// What was written.
    pub recorded: Recorded,
}

/// Plays `episode` (see [`lunarlab_env::play`]) and writes it to `targets`:
/// the frame after the reset and after every step. The recording's own
/// errors (a GIF or strip that cannot be written) come as
/// [`PlayError::Callback`].
pub fn record(episode: Episode, targets: Targets) -> Result<Rendered, PlayError<RenderError>> {
    let recording = RefCell::new(Recording::new(targets).map_err(PlayError::Callback)?);
    let draw = |env: &LunarLander| {
        let scene = env.scene().expect("play calls back only after the reset");
        recording.borrow_mut().frame(&scene)
    };
    let mut total_reward = 0.0;
    let mut steps = 0;
    lunarlab_env::play(
        episode,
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
        recorded: recording
            .into_inner()
            .finish()
            .map_err(PlayError::Callback)?,
    })
}
