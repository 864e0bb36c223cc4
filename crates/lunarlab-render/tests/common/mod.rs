//! Hand-built scenes shaped like the environment's, for tests and examples.

use lunarlab_env::{consts, EngineFire, EngineKind, Scene};

const SCALE: f32 = consts::SCALE as f32;
/// Helipad height (gymnasium's `H / 4`).
pub const HELIPAD_Y: f32 = consts::HELIPAD_Y as f32;

fn rotate((x, y): (f32, f32), angle: f32) -> (f32, f32) {
    let (s, c) = angle.sin_cos();
    (x * c - y * s, x * s + y * c)
}

/// Eleven terrain points like gymnasium's: bumpy, flat around the pad.
pub fn terrain() -> Vec<(f32, f32)> {
    let heights = [
        4.1, 5.2, 2.9, 3.6, HELIPAD_Y, HELIPAD_Y, HELIPAD_Y, 4.4, 2.4, 5.9, 3.1,
    ];
    heights
        .iter()
        .enumerate()
        .map(|(i, &h)| {
            (
                2.0 * i as f32,
                if (4..=6).contains(&i) { 0.99 * h } else { h },
            )
        })
        .collect()
}

/// A scene with the lander's centre at `pos` (metres), tilted by `angle`,
/// legs hanging at their joint limits, firing `fires`.
pub fn scene(pos: (f32, f32), angle: f32, fires: Vec<EngineFire>, step: u32) -> Scene {
    let place = |p: (f32, f32)| {
        let r = rotate((p.0 / SCALE, p.1 / SCALE), angle);
        (pos.0 + r.0, pos.1 + r.1)
    };
    let hull = consts::LANDER_POLY.map(|(x, y)| place((x as f32, y as f32)));
    let legs = [-1.0f32, 1.0].map(|i| {
        let leg_angle = angle - i * 0.4;
        let anchor = rotate((i * 20.0 / SCALE, 18.0 / SCALE), leg_angle);
        let centre = (pos.0 - anchor.0, pos.1 - anchor.1);
        [(-2.0, -8.0), (2.0, -8.0), (2.0, 8.0), (-2.0, 8.0)].map(|(x, y)| {
            let r = rotate((x / SCALE, y / SCALE), leg_angle);
            (centre.0 + r.0, centre.1 + r.1)
        })
    });
    Scene {
        terrain: terrain(),
        helipad_x1: 8.0,
        helipad_x2: 12.0,
        helipad_y: HELIPAD_Y,
        hull,
        legs,
        leg_contact: [false, false],
        engine_fires: fires,
        crashed: false,
        step,
    }
}

/// The main engine firing at full power from a lander at `pos` with `angle`.
pub fn main_fire(pos: (f32, f32), angle: f32) -> EngineFire {
    let down = rotate((0.0, -1.0), angle);
    EngineFire {
        kind: EngineKind::Main,
        position: (pos.0 + down.0 * 4.0 / SCALE, pos.1 + down.1 * 4.0 / SCALE),
        exhaust: down,
        power: 1.0,
    }
}

/// A side engine firing: `direction` -1 pushes exhaust out of the left side.
pub fn side_fire(pos: (f32, f32), angle: f32, direction: f32) -> EngineFire {
    let out = rotate((direction, 0.0), angle);
    let up = rotate((0.0, 14.0 / SCALE), angle);
    EngineFire {
        kind: EngineKind::Side,
        position: (
            pos.0 + up.0 + out.0 * 17.0 / SCALE,
            pos.1 + up.1 + out.1 * 17.0 / SCALE,
        ),
        exhaust: out,
        power: 1.0,
    }
}

/// A descent of `steps` scenes: the lander sinks towards the pad, main
/// engine on most steps, a side engine now and then, landing at the end.
pub fn descent(steps: u32) -> Vec<Scene> {
    (0..steps)
        .map(|k| {
            let t = k as f32 / steps.max(1) as f32;
            let pos = (10.6 - 0.6 * t, 10.5 - (10.5 - HELIPAD_Y - 0.9) * t);
            let angle = 0.15 * (1.0 - t) * (k as f32 * 0.1).sin();
            let mut fires = Vec::new();
            if k > 0 && k % 4 != 3 {
                fires.push(main_fire(pos, angle));
            }
            if k > 0 && k % 9 == 0 {
                fires.push(side_fire(pos, angle, if k % 18 == 0 { 1.0 } else { -1.0 }));
            }
            let mut s = scene(pos, angle, fires, k);
            s.leg_contact = [k + 1 == steps, k + 1 == steps];
            s
        })
        .collect()
}
