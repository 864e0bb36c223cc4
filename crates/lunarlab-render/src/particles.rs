//! Exhaust particles: a small deterministic stand-in for gymnasium's Box2D
//! particle bodies, kept by the renderer because the environment does not
//! simulate them.
//!
//! Gymnasium creates one circle body (radius 2 px) per engine firing at the
//! nozzle, at rest, and hits it with the exhaust impulse; it then falls under
//! gravity, bounces off the terrain (restitution 0.3, friction 0.1) and is
//! removed once its time to live, which starts at the engine's power and
//! drops by 0.15 per frame, goes negative. The speeds below are that impulse
//! divided by the particle's mass.

use lunarlab_env::{EngineFire, EngineKind};

use crate::{FPS, SCALE};

/// Gravity along world y in m/s^2 (gymnasium's default).
const GRAVITY: f64 = -10.0;
/// Seconds per environment step.
const DT: f64 = 1.0 / FPS as f64;
/// Particle radius in metres (2 px).
pub(crate) const RADIUS: f64 = 2.0 / SCALE as f64;
/// Speed of a main-engine particle at full power, m/s: the impulse
/// `MAIN_ENGINE_POWER * 4 / SCALE` on a disc of density 3.5 and radius 2 px.
const MAIN_SPEED: f64 = 13.0 * (4.0 / 30.0) / (3.5 * std::f64::consts::PI * RADIUS * RADIUS);
/// Speed of a side-engine particle at full power, m/s: the impulse
/// `SIDE_ENGINE_POWER * SIDE_ENGINE_AWAY / SCALE` on a disc of density 0.7.
const SIDE_SPEED: f64 = 0.6 * (12.0 / 30.0) / (0.7 * std::f64::consts::PI * RADIUS * RADIUS);
/// Time to live lost per frame.
const TTL_DECAY: f64 = 0.15;
/// Bounciness against the terrain.
const RESTITUTION: f64 = 0.3;
/// Box2D does not bounce contacts slower than this (m/s).
const BOUNCE_THRESHOLD: f64 = 1.0;
/// Coulomb friction coefficient against the terrain.
const FRICTION: f64 = 0.1;

/// One live exhaust particle, in world units.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Particle {
    /// Centre, metres.
    pub(crate) pos: (f64, f64),
    /// Velocity, m/s.
    vel: (f64, f64),
    /// Remaining time to live; drives the colour.
    pub(crate) ttl: f64,
}

impl Particle {
    /// A particle leaving `fire`'s nozzle along its exhaust direction.
    pub(crate) fn spawn(fire: &EngineFire) -> Self {
        let power = f64::from(fire.power).clamp(0.0, 1.0);
        let (ex, ey) = (f64::from(fire.exhaust.0), f64::from(fire.exhaust.1));
        let len = (ex * ex + ey * ey).sqrt();
        let dir = if len > 1e-9 {
            (ex / len, ey / len)
        } else {
            (0.0, 0.0)
        };
        let speed = match fire.kind {
            EngineKind::Main => MAIN_SPEED,
            EngineKind::Side => SIDE_SPEED,
        } * power;
        Particle {
            pos: (f64::from(fire.position.0), f64::from(fire.position.1)),
            vel: (dir.0 * speed, dir.1 * speed),
            ttl: power,
        }
    }

    /// Advances one environment step (semi-implicit Euler like Box2D), then
    /// resolves contact with the terrain polyline and ages the particle.
    pub(crate) fn step(&mut self, terrain: &[(f64, f64)]) {
        self.vel.1 += GRAVITY * DT;
        self.pos.0 += self.vel.0 * DT;
        self.pos.1 += self.vel.1 * DT;
        self.collide(terrain);
        self.ttl -= TTL_DECAY;
    }

    /// Pushes the particle out of the ground and bounces it.
    fn collide(&mut self, terrain: &[(f64, f64)]) {
        let Some((ground, normal)) = ground_at(terrain, self.pos.0) else {
            return;
        };
        // Height of the centre above the segment, measured along its normal.
        let depth = (self.pos.1 - ground) * normal.1 - RADIUS;
        if depth >= 0.0 {
            return;
        }
        self.pos.0 -= depth * normal.0;
        self.pos.1 -= depth * normal.1;
        let vn = self.vel.0 * normal.0 + self.vel.1 * normal.1;
        if vn >= 0.0 {
            return;
        }
        let e = if -vn > BOUNCE_THRESHOLD {
            RESTITUTION
        } else {
            0.0
        };
        let tangent = (normal.1, -normal.0);
        let vt = self.vel.0 * tangent.0 + self.vel.1 * tangent.1;
        let vt = vt.signum() * (vt.abs() - FRICTION * (1.0 + e) * -vn).max(0.0);
        let vn = -e * vn;
        self.vel = (
            vn * normal.0 + vt * tangent.0,
            vn * normal.1 + vt * tangent.1,
        );
    }
}

/// Terrain height under `x` and the upward unit normal of that segment;
/// beyond either end the end segment is extended. `None` without terrain.
fn ground_at(terrain: &[(f64, f64)], x: f64) -> Option<(f64, (f64, f64))> {
    match terrain {
        [] => None,
        [only] => Some((only.1, (0.0, 1.0))),
        _ => {
            let i = terrain
                .windows(2)
                .position(|w| x < w[1].0)
                .unwrap_or(terrain.len() - 2);
            let (a, b) = (terrain[i], terrain[i + 1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            if dx.abs() < 1e-12 {
                return Some((a.1.max(b.1), (0.0, 1.0)));
            }
            let y = a.1 + (x - a.0) / dx * dy;
            let len = (dx * dx + dy * dy).sqrt();
            let n = (-dy / len * dx.signum(), dx.abs() / len);
            Some((y, n))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn main_fire() -> EngineFire {
        EngineFire {
            kind: EngineKind::Main,
            position: (10.0, 8.0),
            exhaust: (0.0, -1.0),
            power: 1.0,
        }
    }

    #[test]
    fn speeds_match_gymnasium_impulse_over_mass() {
        assert!((MAIN_SPEED - 35.47).abs() < 0.05, "{MAIN_SPEED}");
        assert!((SIDE_SPEED - 24.56).abs() < 0.05, "{SIDE_SPEED}");
    }

    #[test]
    fn particle_moves_along_exhaust_and_ages() {
        let mut p = Particle::spawn(&main_fire());
        p.step(&[(0.0, 1.0), (20.0, 1.0)]);
        assert!((p.pos.0 - 10.0).abs() < 1e-9);
        assert!(p.pos.1 < 8.0 - 0.6, "{:?}", p.pos);
        assert!((p.ttl - 0.85).abs() < 1e-9);
    }

    #[test]
    fn particle_stays_above_the_terrain() {
        let terrain = [(0.0, 3.0), (10.0, 4.0), (20.0, 3.0)];
        let mut p = Particle::spawn(&main_fire());
        for _ in 0..50 {
            p.step(&terrain);
            let (g, _) = ground_at(&terrain, p.pos.0).unwrap();
            assert!(p.pos.1 >= g, "{:?} under ground {g}", p.pos);
        }
        assert!(
            p.vel.1.abs() < 5.0,
            "should have lost its speed: {:?}",
            p.vel
        );
    }

    #[test]
    fn ground_normal_points_up_and_away_from_slope() {
        let (y, n) = ground_at(&[(0.0, 0.0), (1.0, 1.0)], 0.5).unwrap();
        assert!((y - 0.5).abs() < 1e-12);
        assert!(n.1 > 0.0 && n.0 < 0.0, "{n:?}");
    }
}
