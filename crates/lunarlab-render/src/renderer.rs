//! Rasterising a [`Scene`] in gymnasium's look.

use lunarlab_env::Scene;
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::particles::{Particle, RADIUS};
use crate::{
    particle_color, Frame, FLAG, LANDER_FILL, LANDER_OUTLINE, LEG_CONTACT_FILL, MOON, POLE, SCALE,
    SKY, VIEWPORT_H, VIEWPORT_W,
};

/// Steps of particle motion simulated at most when the caller skipped some
/// steps between two updates (every particle is dead after 7 anyway).
const MAX_CATCH_UP: u32 = 8;
/// Height of a flag pole, in pixels.
const POLE_PX: f32 = 50.0;

/// Draws scenes into 600x400 frames and keeps the exhaust particles alive
/// between frames (gymnasium's particles outlive the step that made them, but
/// a [`Scene`] only lists the engines fired in its own step).
///
/// Feed it every scene of an episode in order, one per environment step. It
/// starts a fresh particle set on its own when it sees `scene.step == 0` or a
/// step number lower than the last one, so one renderer can draw several
/// episodes; [`Renderer::reset`] does the same explicitly.
#[derive(Debug, Clone, Default)]
pub struct Renderer {
    particles: Vec<Particle>,
    last_step: Option<u32>,
    contact_highlight: bool,
}

impl Renderer {
    /// A renderer with no particles, drawing exactly gymnasium's colours.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether legs touching the ground are filled with [`LEG_CONTACT_FILL`]
    /// instead of the hull colour. Off by default, as gymnasium never
    /// recolours legs; useful to see contacts when debugging.
    pub fn with_contact_highlight(mut self, on: bool) -> Self {
        self.contact_highlight = on;
        self
    }

    /// Forgets all particles, e.g. when the environment is reset.
    pub fn reset(&mut self) {
        self.particles.clear();
        self.last_step = None;
    }

    /// Number of exhaust particles currently alive, for tests and statistics.
    pub fn particle_count(&self) -> usize {
        self.particles.len()
    }

    /// Advances the particles to `scene`'s step and draws it: the same as
    /// [`Renderer::update`] followed by [`Renderer::render`].
    pub fn draw(&mut self, scene: &Scene) -> Frame {
        self.update(scene);
        self.render(scene)
    }

    /// Advances the particle simulation to `scene` without drawing: moves the
    /// existing particles one step, spawns one per engine firing in
    /// `scene.engine_fires`, and drops the dead ones.
    ///
    /// Calling it again with the same step number changes nothing, so a
    /// scene can be drawn twice. If steps were skipped since the last call the
    /// existing particles are moved through them too (their spawns are lost,
    /// since the skipped scenes are unknown).
    pub fn update(&mut self, scene: &Scene) {
        let new_episode = scene.step == 0 || self.last_step.is_some_and(|last| scene.step < last);
        let elapsed = if new_episode {
            self.particles.clear();
            1
        } else {
            match self.last_step {
                Some(last) if last == scene.step => return,
                Some(last) => scene.step - last,
                None => 1,
            }
        };
        let terrain: Vec<(f64, f64)> = scene
            .terrain
            .iter()
            .map(|&(x, y)| (f64::from(x), f64::from(y)))
            .collect();
        for _ in 1..elapsed.min(MAX_CATCH_UP) {
            self.step_particles(&terrain);
        }
        self.particles
            .extend(scene.engine_fires.iter().map(Particle::spawn));
        self.step_particles(&terrain);
        self.last_step = Some(scene.step);
    }

    /// Moves and ages every particle one step; removes those whose time to
    /// live went negative (gymnasium's `_clean_particles`).
    fn step_particles(&mut self, terrain: &[(f64, f64)]) {
        for p in &mut self.particles {
            p.step(terrain);
        }
        self.particles.retain(|p| p.ttl >= 0.0);
    }

    /// Draws `scene` with the current particles, without advancing them.
    ///
    /// Layers, bottom to top as in gymnasium: white moon, black sky down to
    /// the terrain line, particles, hull, legs, then the flags.
    pub fn render(&self, scene: &Scene) -> Frame {
        let mut pixmap = Pixmap::new(VIEWPORT_W, VIEWPORT_H).expect("viewport size is non-zero");
        pixmap.fill(tiny_skia::Color::from_rgba8(MOON[0], MOON[1], MOON[2], 255));
        draw_sky(&mut pixmap, &scene.terrain);
        for p in &self.particles {
            let (x, y) = to_px((p.pos.0 as f32, p.pos.1 as f32));
            if let Some(circle) = PathBuilder::from_circle(x, y, RADIUS as f32 * SCALE) {
                let paint = paint(particle_color(p.ttl));
                pixmap.fill_path(
                    &circle,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
        draw_body(&mut pixmap, &scene.hull, LANDER_FILL);
        for (leg, &contact) in scene.legs.iter().zip(&scene.leg_contact) {
            let fill = if contact && self.contact_highlight {
                LEG_CONTACT_FILL
            } else {
                LANDER_FILL
            };
            draw_body(&mut pixmap, leg, fill);
        }
        for x in [scene.helipad_x1, scene.helipad_x2] {
            draw_flag(&mut pixmap, x, scene.helipad_y);
        }
        to_frame(&pixmap)
    }
}

/// World metres to pixel coordinates, y flipped.
///
/// Tiny-skia's pixel `i` spans `[i, i + 1)`. Gymnasium's 1 px vertical lines
/// at world `x` cover column `floor(30 x)`, so `x` maps to that column's
/// centre, `30 x + 0.5`. Pygame fills polygons including their boundary
/// pixels before flipping the 400-row surface, which leaves a horizontal edge
/// at world `y` exactly on the pixel boundary `400 - 30 y`; mapping `y` there
/// keeps the flat helipad crisp instead of a half-covered grey row.
fn to_px((x, y): (f32, f32)) -> (f32, f32) {
    (x * SCALE + 0.5, VIEWPORT_H as f32 - y * SCALE)
}

/// An anti-aliased solid paint.
fn paint(color: [u8; 3]) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(color[0], color[1], color[2], 255);
    paint.anti_alias = true;
    paint
}

/// A closed polygon through `points` given in pixels.
fn polygon(points: impl IntoIterator<Item = (f32, f32)>) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    for (i, (x, y)) in points.into_iter().enumerate() {
        if i == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
    }
    pb.close();
    pb.finish()
}

/// Fills everything above the terrain line black. Gymnasium draws one quad
/// per terrain segment; one polygon gives the same shape without
/// anti-aliasing seams between the quads. It is widened past the image edges
/// so the border columns are not half covered.
fn draw_sky(pixmap: &mut Pixmap, terrain: &[(f32, f32)]) {
    let pts: Vec<(f32, f32)> = terrain.iter().copied().map(to_px).collect();
    let (Some(&first), Some(&last)) = (pts.first(), pts.last()) else {
        return;
    };
    let margin = 2.0;
    let left = first.0.min(0.0) - margin;
    let right = last.0.max(VIEWPORT_W as f32) + margin;
    let outline = std::iter::once((left, first.1))
        .chain(pts.iter().copied())
        .chain([(right, last.1), (right, -margin), (left, -margin)]);
    if let Some(path) = polygon(outline) {
        pixmap.fill_path(
            &path,
            &paint(SKY),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// A hull or leg: filled polygon with a 1 px outline, like gymnasium's
/// `polygon` + `aapolygon` in `color1` and `aalines` in `color2`.
fn draw_body(pixmap: &mut Pixmap, vertices: &[(f32, f32)], fill: [u8; 3]) {
    let Some(path) = polygon(vertices.iter().copied().map(to_px)) else {
        return;
    };
    pixmap.fill_path(
        &path,
        &paint(fill),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
    let stroke = Stroke {
        width: 1.0,
        ..Stroke::default()
    };
    pixmap.stroke_path(
        &path,
        &paint(LANDER_OUTLINE),
        &stroke,
        Transform::identity(),
        None,
    );
}

/// A 50 px white pole rising from the helipad at `x`, with a yellow pennant
/// at its top pointing right (gymnasium's flag triangle, in pixels:
/// `(x, top), (x, top - 10), (x + 25, top - 5)`).
fn draw_flag(pixmap: &mut Pixmap, x: f32, helipad_y: f32) {
    let (px, foot) = to_px((x, helipad_y));
    let top = foot - POLE_PX;
    let mut pb = PathBuilder::new();
    pb.move_to(px, foot);
    pb.line_to(px, top);
    if let Some(pole) = pb.finish() {
        let stroke = Stroke {
            width: 1.0,
            ..Stroke::default()
        };
        pixmap.stroke_path(&pole, &paint(POLE), &stroke, Transform::identity(), None);
    }
    if let Some(flag) = polygon([(px, top), (px, top + 10.0), (px + 25.0, top + 5.0)]) {
        pixmap.fill_path(
            &flag,
            &paint(FLAG),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

/// Drops the alpha channel: everything drawn is opaque, so premultiplied
/// RGBA is plain RGB.
fn to_frame(pixmap: &Pixmap) -> Frame {
    let rgb = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|px| [px[0], px[1], px[2]])
        .collect();
    Frame::from_rgb(pixmap.width(), pixmap.height(), rgb).expect("pixmap is width x height")
}
