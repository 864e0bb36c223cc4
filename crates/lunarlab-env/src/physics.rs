//! The Box2D world of one episode: terrain, hull, legs and the contact
//! listener, built in exactly gymnasium's order so that Box2D's internal
//! ordering (body list, broad-phase proxies, contact order) is the same.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use wrapped2d::b2;
use wrapped2d::dynamics::world::callbacks::{ContactAccess, ContactListener};
use wrapped2d::user_data::NoUserData;

use crate::consts::*;

/// Box2D 2.3's world with no user data attached to bodies.
type World = b2::World<NoUserData>;

/// Contact flags written by Box2D's contact callbacks during `World::step`.
///
/// Atomics (always uncontended, relaxed) rather than `Rc<Cell>` keep the
/// environment `Send`, so vector environments can step copies on threads.
#[derive(Debug, Default)]
pub(crate) struct ContactFlags {
    /// The hull touched the ground: gymnasium's sticky `game_over`.
    pub game_over: AtomicBool,
    /// Each leg's `ground_contact`: set on begin-contact, cleared on end-contact.
    pub leg_contact: [AtomicBool; 2],
}

/// Gymnasium's `ContactDetector`, keyed by body handles.
struct ContactDetector {
    flags: Arc<ContactFlags>,
    hull: b2::BodyHandle,
    legs: [b2::BodyHandle; 2],
}

impl ContactDetector {
    fn bodies(contact: &ContactAccess<NoUserData>) -> (b2::BodyHandle, b2::BodyHandle) {
        (contact.contact.fixture_a().0, contact.contact.fixture_b().0)
    }
}

impl ContactListener<NoUserData> for ContactDetector {
    fn begin_contact(&mut self, contact: ContactAccess<NoUserData>) {
        let (a, b) = Self::bodies(&contact);
        if a == self.hull || b == self.hull {
            self.flags.game_over.store(true, Ordering::Relaxed);
        }
        for (leg, flag) in self.legs.iter().zip(&self.flags.leg_contact) {
            if a == *leg || b == *leg {
                flag.store(true, Ordering::Relaxed);
            }
        }
    }

    fn end_contact(&mut self, contact: ContactAccess<NoUserData>) {
        let (a, b) = Self::bodies(&contact);
        for (leg, flag) in self.legs.iter().zip(&self.flags.leg_contact) {
            if a == *leg || b == *leg {
                flag.store(false, Ordering::Relaxed);
            }
        }
    }
}

/// The terrain of one episode, kept for rendering.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Terrain {
    /// x of the 11 chunk points.
    pub chunk_x: [f64; CHUNKS],
    /// Smoothed heights of the 11 chunk points.
    pub smooth_y: [f64; CHUNKS],
}

impl Terrain {
    /// Gymnasium's terrain from its 12 uniform draws in [0, H/2).
    pub fn from_heights(mut height: [f64; CHUNKS + 1]) -> Self {
        for h in &mut height[CHUNKS / 2 - 2..=CHUNKS / 2 + 2] {
            *h = HELIPAD_Y;
        }
        let mut chunk_x = [0.0; CHUNKS];
        let mut smooth_y = [0.0; CHUNKS];
        for i in 0..CHUNKS {
            chunk_x[i] = W / (CHUNKS as f64 - 1.0) * i as f64;
            // Python's height[i - 1] wraps to height[-1] = height[11] for i = 0.
            let prev = if i == 0 {
                height[CHUNKS]
            } else {
                height[i - 1]
            };
            smooth_y[i] = 0.33 * (prev + height[i] + height[i + 1]);
        }
        Terrain { chunk_x, smooth_y }
    }
}

/// One episode's Box2D world and the handles gymnasium keeps.
pub(crate) struct Physics {
    pub world: World,
    pub hull: b2::BodyHandle,
    pub legs: [b2::BodyHandle; 2],
    pub flags: Arc<ContactFlags>,
}

// SAFETY: a `b2World` owns all of its memory (its block and stack allocators
// are members, not globals) and is only ever touched through `&mut Physics`,
// so moving it to another thread is sound. Box2D 2.3 does keep a few global
// profiling counters (`b2_gjkCalls`, `b2_toiCalls`, ...) that every world
// increments; the simulation never reads them, so worlds stepped on different
// threads can at worst miscount statistics nobody uses.
unsafe impl Send for Physics {}

fn vec2(x: f64, y: f64) -> b2::Vec2 {
    b2::Vec2 {
        x: x as f32,
        y: y as f32,
    }
}

impl Physics {
    /// Builds the world as `LunarLander.reset` does, applying the initial
    /// random force `initial_force` (two draws in [-1000, 1000)).
    #[allow(
        clippy::too_many_lines,
        reason = "gymnasium's reset in its order: the bodies are created in the order that fixes their bits"
    )]
    pub fn build(gravity: f64, terrain: &Terrain, initial_force: (f64, f64)) -> Physics {
        let mut world = World::new(&vec2(0.0, gravity));

        // Moon: a base edge (default fixture: friction 0.2) plus one edge per chunk.
        let moon = world.create_body(&b2::BodyDef::new());
        {
            let mut moon = world.body_mut(moon);
            let base = b2::EdgeShape::new_with(&vec2(0.0, 0.0), &vec2(W, 0.0));
            moon.create_fixture(&base, &mut b2::FixtureDef::new());
            for i in 0..CHUNKS - 1 {
                let edge = b2::EdgeShape::new_with(
                    &vec2(terrain.chunk_x[i], terrain.smooth_y[i]),
                    &vec2(terrain.chunk_x[i + 1], terrain.smooth_y[i + 1]),
                );
                let mut def = b2::FixtureDef {
                    density: 0.0,
                    friction: 0.1,
                    ..b2::FixtureDef::new()
                };
                moon.create_fixture(&edge, &mut def);
            }
        }

        let initial_x = W / 2.0;
        let initial_y = H;
        let hull = world.create_body(&b2::BodyDef {
            body_type: b2::BodyType::Dynamic,
            position: vec2(initial_x, initial_y),
            angle: 0.0,
            ..b2::BodyDef::new()
        });
        {
            let mut body = world.body_mut(hull);
            let points: Vec<b2::Vec2> = LANDER_POLY
                .iter()
                .map(|&(x, y)| vec2(x / SCALE, y / SCALE))
                .collect();
            let shape = b2::PolygonShape::new_with(&points);
            let mut def = b2::FixtureDef {
                density: 5.0,
                friction: 0.1,
                restitution: 0.0,
                filter: b2::Filter {
                    category_bits: 0x0010,
                    mask_bits: 0x001,
                    group_index: 0,
                },
                ..b2::FixtureDef::new()
            };
            body.create_fixture(&shape, &mut def);
            body.apply_force_to_center(&vec2(initial_force.0, initial_force.1), true);
        }

        let mut legs = Vec::with_capacity(2);
        for i in [-1.0f64, 1.0] {
            let leg = world.create_body(&b2::BodyDef {
                body_type: b2::BodyType::Dynamic,
                position: vec2(initial_x - i * LEG_AWAY / SCALE, initial_y),
                angle: (i * 0.05) as f32,
                ..b2::BodyDef::new()
            });
            {
                let mut body = world.body_mut(leg);
                let shape =
                    b2::PolygonShape::new_box((LEG_W / SCALE) as f32, (LEG_H / SCALE) as f32);
                let mut def = b2::FixtureDef {
                    density: 1.0,
                    restitution: 0.0,
                    filter: b2::Filter {
                        category_bits: 0x0020,
                        mask_bits: 0x001,
                        group_index: 0,
                    },
                    ..b2::FixtureDef::new()
                };
                body.create_fixture(&shape, &mut def);
            }
            let (lower, upper) = if i < 0.0 {
                (0.9 - 0.5, 0.9)
            } else {
                (-0.9, -0.9 + 0.5)
            };
            let mut joint = b2::RevoluteJointDef::new(hull, leg);
            joint.local_anchor_a = vec2(0.0, 0.0);
            joint.local_anchor_b = vec2(i * LEG_AWAY / SCALE, LEG_DOWN / SCALE);
            // pybox2d's revoluteJointDef(bodyA=..., bodyB=...) silently sets
            // referenceAngle = bodyB.angle - bodyA.angle; without it the joint
            // limits shift by 0.05 rad and trajectories part within ~17 steps.
            joint.reference_angle = world.body(leg).angle() - world.body(hull).angle();
            joint.enable_motor = true;
            joint.enable_limit = true;
            joint.max_motor_torque = LEG_SPRING_TORQUE as f32;
            joint.motor_speed = (0.3 * i) as f32;
            joint.lower_angle = lower as f32;
            joint.upper_angle = upper as f32;
            world.create_joint(&joint);
            legs.push(leg);
        }
        let legs = [legs[0], legs[1]];

        let flags = Arc::new(ContactFlags::default());
        world.set_contact_listener(Box::new(ContactDetector {
            flags: Arc::clone(&flags),
            hull,
            legs,
        }));
        Physics {
            world,
            hull,
            legs,
            flags,
        }
    }

    /// One Box2D step at gymnasium's 50 FPS with 180 velocity and 60
    /// position iterations.
    pub fn step(&mut self) {
        #[cfg(feature = "profile")]
        let started = std::time::Instant::now();
        self.world.step((1.0 / FPS) as f32, 6 * 30, 2 * 30);
        #[cfg(feature = "profile")]
        profile::record(started.elapsed());
    }

    /// Whether each leg currently touches the ground.
    pub fn leg_contact(&self) -> [bool; 2] {
        [
            self.flags.leg_contact[0].load(Ordering::Relaxed),
            self.flags.leg_contact[1].load(Ordering::Relaxed),
        ]
    }

    /// Whether the hull has touched the ground since reset.
    pub fn game_over(&self) -> bool {
        self.flags.game_over.load(Ordering::Relaxed)
    }
}

/// Time spent inside Box2D's `world.Step` on this thread (feature `profile`).
#[cfg(feature = "profile")]
pub mod profile {
    use std::cell::Cell;
    use std::time::Duration;

    thread_local! {
        static WORLD_STEP_TIME: Cell<Duration> = const { Cell::new(Duration::ZERO) };
    }

    pub(crate) fn record(elapsed: Duration) {
        WORLD_STEP_TIME.with(|t| t.set(t.get() + elapsed));
    }

    /// Total time this thread has spent in `world.Step` so far.
    pub fn world_step_time() -> Duration {
        WORLD_STEP_TIME.with(Cell::get)
    }
}
