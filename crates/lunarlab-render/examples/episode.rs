//! Flies one episode with gymnasium's heuristic controller and records it:
//! `cargo run --release -p lunarlab-render --example episode [SEED] [DIR]`
//! writes `episode-SEED.gif` and `episode-SEED-strip.png` into DIR (default
//! `/tmp/render-check`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use lunarlab_env::{heuristic_action, LunarLander, LunarLanderConfig};
use lunarlab_render::{write_strip, Frame, GifRecorder, Renderer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().map_or(Ok(0), |s| s.parse())?;
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "/tmp/render-check".into()));
    std::fs::create_dir_all(&dir)?;

    let mut env = LunarLander::new(LunarLanderConfig::default())?;
    let mut obs = env.reset(Some(seed));
    let mut renderer = Renderer::new();
    let mut gif = GifRecorder::create(dir.join(format!("episode-{seed}.gif")))?;
    let mut frames: Vec<(u32, Frame)> = Vec::new();
    let (mut render_time, mut encode_time) = (Duration::ZERO, Duration::ZERO);
    let mut total = 0.0;
    loop {
        let scene = env.scene().expect("an episode is running");
        let t = Instant::now();
        let frame = renderer.draw(&scene);
        render_time += t.elapsed();
        let t = Instant::now();
        gif.push(&frame)?;
        encode_time += t.elapsed();
        frames.push((scene.step, frame));
        let step = env.step(heuristic_action(&obs, false))?;
        total += step.reward;
        obs = step.obs;
        if step.done() {
            let scene = env.scene().expect("the episode's last scene");
            let frame = renderer.draw(&scene);
            gif.push(&frame)?;
            frames.push((scene.step, frame));
            break;
        }
    }
    let t = Instant::now();
    let n = gif.finish()?;
    encode_time += t.elapsed();
    let picks: Vec<(u32, Frame)> = (0..6)
        .map(|k| frames[k * (frames.len() - 1) / 5].clone())
        .collect();
    write_strip(dir.join(format!("episode-{seed}-strip.png")), &picks, 3)?;
    println!(
        "seed {seed}: {n} frames, return {total:.1}; render {:.1} ms, GIF encode {:.1} ms",
        render_time.as_secs_f64() * 1e3,
        encode_time.as_secs_f64() * 1e3
    );
    Ok(())
}
