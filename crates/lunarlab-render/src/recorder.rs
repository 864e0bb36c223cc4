//! Streaming frames into an animated GIF.

use std::borrow::Cow;

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use lunarlab_io::AtomicFile;

use crate::atomic::{create, io_error};
use crate::palette::{Palette, TRANSPARENT};
use crate::{Frame, RenderError, FPS};

/// GIF delays are in hundredths of a second; one environment step lasts
/// 100 / FPS = 2 of them.
const CS_PER_STEP: u32 = 100 / FPS;

/// Writes frames to an animated, endlessly looping GIF as they come, at
/// gymnasium's 50 fps, without holding the episode in memory.
///
/// The GIF is written to a temporary file beside the destination and renamed
/// onto it by [`GifRecorder::finish`]; dropping the recorder unfinished (or a
/// crash) never leaves a partial GIF at the destination.
///
/// Encoding is fast because it skips colour quantisation: all frames share
/// one fixed palette holding every colour the renderer paints, and each frame
/// after the first stores only the rectangle that changed, with unchanged
/// pixels inside it transparent.
pub struct GifRecorder {
    encoder: Option<gif::Encoder<BufWriter<AtomicFile>>>,
    /// The opened temporary file until the first frame fixes the size.
    file: Option<AtomicFile>,
    dest: PathBuf,
    palette: Palette,
    keep_every: u32,
    pushed: u64,
    written: u64,
    size: (u32, u32),
    /// RGB of the last frame written, to find what changed.
    prev: Vec<u8>,
    /// The most recent frame skipped by `keep_every`, written by `finish` so
    /// the GIF always ends on the episode's last frame.
    held: Option<Frame>,
    indexed: Vec<u8>,
}

impl std::fmt::Debug for GifRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifRecorder")
            .field("path", &self.dest.as_path())
            .field("keep_every", &self.keep_every)
            .field("size", &self.size)
            .field("pushed", &self.pushed)
            .field("written", &self.written)
            .finish_non_exhaustive()
    }
}

impl GifRecorder {
    /// Starts a GIF destined for `path`. Fails at once (leaving nothing
    /// behind) if the directory does not exist or is not writable.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, RenderError> {
        let file = create(path.as_ref())?;
        Ok(GifRecorder {
            encoder: None,
            file: Some(file),
            dest: path.as_ref().to_path_buf(),
            palette: Palette::new(),
            keep_every: 1,
            pushed: 0,
            written: 0,
            size: (0, 0),
            prev: Vec::new(),
            held: None,
            indexed: Vec::new(),
        })
    }

    /// Keeps only every `n`-th pushed frame (the 1st, the (n+1)-th, ...) and
    /// shows each for `n` steps, so the GIF still plays in real time but is
    /// about `n` times smaller. The last pushed frame is always kept. `0`
    /// counts as 1. Set it before pushing frames.
    pub fn keep_every(mut self, n: u32) -> Self {
        self.keep_every = n.max(1);
        self
    }

    /// The destination path given to [`GifRecorder::create`].
    pub fn path(&self) -> &Path {
        self.dest.as_path()
    }

    /// Frames pushed so far, kept or not.
    pub fn frames_pushed(&self) -> u64 {
        self.pushed
    }

    /// Adds the next frame. All frames must have the first frame's size.
    pub fn push(&mut self, frame: &Frame) -> Result<(), RenderError> {
        self.check_size(frame)?;
        let index = self.pushed;
        self.pushed += 1;
        if !index.is_multiple_of(u64::from(self.keep_every)) {
            self.held = Some(frame.clone());
            return Ok(());
        }
        self.held = None;
        self.encode(frame)
    }

    /// Writes the trailer, flushes to disk and renames the GIF into place.
    /// Returns the number of frames in the GIF. Fails with
    /// [`RenderError::NoFrames`] (and writes nothing) if no frame was pushed.
    pub fn finish(mut self) -> Result<u64, RenderError> {
        if let Some(held) = self.held.take() {
            self.encode(&held)?;
        }
        let path = self.dest.as_path().to_path_buf();
        let Some(encoder) = self.encoder.take() else {
            return Err(RenderError::NoFrames { path });
        };
        let mut out = encoder.into_inner().map_err(|e| io_error(&path, e))?;
        out.flush().map_err(|e| io_error(&path, e))?;
        let file = out
            .into_inner()
            .map_err(|e| io_error(&path, e.into_error()))?;
        file.commit().map_err(|e| io_error(&path, e))?;
        Ok(self.written)
    }

    /// Fixes the size on the first frame (and starts the encoder); rejects
    /// frames of another size later.
    fn check_size(&mut self, frame: &Frame) -> Result<(), RenderError> {
        let got = (frame.width(), frame.height());
        if self.encoder.is_some() {
            if got != self.size {
                return Err(self.size_error(self.size, got));
            }
            return Ok(());
        }
        let limit = u32::from(u16::MAX);
        if got.0 == 0 || got.1 == 0 || got.0 > limit || got.1 > limit {
            return Err(self.size_error((limit, limit), got));
        }
        let path = self.dest.as_path().to_path_buf();
        let file = self
            .file
            .take()
            .expect("file is kept until the encoder starts");
        let gif_err = |source| RenderError::Gif {
            path: path.clone(),
            source,
        };
        let mut encoder = gif::Encoder::new(
            BufWriter::new(file),
            got.0 as u16,
            got.1 as u16,
            &self.palette.gif_bytes(),
        )
        .map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        self.encoder = Some(encoder);
        self.size = got;
        self.prev = vec![0; got.0 as usize * got.1 as usize * 3];
        Ok(())
    }

    fn size_error(&self, expected: (u32, u32), got: (u32, u32)) -> RenderError {
        RenderError::FrameSize {
            path: self.dest.as_path().to_path_buf(),
            expected,
            got,
        }
    }

    /// Encodes one kept frame: whole for the first, else its changed part.
    fn encode(&mut self, frame: &Frame) -> Result<(), RenderError> {
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let rgb = frame.rgb();
        let rect = if self.written == 0 {
            Some((0, 0, w, h))
        } else {
            changed_rect(&self.prev, rgb, w, h)
        };
        let delay = (CS_PER_STEP * self.keep_every).min(u32::from(u16::MAX)) as u16;
        let mut out = gif::Frame {
            delay,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        };
        self.indexed.clear();
        match rect {
            None => {
                out.width = 1;
                out.height = 1;
                out.transparent = Some(TRANSPARENT);
                self.indexed.push(TRANSPARENT);
            }
            Some((x0, y0, x1, y1)) => {
                let first = self.written == 0;
                for y in y0..y1 {
                    let row = (y * w + x0) * 3..(y * w + x1) * 3;
                    let new = rgb[row.clone()].chunks_exact(3);
                    let old = self.prev[row].chunks_exact(3);
                    for (n, o) in new.zip(old) {
                        self.indexed.push(if !first && n == o {
                            TRANSPARENT
                        } else {
                            self.palette.index([n[0], n[1], n[2]])
                        });
                    }
                }
                out.left = x0 as u16;
                out.top = y0 as u16;
                out.width = (x1 - x0) as u16;
                out.height = (y1 - y0) as u16;
                out.transparent = (!first).then_some(TRANSPARENT);
            }
        }
        out.buffer = Cow::Borrowed(&self.indexed);
        let encoder = self.encoder.as_mut().expect("size checked before encoding");
        encoder
            .write_frame(&out)
            .map_err(|source| RenderError::Gif {
                path: self.dest.as_path().to_path_buf(),
                source,
            })?;
        self.prev.copy_from_slice(rgb);
        self.written += 1;
        Ok(())
    }
}

/// The smallest rectangle `(x0, y0, x1, y1)`, end-exclusive, outside which
/// the two `w` x `h` RGB images agree; `None` if they are identical.
fn changed_rect(
    old: &[u8],
    new: &[u8],
    w: usize,
    h: usize,
) -> Option<(usize, usize, usize, usize)> {
    let stride = w * 3;
    let rows_differ = |y: &usize| old[y * stride..][..stride] != new[y * stride..][..stride];
    let y0 = (0..h).find(rows_differ)?;
    let y1 = (y0..h).rfind(rows_differ).map_or(y0 + 1, |y| y + 1);
    let (mut x0, mut x1) = (w, 0);
    for y in y0..y1 {
        let o = &old[y * stride..][..stride];
        let n = &new[y * stride..][..stride];
        if let Some(first) = (0..w).find(|&x| o[3 * x..3 * x + 3] != n[3 * x..3 * x + 3]) {
            x0 = x0.min(first);
            let last = (first..w)
                .rfind(|&x| o[3 * x..3 * x + 3] != n[3 * x..3 * x + 3])
                .unwrap_or(first);
            x1 = x1.max(last + 1);
        }
    }
    Some((x0, y0, x1, y1))
}
