//! Contact strips: a few frames of an episode in one labelled PNG.

use std::path::Path;

use crate::frame::write_png_atomic;
use crate::{Frame, RenderError};

/// Space between and around thumbnails, in pixels.
const GAP: u32 = 4;
/// Height of the label band above each thumbnail, in pixels.
const LABEL_H: u32 = 18;
/// Scale of the 5x7 label font (each font pixel is 2x2).
const LABEL_SCALE: u32 = 2;
/// Colour of the gaps and label bands.
const BACKGROUND: [u8; 3] = [48, 48, 56];
/// Colour of the label text.
const LABEL: [u8; 3] = [235, 235, 235];

/// The `(width, height)` in pixels of the PNG that [`write_strip`] makes
/// from `count` frames of `frame_width` x `frame_height` in `columns`
/// columns: half-size thumbnails, each under an 18 px label band, with 4 px
/// gaps between and around them. `columns` is capped at `count`.
pub fn strip_size(frame_width: u32, frame_height: u32, count: usize, columns: usize) -> (u32, u32) {
    if count == 0 || columns == 0 {
        return (0, 0);
    }
    let columns = columns.min(count) as u32;
    let rows = count.div_ceil(columns as usize) as u32;
    let (tw, th) = (frame_width / 2, frame_height / 2);
    (
        columns * tw + (columns + 1) * GAP,
        rows * (LABEL_H + th) + (rows + 1) * GAP,
    )
}

/// Writes `frames` as a grid PNG at `path`, left to right then top to bottom,
/// each frame at half size under the label `frame N` (N being the step number
/// paired with it). Meant for reports and reviews, where a GIF cannot be
/// printed or diffed.
///
/// All frames must have the same size; `columns` must be at least 1 (more
/// columns than frames is fine). The file appears at `path` only once
/// complete.
pub fn write_strip(
    path: impl AsRef<Path>,
    frames: &[(u32, Frame)],
    columns: usize,
) -> Result<(), RenderError> {
    let path = path.as_ref();
    let Some((_, first)) = frames.first() else {
        return Err(RenderError::NoFrames {
            path: path.to_path_buf(),
        });
    };
    if columns == 0 {
        return Err(RenderError::BadArgument {
            path: path.to_path_buf(),
            reason: "a strip needs at least one column".into(),
        });
    }
    let size = (first.width(), first.height());
    if let Some((_, odd)) = frames.iter().find(|(_, f)| (f.width(), f.height()) != size) {
        return Err(RenderError::FrameSize {
            path: path.to_path_buf(),
            expected: size,
            got: (odd.width(), odd.height()),
        });
    }
    let (width, height) = strip_size(size.0, size.1, frames.len(), columns);
    let columns = columns.min(frames.len());
    let (tw, th) = (size.0 / 2, size.1 / 2);
    let mut canvas = Frame::filled(width, height, BACKGROUND);
    for (i, (step, frame)) in frames.iter().enumerate() {
        let col = (i % columns) as u32;
        let row = (i / columns) as u32;
        let x = GAP + col * (tw + GAP);
        let y = GAP + row * (LABEL_H + th + GAP);
        let label = format!("frame {step}");
        let (_, text_h) = Frame::text_size(&label, LABEL_SCALE);
        let text_y = y + (LABEL_H - text_h) / 2;
        canvas.draw_text(x as i32 + 2, text_y as i32, &label, LABEL_SCALE, LABEL);
        canvas.blit(&frame.half_size(), x as i32, (y + LABEL_H) as i32);
    }
    write_png_atomic(path, &canvas)
}
