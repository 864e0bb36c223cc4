//! A snapshot of everything a renderer needs to draw one frame, in Box2D world
//! units (metres; the viewport is `VIEWPORT_W / SCALE` by `VIEWPORT_H / SCALE`).
//!
//! The environment fills it in; it knows nothing of pixels. Keeping this a plain
//! data struct means the physics crate never depends on a rasterizer.

/// Which engine produced an [`EngineFire`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineKind {
    /// The main (downward) engine.
    Main,
    /// One of the two orientation engines.
    Side,
}

/// One engine firing during the last step: where the impulse was applied and
/// which way the exhaust went (gymnasium spawns its exhaust particles here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineFire {
    /// Main or side engine.
    pub kind: EngineKind,
    /// World position of the nozzle (where the impulse acts on the hull).
    pub position: (f32, f32),
    /// Unit-free exhaust direction: the impulse on the lander is opposite to it.
    pub exhaust: (f32, f32),
    /// Throttle in [0, 1] (1 for every discrete firing).
    pub power: f32,
}

/// Everything that is drawn in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The 11 terrain points (chunk_x, smooth_y), left to right.
    pub terrain: Vec<(f32, f32)>,
    /// Left end of the helipad (x of the left flag).
    pub helipad_x1: f32,
    /// Right end of the helipad (x of the right flag).
    pub helipad_x2: f32,
    /// Height of the helipad (y of the flags' feet).
    pub helipad_y: f32,
    /// The hull's six vertices in world coordinates.
    pub hull: [(f32, f32); 6],
    /// Each leg's four box corners in world coordinates (left leg first).
    pub legs: [[(f32, f32); 4]; 2],
    /// Whether each leg currently touches the ground (drawn in a brighter colour).
    pub leg_contact: [bool; 2],
    /// Engines fired during the last step (empty after reset).
    pub engine_fires: Vec<EngineFire>,
    /// Whether the hull touched the ground or left the screen (crash).
    pub crashed: bool,
    /// Steps taken since reset.
    pub step: u32,
}
