//! An RGB image: what the renderer produces and the writers consume.

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::atomic::{create, io_error};
use crate::font::{self, ADVANCE, GLYPH_H, GLYPH_W};
use crate::RenderError;

/// A `width` x `height` image stored as packed 8-bit RGB, rows top to bottom.
///
/// It is a plain byte buffer rather than a `tiny_skia::Pixmap` so callers can
/// hand it to any encoder or compare frames byte for byte.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Frame {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Frame {
    /// Wraps packed RGB bytes; `None` unless `rgb.len() == width * height * 3`.
    pub fn from_rgb(width: u32, height: u32, rgb: Vec<u8>) -> Option<Self> {
        (rgb.len() as u64 == u64::from(width) * u64::from(height) * 3).then_some(Frame {
            width,
            height,
            rgb,
        })
    }

    /// A frame filled with one colour, e.g. as a canvas to draw on.
    pub fn filled(width: u32, height: u32, color: [u8; 3]) -> Self {
        let rgb = color
            .iter()
            .copied()
            .cycle()
            .take(width as usize * height as usize * 3)
            .collect();
        Frame { width, height, rgb }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The packed RGB bytes, row by row from the top.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    /// Gives up the frame and returns its RGB bytes.
    pub fn into_rgb(self) -> Vec<u8> {
        self.rgb
    }

    /// The colour at column `x`, row `y` (row 0 is the top of the image).
    ///
    /// # Panics
    /// If `(x, y)` lies outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside a {}x{} frame",
            self.width,
            self.height
        );
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Sets one pixel; coordinates outside the frame are ignored so drawing
    /// code can clip for free.
    fn put(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            let i = (y as usize * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&color);
        }
    }

    /// Fills the rectangle with top-left corner `(x, y)`, clipped to the frame.
    pub fn fill_rect(&mut self, x: i32, y: i32, width: u32, height: u32, color: [u8; 3]) {
        for dy in 0..i64::from(height) {
            for dx in 0..i64::from(width) {
                self.put(i64::from(x) + dx, i64::from(y) + dy, color);
            }
        }
    }

    /// Draws `text` with the crate's 5x7 bitmap font, each font pixel a
    /// `scale` x `scale` square, top-left corner at `(x, y)`, clipped to the
    /// frame. Covers digits, lowercase letters (uppercase draws as lowercase)
    /// and common punctuation; other characters draw as a hollow box. Exists
    /// because tiny-skia has no text rendering and labels need only a few
    /// characters.
    pub fn draw_text(&mut self, x: i32, y: i32, text: &str, scale: u32, color: [u8; 3]) {
        let s = i64::from(scale.max(1));
        let mut pen = i64::from(x);
        for c in text.chars() {
            for (row, bits) in font::glyph(c).iter().enumerate() {
                for col in 0..GLYPH_W {
                    if bits & (0x10 >> col) != 0 {
                        let px = pen + i64::from(col) * s;
                        let py = i64::from(y) + row as i64 * s;
                        for dy in 0..s {
                            for dx in 0..s {
                                self.put(px + dx, py + dy, color);
                            }
                        }
                    }
                }
            }
            pen += i64::from(ADVANCE) * s;
        }
    }

    /// The size in pixels `(width, height)` that [`Frame::draw_text`] covers
    /// for `text` at `scale`, for centring or sizing label bands.
    pub fn text_size(text: &str, scale: u32) -> (u32, u32) {
        let s = scale.max(1);
        let n = text.chars().count() as u32;
        let width = if n == 0 { 0 } else { (n * ADVANCE - 1) * s };
        (width, GLYPH_H * s)
    }

    /// A half-size copy (each output pixel the mean of a 2x2 block; an odd
    /// last row or column is dropped), used for thumbnails in strips.
    pub fn half_size(&self) -> Frame {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
        let stride = self.width as usize * 3;
        for y in 0..h as usize {
            let top = &self.rgb[2 * y * stride..][..stride];
            let bottom = &self.rgb[(2 * y + 1) * stride..][..stride];
            for x in 0..w as usize {
                for c in 0..3 {
                    let i = 6 * x + c;
                    let sum = u16::from(top[i])
                        + u16::from(top[i + 3])
                        + u16::from(bottom[i])
                        + u16::from(bottom[i + 3]);
                    rgb.push(((sum + 2) / 4) as u8);
                }
            }
        }
        Frame {
            width: w,
            height: h,
            rgb,
        }
    }

    /// Copies `src` into this frame with its top-left corner at `(x, y)`,
    /// clipped to this frame.
    pub fn blit(&mut self, src: &Frame, x: i32, y: i32) {
        for sy in 0..src.height {
            let dy = i64::from(y) + i64::from(sy);
            if dy < 0 || dy >= i64::from(self.height) {
                continue;
            }
            let x0 = i64::from(x).max(0);
            let x1 = (i64::from(x) + i64::from(src.width)).min(i64::from(self.width));
            if x0 >= x1 {
                continue;
            }
            let sx0 = (x0 - i64::from(x)) as usize;
            let n = (x1 - x0) as usize;
            let s = (sy as usize * src.width as usize + sx0) * 3;
            let d = (dy as usize * self.width as usize + x0 as usize) * 3;
            self.rgb[d..d + 3 * n].copy_from_slice(&src.rgb[s..s + 3 * n]);
        }
    }

    /// Writes the frame as an 8-bit RGB PNG, atomically: the file appears at
    /// `path` only once fully written.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        write_png_atomic(path.as_ref(), self)
    }
}

/// Encodes `frame` to a temporary file beside `path`, then renames it.
pub(crate) fn write_png_atomic(path: &Path, frame: &Frame) -> Result<(), RenderError> {
    let file = create(path)?;
    let png_err = |source| RenderError::Png {
        path: path.to_path_buf(),
        source,
    };
    let mut out = BufWriter::new(file);
    {
        let mut encoder = png::Encoder::new(&mut out, frame.width, frame.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Flat-coloured charts and frames shrink to about a third this way.
        encoder.set_compression(png::Compression::Best);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder.write_header().map_err(png_err)?;
        writer.write_image_data(&frame.rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
    }
    out.flush().map_err(|e| io_error(path, e))?;
    let file = out
        .into_inner()
        .map_err(|e| io_error(path, e.into_error()))?;
    file.commit().map_err(|e| io_error(path, e))
}
