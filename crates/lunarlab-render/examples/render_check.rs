//! Renders a hand-made descent so a person can look at the output:
//! `cargo run --release -p lunarlab-render --example render_check [DIR]`
//! writes `frame.png`, `strip.png` and `descent.gif` into DIR (default
//! `/tmp/render-check`) and prints how long the 300-frame GIF took.

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::time::Instant;

use lunarlab_render::{write_strip, Frame, GifRecorder, RenderError, Renderer};

fn main() -> Result<(), RenderError> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/render-check".into()),
    );
    std::fs::create_dir_all(&dir).map_err(|source| RenderError::Io {
        path: dir.clone(),
        source,
    })?;
    let scenes = common::descent(300);

    let t = Instant::now();
    let mut renderer = Renderer::new();
    let frames: Vec<Frame> = scenes.iter().map(|s| renderer.draw(s)).collect();
    let render_time = t.elapsed();

    frames[121].write_png(dir.join("frame.png"))?;
    let picks: Vec<(u32, Frame)> = [0usize, 40, 80, 121, 200, 299]
        .iter()
        .map(|&i| (scenes[i].step, frames[i].clone()))
        .collect();
    write_strip(dir.join("strip.png"), &picks, 3)?;

    let t = Instant::now();
    let mut gif = GifRecorder::create(dir.join("descent.gif"))?;
    for f in &frames {
        gif.push(f)?;
    }
    let n = gif.finish()?;
    let encode_time = t.elapsed();
    let size = std::fs::metadata(dir.join("descent.gif"))
        .map(|m| m.len())
        .unwrap_or(0);
    println!(
        "rendered {} frames in {:.1} ms; encoded {n}-frame GIF ({} KiB) in {:.1} ms",
        frames.len(),
        render_time.as_secs_f64() * 1e3,
        size / 1024,
        encode_time.as_secs_f64() * 1e3
    );
    Ok(())
}
