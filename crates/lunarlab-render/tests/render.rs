//! Pixel-level checks of the renderer and round trips through the writers.

mod common;

use std::fs;
use std::path::Path;

use common::{descent, main_fire, scene, HELIPAD_Y};
use lunarlab_render::{
    strip_size, write_strip, Frame, GifRecorder, RenderError, Renderer, FLAG, LANDER_FILL, MOON,
    POLE, SKY,
};

const POS: (f32, f32) = (10.0, 8.0);

/// Pixel coordinates of world point `(x, y)`.
fn px(x: f32, y: f32) -> (u32, u32) {
    ((x * 30.0) as u32, 399 - (y * 30.0) as u32)
}

fn hovering() -> Frame {
    Renderer::new().draw(&scene(POS, 0.0, vec![main_fire(POS, 0.0)], 0))
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn frame_is_600_by_400_rgb() {
    let f = hovering();
    assert_eq!((f.width(), f.height()), (600, 400));
    assert_eq!(f.rgb().len(), 600 * 400 * 3);
}

#[test]
fn sky_is_black_and_moon_is_white() {
    let f = hovering();
    assert_eq!(f.pixel(30, 10), SKY, "top left is sky");
    assert_eq!(f.pixel(570, 30), SKY, "top right is sky");
    assert_eq!(f.pixel(30, 395), MOON, "bottom left is moon");
    assert_eq!(f.pixel(300, 330), MOON, "under the pad is moon");
    // Just above and below the flat pad surface (y = 0.99 * H / 4).
    let (x, y) = px(10.0, 0.99 * HELIPAD_Y);
    assert_eq!(f.pixel(x, y - 3), SKY);
    assert_eq!(f.pixel(x, y + 3), MOON);
    // Left and right image borders are fully covered, not half-blended.
    assert_eq!(f.pixel(0, 10), SKY);
    assert_eq!(f.pixel(599, 10), SKY);
}

#[test]
fn hull_centre_has_hull_colour() {
    let f = hovering();
    let (x, y) = px(POS.0, POS.1);
    assert_eq!(f.pixel(x, y), LANDER_FILL);
    assert_eq!(f.pixel(x - 10, y - 5), LANDER_FILL);
}

#[test]
fn flags_are_yellow_on_white_poles() {
    let f = hovering();
    for flag_x in [8.0, 12.0] {
        let (x, foot) = px(flag_x, HELIPAD_Y);
        assert_eq!(f.pixel(x, foot - 10), POLE, "pole at x={flag_x}");
        assert_eq!(f.pixel(x, foot - 30), POLE, "pole at x={flag_x}");
        assert_eq!(f.pixel(x - 3, foot - 30), SKY, "beside the pole");
        // Pennant: top of the pole is 50 px above the foot, 10 px tall,
        // 25 px long, pointing right.
        assert_eq!(f.pixel(x + 5, foot - 45), FLAG, "flag at x={flag_x}");
        assert_eq!(f.pixel(x - 5, foot - 45), SKY, "nothing left of the pole");
    }
}

#[test]
fn high_world_y_is_near_the_image_top() {
    let high = Renderer::new().draw(&scene((5.0, 12.5), 0.0, vec![], 0));
    let (x, y) = px(5.0, 12.5);
    assert!(y < 30, "y={y}");
    assert_eq!(high.pixel(x, y), LANDER_FILL);
    let low = Renderer::new().draw(&scene((5.0, 7.0), 0.0, vec![], 0));
    assert_eq!(low.pixel(x, y), SKY);
}

#[test]
fn main_engine_particle_appears_below_the_nozzle_in_red() {
    let mut r = Renderer::new();
    let f = r.draw(&scene(POS, 0.0, vec![main_fire(POS, 0.0)], 0));
    assert_eq!(r.particle_count(), 1);
    let (x, top) = px(POS.0, POS.1);
    // Gymnasium's first-frame colour: ttl 0.85 -> (255, 108, 108).
    let red = [255, 108, 108];
    let found = (top + 12..top + 40).any(|y| (x - 2..=x + 2).any(|x| f.pixel(x, y) == red));
    assert!(found, "no particle pixel below the hull");
}

#[test]
fn particles_fade_and_die_after_six_frames() {
    let mut r = Renderer::new();
    r.update(&scene(POS, 0.0, vec![main_fire(POS, 0.0)], 0));
    for step in 1..=5 {
        r.update(&scene(POS, 0.0, vec![], step));
        assert_eq!(r.particle_count(), 1, "alive at step {step}");
    }
    r.update(&scene(POS, 0.0, vec![], 6));
    assert_eq!(r.particle_count(), 0);
}

#[test]
fn same_step_twice_changes_nothing_and_step_zero_resets() {
    let mut r = Renderer::new();
    let fires = || vec![main_fire(POS, 0.0)];
    r.update(&scene(POS, 0.0, fires(), 0));
    let s1 = scene(POS, 0.0, fires(), 1);
    let a = r.draw(&s1);
    let b = r.draw(&s1);
    assert_eq!(a, b);
    assert_eq!(r.particle_count(), 2);
    r.update(&scene(POS, 0.0, vec![], 0));
    assert_eq!(r.particle_count(), 0);
    r.update(&scene(POS, 0.0, fires(), 3));
    r.reset();
    assert_eq!(r.particle_count(), 0);
}

#[test]
fn contact_highlight_is_opt_in() {
    let mut s = scene(POS, 0.0, vec![], 0);
    s.leg_contact = [true, true];
    let leg = s.legs[0];
    let cx = leg.iter().map(|p| p.0).sum::<f32>() / 4.0;
    let cy = leg.iter().map(|p| p.1).sum::<f32>() / 4.0;
    let (x, y) = px(cx, cy);
    assert_eq!(Renderer::new().draw(&s).pixel(x, y), LANDER_FILL);
    let lit = Renderer::new().with_contact_highlight(true).draw(&s);
    assert_eq!(lit.pixel(x, y), lunarlab_render::LEG_CONTACT_FILL);
}

#[test]
fn rendering_is_deterministic() {
    let scenes = descent(20);
    let run = || {
        let mut r = Renderer::new();
        scenes.iter().map(|s| r.draw(s)).collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

/// A GIF as a viewer shows it.
struct DecodedGif {
    /// Logical screen size.
    size: (u32, u32),
    /// The canvas after each frame was composited onto it.
    frames: Vec<Vec<[u8; 3]>>,
    /// Each frame's delay in hundredths of a second.
    delays: Vec<u16>,
}

/// Decodes a GIF and composites its frames onto the canvas, as a viewer does.
fn decode_gif(path: &Path) -> DecodedGif {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (u32::from(dec.width()), u32::from(dec.height()));
    let palette = dec.global_palette().unwrap().to_vec();
    let mut canvas = vec![[0u8; 3]; (w * h) as usize];
    let (mut frames, mut delays) = (Vec::new(), Vec::new());
    while let Some(f) = dec.read_next_frame().unwrap() {
        for y in 0..u32::from(f.height) {
            for x in 0..u32::from(f.width) {
                let i = f.buffer[(y * u32::from(f.width) + x) as usize];
                if Some(i) == f.transparent {
                    continue;
                }
                let c = &palette[3 * usize::from(i)..][..3];
                let at = (y + u32::from(f.top)) * w + x + u32::from(f.left);
                canvas[at as usize] = [c[0], c[1], c[2]];
            }
        }
        frames.push(canvas.clone());
        delays.push(f.delay);
    }
    DecodedGif {
        size: (w, h),
        frames,
        delays,
    }
}

#[test]
fn gif_round_trips_with_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.gif");
    let scenes = descent(12);
    let mut r = Renderer::new();
    let frames: Vec<Frame> = scenes.iter().map(|s| r.draw(s)).collect();
    let mut rec = GifRecorder::create(&path).unwrap();
    for f in &frames {
        rec.push(f).unwrap();
    }
    assert_eq!(rec.finish().unwrap(), 12);
    assert_eq!(entries(dir.path()), ["episode.gif"], "no temp file left");
    let DecodedGif {
        size,
        frames: decoded,
        delays,
    } = decode_gif(&path);
    assert_eq!(size, (600, 400));
    assert_eq!(decoded.len(), 12);
    assert!(delays.iter().all(|&d| d == 2), "{delays:?}");
    // Flat colours survive the palette exactly, frame after frame.
    for (frame, canvas) in frames.iter().zip(&decoded) {
        for (i, (got, want)) in canvas.iter().zip(frame.rgb().chunks_exact(3)).enumerate() {
            if [SKY, MOON, LANDER_FILL, FLAG].iter().any(|c| c == want) {
                assert_eq!(got, want, "pixel {i}");
            }
            // Blended edge pixels land on a nearby palette entry.
            for k in 0..3 {
                let err = (i32::from(got[k]) - i32::from(want[k])).abs();
                assert!(err <= 40, "pixel {i}: {got:?} for {want:?}");
            }
        }
    }
}

#[test]
fn gif_keep_every_shrinks_and_keeps_the_last_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.gif");
    let mut r = Renderer::new();
    let mut rec = GifRecorder::create(&path).unwrap().keep_every(3);
    let scenes = descent(11);
    let mut last = None;
    for s in &scenes {
        let f = r.draw(s);
        rec.push(&f).unwrap();
        last = Some(f);
    }
    // Frames 0, 3, 6, 9 and the final frame 10.
    assert_eq!(rec.finish().unwrap(), 5);
    let DecodedGif {
        frames: decoded,
        delays,
        ..
    } = decode_gif(&path);
    assert_eq!(decoded.len(), 5);
    assert!(delays.iter().all(|&d| d == 6), "{delays:?}");
    let last = last.unwrap();
    let hull = decoded[4]
        .iter()
        .zip(last.rgb().chunks_exact(3))
        .filter(|(_, want)| *want == LANDER_FILL)
        .all(|(got, want)| got == want);
    assert!(hull, "last GIF frame is the last pushed frame");
}

#[test]
fn gif_bytes_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str| {
        let path = dir.path().join(name);
        let mut r = Renderer::new();
        let mut rec = GifRecorder::create(&path).unwrap();
        for s in descent(20) {
            rec.push(&r.draw(&s)).unwrap();
        }
        rec.finish().unwrap();
        fs::read(path).unwrap()
    };
    assert_eq!(write("a.gif"), write("b.gif"));
}

#[test]
fn gif_into_missing_directory_fails_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("missing").join("x.gif");
    let err = GifRecorder::create(&path).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    // The message names the file; the operating system's reason is its cause.
    let cause = std::error::Error::source(&err).unwrap().to_string();
    assert!(cause.contains("No such file or directory"), "{cause}");
    assert!(!msg.contains(&cause), "the cause is not repeated: {msg}");
    assert!(matches!(err, RenderError::Io { .. }));
    assert!(entries(dir.path()).is_empty());
}

#[test]
fn unfinished_or_empty_gif_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.gif");
    {
        let mut rec = GifRecorder::create(&path).unwrap();
        rec.push(&hovering()).unwrap();
        assert_eq!(entries(dir.path()).len(), 1, "only the temporary file");
    }
    assert!(entries(dir.path()).is_empty(), "dropped recorder cleans up");
    let err = GifRecorder::create(&path).unwrap().finish().unwrap_err();
    assert!(matches!(err, RenderError::NoFrames { .. }), "{err}");
    assert!(entries(dir.path()).is_empty());
}

#[test]
fn gif_rejects_a_frame_of_another_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = GifRecorder::create(dir.path().join("x.gif")).unwrap();
    rec.push(&hovering()).unwrap();
    let err = rec.push(&Frame::filled(10, 10, SKY)).unwrap_err();
    assert!(err.to_string().contains("10x10"), "{err}");
}

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn strip_has_the_expected_dimensions() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("strip.png");
    let mut r = Renderer::new();
    let frames: Vec<(u32, Frame)> = descent(50)
        .iter()
        .map(|s| (s.step, r.draw(s)))
        .step_by(10)
        .collect();
    assert_eq!(frames.len(), 5);
    write_strip(&path, &frames, 3).unwrap();
    let (w, h, rgb) = decode_png(&path);
    // 3 columns of 300 px + 4 gaps of 4 px; 2 rows of (18 + 200) + 3 gaps.
    assert_eq!((w, h), (916, 448));
    assert_eq!((w, h), strip_size(600, 400, 5, 3));
    // The first thumbnail starts at (4, 22) and shows the black sky.
    let at = |x: u32, y: u32| {
        let i = ((y * w + x) * 3) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    assert_eq!(at(10, 30), SKY);
    assert_eq!(entries(dir.path()), ["strip.png"]);
}

#[test]
fn strip_label_is_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.png");
    write_strip(&path, &[(7, hovering())], 4).unwrap();
    let (w, h, rgb) = decode_png(&path);
    assert_eq!((w, h), (308, 226));
    let band = &rgb[(4 * w * 3) as usize..(22 * w * 3) as usize];
    let bright = band.chunks_exact(3).filter(|p| p[0] > 200).count();
    assert!(
        bright > 50,
        "label text is visible ({bright} bright pixels)"
    );
}

#[test]
fn strip_errors_name_the_path_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope").join("strip.png");
    let err = write_strip(&missing, &[(0, hovering())], 2).unwrap_err();
    assert!(
        err.to_string().contains(&missing.display().to_string()),
        "{err}"
    );
    let path = dir.path().join("strip.png");
    assert!(matches!(
        write_strip(&path, &[], 2),
        Err(RenderError::NoFrames { .. })
    ));
    assert!(matches!(
        write_strip(&path, &[(0, hovering())], 0),
        Err(RenderError::BadArgument { .. })
    ));
    assert!(entries(dir.path()).is_empty());
}

#[test]
fn frame_png_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("frame.png");
    let f = hovering();
    f.write_png(&path).unwrap();
    let (w, h, rgb) = decode_png(&path);
    assert_eq!((w, h), (600, 400));
    assert_eq!(rgb, f.rgb());
}

#[test]
fn frame_helpers() {
    assert!(Frame::from_rgb(2, 2, vec![0; 11]).is_none());
    let mut f = Frame::from_rgb(4, 2, vec![0; 24]).unwrap();
    f.fill_rect(2, 0, 2, 2, [200, 100, 40]);
    assert_eq!(f.pixel(3, 1), [200, 100, 40]);
    assert_eq!(f.pixel(1, 1), [0, 0, 0]);
    let half = f.half_size();
    assert_eq!((half.width(), half.height()), (2, 1));
    assert_eq!(half.pixel(1, 0), [200, 100, 40]);
    assert_eq!(Frame::text_size("frame 12", 2), (94, 14));
}
