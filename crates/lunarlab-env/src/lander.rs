//! [`LunarLander`]: gymnasium's `LunarLander-v3` with its `TimeLimit`, step for step.
//!
//! Every arithmetic step that gymnasium performs in Python floats (f64) on
//! Box2D's f32 state is done here in f64 in the same order, and rounded to f32
//! exactly where pybox2d rounds (when a value is handed to Box2D). That is
//! what makes observations bit-identical to gymnasium's in free flight.

use lunarlab_rng::{Generator, Pcg64State};
use wrapped2d::b2;

use crate::consts::*;
use crate::physics::{Physics, Terrain};
use crate::scene::{EngineFire, EngineKind, Scene};
use crate::{EnvError, LunarLanderConfig};

/// One observation: x, y, vx, vy, angle, angular velocity, left leg, right leg.
pub type Observation = [f32; 8];

/// An action: one of the four discrete ones, or the two continuous throttles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// 0 = noop, 1 = fire left engine, 2 = fire main engine, 3 = fire right engine.
    Discrete(u8),
    /// `[main, lateral]`, each clipped to [-1, 1]: main fires above 0 (throttle
    /// 50% to 100%), lateral fires beyond ±0.5 (left below, right above).
    /// Float64, as gymnasium computes with `action.astype(np.float64)`: a
    /// float32 action widens exactly, a float64 one is used as given.
    Continuous([f64; 2]),
}

impl Action {
    /// The noop action of the given kind (what `reset` steps with).
    pub fn noop(continuous: bool) -> Action {
        if continuous {
            Action::Continuous([0.0, 0.0])
        } else {
            Action::Discrete(0)
        }
    }
}

/// How an episode ended, when it did not simply run out of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The hull touched the ground (reward -100).
    Crashed,
    /// |x| reached 1: the lander left the screen sideways (reward -100).
    OutOfBounds,
    /// Box2D put the lander to sleep: it came to rest (reward +100).
    Rested,
}

/// What one [`LunarLander::step`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The new observation, as gymnasium's float32 array.
    pub obs: Observation,
    /// The reward, in gymnasium's float64.
    pub reward: f64,
    /// The episode ended in a terminal state (crash, out of bounds, rest).
    pub terminated: bool,
    /// The time limit was reached (can be true together with `terminated`).
    pub truncated: bool,
    /// Why it terminated, if it did.
    pub termination: Option<Termination>,
    /// Main engine throttle used this step (0, or 0.5..=1).
    pub main_power: f64,
    /// Side engine throttle used this step (0, or 0.5..=1).
    pub side_power: f64,
}

impl Step {
    /// True when the episode is over for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }

    /// True when an engine fired this step: the paper's unit of fuel.
    pub fn fired_engine(&self) -> bool {
        self.main_power > 0.0 || self.side_power > 0.0
    }
}

/// The episode in progress: its world, random stream and bookkeeping.
struct Episode {
    physics: Physics,
    terrain: Terrain,
    prev_shaping: Option<f64>,
    wind_idx: i64,
    torque_idx: i64,
    elapsed_steps: u32,
    over: bool,
    fires: [Option<EngineFire>; 2],
}

/// Gymnasium's `LunarLander-v3` wrapped in `TimeLimit(max_episode_steps)`.
///
/// ```no_run
/// use lunarlab_env::{Action, LunarLander, LunarLanderConfig};
/// let mut env = LunarLander::new(LunarLanderConfig::default())?;
/// let mut obs = env.reset(Some(0));
/// loop {
///     let step = env.step(Action::Discrete(0))?;
///     obs = step.obs;
///     if step.done() { break; }
/// }
/// # let _ = obs;
/// # Ok::<(), lunarlab_env::EnvError>(())
/// ```
pub struct LunarLander {
    config: LunarLanderConfig,
    rng: Option<Generator>,
    episode: Option<Episode>,
}

impl LunarLander {
    /// Creates an environment; fails if the config is outside gymnasium's
    /// recommended ranges (see [`LunarLanderConfig::validate`]).
    pub fn new(config: LunarLanderConfig) -> Result<LunarLander, EnvError> {
        config.validate()?;
        Ok(LunarLander::unchecked(config))
    }

    /// Creates an environment refusing only what gymnasium refuses (and
    /// non-finite values): wind and turbulence outside the recommended
    /// ranges are accepted, as `gymnasium.make` accepts them with a warning
    /// (see [`LunarLanderConfig::warnings`]).
    pub fn new_as_gymnasium(config: LunarLanderConfig) -> Result<LunarLander, EnvError> {
        config.validate_as_gymnasium()?;
        Ok(LunarLander::unchecked(config))
    }

    fn unchecked(config: LunarLanderConfig) -> LunarLander {
        LunarLander {
            config,
            rng: None,
            episode: None,
        }
    }

    /// The configuration this environment was built with.
    pub fn config(&self) -> &LunarLanderConfig {
        &self.config
    }

    /// Starts a new episode in a fresh Box2D world and returns its first
    /// observation, as `env.reset(seed=seed)` does in gymnasium.
    ///
    /// `Some(seed)` reseeds the random stream exactly as gymnasium does
    /// (numpy `SeedSequence(seed)` → `PCG64`), so the episode is the same as
    /// gymnasium's for that seed. `None` continues the current stream, or
    /// starts one from fresh OS entropy if the environment was never seeded —
    /// again gymnasium's behaviour.
    pub fn reset(&mut self, seed: Option<u64>) -> Observation {
        if let Some(seed) = seed {
            self.rng = Some(Generator::from_seed(seed));
        }
        let rng = self.rng.get_or_insert_with(Generator::from_entropy);

        let mut heights = [0.0; CHUNKS + 1];
        for h in &mut heights {
            *h = rng.uniform(0.0, H / 2.0);
        }
        let terrain = Terrain::from_heights(heights);
        let force_x = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let force_y = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let (wind_idx, torque_idx) = if self.config.enable_wind {
            let wind = rng.integers(-9999, 9999);
            (wind, rng.integers(-9999, 9999))
        } else {
            (0, 0)
        };
        let physics = Physics::build(self.config.gravity, &terrain, (force_x, force_y));
        self.episode = Some(Episode {
            physics,
            terrain,
            prev_shaping: None,
            wind_idx,
            torque_idx,
            elapsed_steps: 0,
            over: false,
            fires: [None, None],
        });
        // Gymnasium's reset ends with step(noop): it sets the shaping baseline,
        // draws two dispersion values, and its reward is thrown away. It is
        // not counted by the TimeLimit.
        let noop = Action::noop(self.config.continuous);
        self.advance(noop).obs
    }

    /// Applies one action and advances the world by 1/50 s.
    ///
    /// Errors (and leaves the state untouched) for an action of the wrong
    /// kind, outside 0..=3, or with a NaN or infinite component; before the
    /// first `reset`; and after the episode has ended.
    pub fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        self.check_action(action)?;
        let episode = self.episode.as_mut().ok_or(EnvError::StepBeforeReset)?;
        if episode.over {
            return Err(EnvError::EpisodeOver);
        }
        let mut step = self.advance(action);
        let episode = self.episode.as_mut().expect("advance keeps the episode");
        episode.elapsed_steps += 1;
        step.truncated = episode.elapsed_steps >= self.config.max_episode_steps;
        episode.over = step.terminated || step.truncated;
        Ok(step)
    }

    /// Whether `reset` has been called at least once.
    pub fn has_episode(&self) -> bool {
        self.episode.is_some()
    }

    /// Whether the current episode has ended (terminated or truncated), so
    /// that only `reset` may follow.
    pub fn episode_over(&self) -> bool {
        self.episode.as_ref().is_some_and(|e| e.over)
    }

    /// The random stream's state (numpy's `PCG64.state`), or `None` before
    /// the first `reset`: what gymnasium's `env.np_random` holds.
    pub fn rng_state(&self) -> Option<Pcg64State> {
        self.rng.as_ref().map(Generator::state)
    }

    /// Replaces the random stream's state, as assigning gymnasium's
    /// `env.np_random` does; the next `reset(None)` draws from it.
    pub fn set_rng_state(&mut self, state: Pcg64State) {
        self.rng = Some(Generator::from_state(state));
    }

    /// Steps taken in the current episode (the TimeLimit's counter).
    pub fn elapsed_steps(&self) -> u32 {
        self.episode.as_ref().map_or(0, |e| e.elapsed_steps)
    }

    /// Everything needed to draw the current frame, or `None` before reset.
    pub fn scene(&self) -> Option<Scene> {
        let episode = self.episode.as_ref()?;
        let world = &episode.physics.world;
        let hull_body = world.body(episode.physics.hull);
        let hull = LANDER_POLY.map(|(x, y)| {
            let p = hull_body.world_point(&b2::Vec2 {
                x: (x / SCALE) as f32,
                y: (y / SCALE) as f32,
            });
            (p.x, p.y)
        });
        let (hw, hh) = ((LEG_W / SCALE) as f32, (LEG_H / SCALE) as f32);
        let legs = episode.physics.legs.map(|leg| {
            let body = world.body(leg);
            [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)].map(|(x, y)| {
                let p = body.world_point(&b2::Vec2 { x, y });
                (p.x, p.y)
            })
        });
        let terrain = &episode.terrain;
        Some(Scene {
            terrain: (0..CHUNKS)
                .map(|i| (terrain.chunk_x[i] as f32, terrain.smooth_y[i] as f32))
                .collect(),
            helipad_x1: terrain.chunk_x[CHUNKS / 2 - 1] as f32,
            helipad_x2: terrain.chunk_x[CHUNKS / 2 + 1] as f32,
            helipad_y: HELIPAD_Y as f32,
            hull,
            legs,
            leg_contact: episode.physics.leg_contact(),
            engine_fires: episode.fires.iter().flatten().copied().collect(),
            crashed: episode.physics.game_over(),
            step: episode.elapsed_steps,
        })
    }

    pub(crate) fn check_action(&self, action: Action) -> Result<(), EnvError> {
        match (action, self.config.continuous) {
            (Action::Discrete(a), false) if a <= 3 => Ok(()),
            (Action::Discrete(a), false) => Err(EnvError::DiscreteActionOutOfRange(a.into())),
            (Action::Continuous([a, b]), true) if a.is_finite() && b.is_finite() => Ok(()),
            (Action::Continuous([a, b]), true) => Err(EnvError::NonFiniteAction(a, b)),
            (Action::Discrete(_), true) => Err(EnvError::WrongActionKind {
                expected: "continuous",
                got: "discrete",
            }),
            (Action::Continuous(_), false) => Err(EnvError::WrongActionKind {
                expected: "discrete",
                got: "continuous",
            }),
        }
    }

    /// Gymnasium's `LunarLander.step`, without the TimeLimit. The action has
    /// been checked and an episode exists.
    #[allow(
        clippy::too_many_lines,
        reason = "gymnasium's step in its order, checked line by line against it"
    )]
    fn advance(&mut self, action: Action) -> Step {
        let config = self.config;
        let rng = self.rng.as_mut().expect("reset seeds the stream");
        let episode = self.episode.as_mut().expect("reset builds the episode");
        let physics = &mut episode.physics;

        let legs = physics.leg_contact();
        if config.enable_wind && !(legs[0] || legs[1]) {
            let wind = wind_curve(episode.wind_idx) * config.wind_power;
            episode.wind_idx += 1;
            let torque = wind_curve(episode.torque_idx) * config.turbulence_power;
            episode.torque_idx += 1;
            let mut hull = physics.world.body_mut(physics.hull);
            hull.apply_force_to_center(&vec2(wind, 0.0), true);
            hull.apply_torque(torque as f32, true);
        }

        let (main_throttle, side_throttle) = throttles(action);

        let mut hull = physics.world.body_mut(physics.hull);
        let angle = f64::from(hull.angle());
        let (px, py) = (f64::from(hull.position().x), f64::from(hull.position().y));
        let tip = (angle.sin(), angle.cos());
        let side = (-tip.1, tip.0);
        // Drawn every step, whether or not an engine fires.
        let dispersion = [
            rng.uniform(-1.0, 1.0) / SCALE,
            rng.uniform(-1.0, 1.0) / SCALE,
        ];

        episode.fires = [None, None];
        let mut main_power = 0.0;
        if let Some(power) = main_throttle {
            main_power = power;
            let reach = MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * dispersion[0];
            let ox = tip.0 * reach + side.0 * dispersion[1];
            let oy = -tip.1 * reach - side.1 * dispersion[1];
            let at = (px + ox, py + oy);
            let impulse = (
                -ox * MAIN_ENGINE_POWER * power,
                -oy * MAIN_ENGINE_POWER * power,
            );
            hull.apply_linear_impulse(&vec2(impulse.0, impulse.1), &vec2(at.0, at.1), true);
            episode.fires[0] = Some(engine_fire(EngineKind::Main, at, (ox, oy), power));
        }

        let mut side_power = 0.0;
        if let Some((direction, power)) = side_throttle {
            side_power = power;
            let lateral = 3.0 * dispersion[1] + direction * SIDE_ENGINE_AWAY / SCALE;
            let ox = tip.0 * dispersion[0] + side.0 * lateral;
            let oy = -tip.1 * dispersion[0] - side.1 * lateral;
            // Gymnasium offsets x by 17 and y by SIDE_ENGINE_HEIGHT = 14: a
            // documented quirk that makes the side-engine torque depend on the
            // lander's orientation. Kept as is.
            let at = (
                px + ox - tip.0 * 17.0 / SCALE,
                py + oy + tip.1 * SIDE_ENGINE_HEIGHT / SCALE,
            );
            let impulse = (
                -ox * SIDE_ENGINE_POWER * power,
                -oy * SIDE_ENGINE_POWER * power,
            );
            hull.apply_linear_impulse(&vec2(impulse.0, impulse.1), &vec2(at.0, at.1), true);
            episode.fires[1] = Some(engine_fire(EngineKind::Side, at, (ox, oy), power));
        }
        drop(hull);

        physics.step();

        let hull = physics.world.body(physics.hull);
        let pos = hull.position();
        let vel = hull.linear_velocity();
        let legs = physics.leg_contact();
        let state: [f64; 8] = [
            (f64::from(pos.x) - W / 2.0) / (W / 2.0),
            (f64::from(pos.y) - (HELIPAD_Y + LEG_DOWN / SCALE)) / (H / 2.0),
            f64::from(vel.x) * (W / 2.0) / FPS,
            f64::from(vel.y) * (H / 2.0) / FPS,
            f64::from(hull.angle()),
            20.0 * f64::from(hull.angular_velocity()) / FPS,
            if legs[0] { 1.0 } else { 0.0 },
            if legs[1] { 1.0 } else { 0.0 },
        ];
        let awake = hull.is_awake();
        drop(hull);

        let shaping = -100.0 * (state[0] * state[0] + state[1] * state[1]).sqrt()
            - 100.0 * (state[2] * state[2] + state[3] * state[3]).sqrt()
            - 100.0 * state[4].abs()
            + 10.0 * state[6]
            + 10.0 * state[7];
        let mut reward = match episode.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        episode.prev_shaping = Some(shaping);
        reward -= main_power * 0.30;
        reward -= side_power * 0.03;

        let mut termination = None;
        if physics.game_over() {
            termination = Some(Termination::Crashed);
            reward = -100.0;
        } else if state[0].abs() >= 1.0 {
            termination = Some(Termination::OutOfBounds);
            reward = -100.0;
        }
        if !awake {
            termination = Some(Termination::Rested);
            reward = 100.0;
        }

        Step {
            obs: state.map(|v| v as f32),
            reward,
            terminated: termination.is_some(),
            truncated: false,
            termination,
            main_power,
            side_power,
        }
    }
}

/// Gymnasium's wind profile `tanh(sin(0.02 k) + sin(0.01 π k))`.
fn wind_curve(k: i64) -> f64 {
    let k = k as f64;
    ((0.02 * k).sin() + (std::f64::consts::PI * 0.01 * k).sin()).tanh()
}

/// Main throttle (if the main engine fires) and side direction and throttle
/// (if a side engine fires), computed as gymnasium does in float64.
fn throttles(action: Action) -> (Option<f64>, Option<(f64, f64)>) {
    match action {
        Action::Discrete(a) => {
            let main = (a == 2).then_some(1.0);
            let side = (a == 1 || a == 3).then_some((f64::from(a) - 2.0, 1.0));
            (main, side)
        }
        Action::Continuous([m, s]) => {
            let m = m.clamp(-1.0, 1.0);
            let s = s.clamp(-1.0, 1.0);
            let main = (m > 0.0).then(|| (m.clamp(0.0, 1.0) + 1.0) * 0.5);
            let side = (s.abs() > 0.5).then(|| (s.signum(), s.abs().clamp(0.5, 1.0)));
            (main, side)
        }
    }
}

fn engine_fire(kind: EngineKind, at: (f64, f64), offset: (f64, f64), power: f64) -> EngineFire {
    let norm = (offset.0 * offset.0 + offset.1 * offset.1)
        .sqrt()
        .max(1e-12);
    EngineFire {
        kind,
        position: (at.0 as f32, at.1 as f32),
        exhaust: ((offset.0 / norm) as f32, (offset.1 / norm) as f32),
        power: power as f32,
    }
}

fn vec2(x: f64, y: f64) -> b2::Vec2 {
    b2::Vec2 {
        x: x as f32,
        y: y as f32,
    }
}

/// One Box2D body's kinematic state, as Box2D's float32s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Centre of the body (`body.position`).
    pub position: (f32, f32),
    /// Rotation in radians (`body.angle`).
    pub angle: f32,
    /// `body.linearVelocity`.
    pub linear_velocity: (f32, f32),
    /// `body.angularVelocity`.
    pub angular_velocity: f32,
}

/// The state gymnasium's `LunarLander` keeps in public attributes, with the
/// same values (see [`LunarLander::public_state`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PublicState {
    /// `wind_idx` and `torque_idx`: `None` when wind is disabled (gymnasium
    /// never sets them then).
    pub wind_idx: Option<i64>,
    /// See `wind_idx`.
    pub torque_idx: Option<i64>,
    /// `game_over`: the hull touched the ground (sticky until reset).
    pub game_over: bool,
    /// `prev_shaping`: the shaping of the last step (`reset` steps once, so
    /// it is set from the first observation on).
    pub prev_shaping: Option<f64>,
    /// `helipad_x1`: `chunk_x[CHUNKS / 2 - 1]`.
    pub helipad_x1: f64,
    /// `helipad_x2`: `chunk_x[CHUNKS / 2 + 1]`.
    pub helipad_x2: f64,
    /// `helipad_y`: `H / 4` (the ground under the pad is at 0.99 of it).
    pub helipad_y: f64,
    /// Gymnasium's local `chunk_x`: x of the 11 terrain points.
    pub terrain_x: [f64; CHUNKS],
    /// Gymnasium's local `smooth_y`: heights of the 11 terrain points (the
    /// ends of the moon's edge fixtures and of `sky_polys`).
    pub terrain_y: [f64; CHUNKS],
    /// `lander`: the hull.
    pub lander: BodyState,
    /// `legs[0]` (left) and `legs[1]` (right).
    pub legs: [BodyState; 2],
    /// `legs[i].ground_contact`.
    pub ground_contact: [bool; 2],
}

impl LunarLander {
    /// Gymnasium's public per-episode state, or `None` before the first
    /// `reset`. Floats are the values gymnasium's attributes hold: Box2D's
    /// float32s for bodies, float64 for the rest.
    pub fn public_state(&self) -> Option<PublicState> {
        let episode = self.episode.as_ref()?;
        let physics = &episode.physics;
        let body = |handle| {
            let body = physics.world.body(handle);
            let (p, v) = (body.position(), body.linear_velocity());
            BodyState {
                position: (p.x, p.y),
                angle: body.angle(),
                linear_velocity: (v.x, v.y),
                angular_velocity: body.angular_velocity(),
            }
        };
        let wind = self.config.enable_wind;
        let terrain = &episode.terrain;
        Some(PublicState {
            wind_idx: wind.then_some(episode.wind_idx),
            torque_idx: wind.then_some(episode.torque_idx),
            game_over: physics.game_over(),
            prev_shaping: episode.prev_shaping,
            helipad_x1: terrain.chunk_x[CHUNKS / 2 - 1],
            helipad_x2: terrain.chunk_x[CHUNKS / 2 + 1],
            helipad_y: HELIPAD_Y,
            terrain_x: terrain.chunk_x,
            terrain_y: terrain.smooth_y,
            lander: body(physics.hull),
            legs: physics.legs.map(body),
            ground_contact: physics.leg_contact(),
        })
    }
}
