//! Gymnasium's LunarLander constants, named as in its source.

/// Simulation frames per second (Box2D time step is 1/FPS).
pub const FPS: f64 = 50.0;
/// Pixels per metre: world units are pixels / SCALE.
pub const SCALE: f64 = 30.0;
/// Main engine impulse per unit of nozzle offset.
pub const MAIN_ENGINE_POWER: f64 = 13.0;
/// Side engine impulse per unit of nozzle offset.
pub const SIDE_ENGINE_POWER: f64 = 0.6;
/// Half-range of the initial random force on the hull.
pub const INITIAL_RANDOM: f64 = 1000.0;
/// Hull outline in pixels (Box2D reorders it into a convex hull).
pub const LANDER_POLY: [(f64, f64); 6] = [
    (-14.0, 17.0),
    (-17.0, 0.0),
    (-17.0, -10.0),
    (17.0, -10.0),
    (17.0, 0.0),
    (14.0, 17.0),
];
/// Horizontal distance of each leg from the hull centre, in pixels.
pub const LEG_AWAY: f64 = 20.0;
/// How far below the hull centre the legs hang, in pixels.
pub const LEG_DOWN: f64 = 18.0;
/// Leg box half-width in pixels.
pub const LEG_W: f64 = 2.0;
/// Leg box half-height in pixels.
pub const LEG_H: f64 = 8.0;
/// Maximum torque of the leg joints' motors (their springiness).
pub const LEG_SPRING_TORQUE: f64 = 40.0;
/// Side engine nozzles' distance from the centre line, in pixels.
pub const SIDE_ENGINE_AWAY: f64 = 12.0;
/// Side engine nozzles' height, in pixels (gymnasium uses 17 for x, 14 for y).
pub const SIDE_ENGINE_HEIGHT: f64 = 14.0;
/// Main engine nozzle depth below the centre, in pixels.
pub const MAIN_ENGINE_Y_LOCATION: f64 = 4.0;
/// Rendered frame width in pixels.
pub const VIEWPORT_W: f64 = 600.0;
/// Rendered frame height in pixels.
pub const VIEWPORT_H: f64 = 400.0;
/// World width in metres.
pub const W: f64 = VIEWPORT_W / SCALE;
/// World height in metres.
pub const H: f64 = VIEWPORT_H / SCALE;
/// Number of terrain points.
pub const CHUNKS: usize = 11;
/// Helipad height used by the observation (the ground there is 0.99 of it).
pub const HELIPAD_Y: f64 = H / 4.0;
