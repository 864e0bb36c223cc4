//! Renders lunarlab [`Scene`]s the way gymnasium's `LunarLander-v3` draws
//! them, and writes the results as animated GIFs or PNG contact strips.
//!
//! * [`Renderer`] turns a [`Scene`] into a 600x400 RGB [`Frame`]: black sky
//!   above a white moon, a violet lander, yellow flags on white poles, and
//!   exhaust particles that fade from red to grey. Gymnasium's particles are
//!   Box2D bodies; here they are a small deterministic simulation kept inside
//!   the renderer, so the same episode always renders to the same pixels.
//! * [`GifRecorder`] streams frames into a GIF at gymnasium's 50 fps.
//! * [`write_strip`] lays a handful of frames out in a labelled PNG grid.
//! * [`Recording`] draws one episode, scene by scene, into both, and
//!   [`record`] plays one (a scripted policy, an agent, replayed actions)
//!   into it.
//!
//! Every file is written to a temporary name next to its destination and
//! renamed into place only once complete, so a crash never leaves a
//! half-written image at the destination path.
//!
//! [`Scene`]: lunarlab_env::Scene

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod atomic;
mod error;
mod font;
mod frame;
mod palette;
mod particles;
mod recorder;
mod recording;
mod renderer;
mod strip;

pub use error::RenderError;
pub use frame::Frame;
pub use recorder::GifRecorder;
pub use recording::{record, Recorded, Recording, Rendered, Targets};
pub use renderer::Renderer;
pub use strip::{strip_size, write_strip};

/// Width of a rendered frame in pixels (gymnasium's `VIEWPORT_W`).
pub const VIEWPORT_W: u32 = 600;
/// Height of a rendered frame in pixels (gymnasium's `VIEWPORT_H`).
pub const VIEWPORT_H: u32 = 400;
/// Pixels per world metre (gymnasium's `SCALE`).
pub const SCALE: f32 = 30.0;
/// Simulation steps per second (gymnasium's `FPS`); one frame per step.
pub const FPS: u32 = 50;

/// Colour of the sky above the terrain (gymnasium fills its sky polygons black).
pub const SKY: [u8; 3] = [0, 0, 0];
/// Colour of the moon below the terrain (gymnasium's white background).
pub const MOON: [u8; 3] = [255, 255, 255];
/// Fill colour of the hull and legs (gymnasium's `color1` for the lander).
pub const LANDER_FILL: [u8; 3] = [128, 102, 230];
/// Outline colour of the hull and legs (gymnasium's `color2` for the lander).
pub const LANDER_OUTLINE: [u8; 3] = [77, 77, 128];
/// Fill colour of a leg touching the ground, used only when
/// [`Renderer::with_contact_highlight`] is on (gymnasium never recolours legs).
pub const LEG_CONTACT_FILL: [u8; 3] = [179, 158, 255];
/// Colour of the two flag poles.
pub const POLE: [u8; 3] = [255, 255, 255];
/// Colour of the two flags.
pub const FLAG: [u8; 3] = [204, 204, 0];

/// Colour of an exhaust particle with `ttl` time to live left, exactly as
/// gymnasium computes it: `(max(0.2, 0.15 + ttl), max(0.2, 0.5 ttl), max(0.2,
/// 0.5 ttl))` scaled to 255 and truncated, so particles fade from red to grey.
pub fn particle_color(ttl: f64) -> [u8; 3] {
    let channel = |v: f64| (v.max(0.2) * 255.0).clamp(0.0, 255.0) as u8;
    let gb = channel(0.5 * ttl);
    [channel(0.15 + ttl), gb, gb]
}
