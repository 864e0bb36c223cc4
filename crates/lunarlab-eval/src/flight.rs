//! How an agent flies, beyond its score: the measures behind the paper's
//! qualitative claims about its GIFs (hovering on the main engine, rotating
//! a lot, leaving the pad), one [`Flight`] per held-out episode.
//!
//! Every measure is read off the observation gymnasium returns,
//! `[x, y, vx, vy, angle, angular velocity, leg 1, leg 2]`, in its units.

use lunarlab_env::{EnvError, Observation, Policy, Step};
use serde::{Deserialize, Serialize};

use crate::EvalConfig;

/// Half the landing pad's width in the observation's `x`: the pad spans
/// gymnasium's `chunk_x[4]..chunk_x[6]` = 8..12 of the world's width of 20,
/// centred at 10 and scaled by half the width.
pub const PAD_HALF_WIDTH: f64 = 0.2;

/// Speed below which, in each of `vx` and `vy`, a lander counts as nearly
/// still (observation units: about a tenth of a typical descent's speed
/// near the ground).
pub const STILL_SPEED: f64 = 0.05;

/// One episode's flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    /// Steps taken.
    pub steps: u32,
    /// Steps with neither leg on the ground.
    pub airborne_steps: u32,
    /// Airborne steps, nearly still (`|vx|` and `|vy|` under
    /// [`STILL_SPEED`]), that fire the main engine: hovering on it.
    pub hovering_steps: u32,
    /// Sum over airborne steps of `|angle|` (radians).
    pub abs_angle_sum: f64,
    /// Sum over airborne steps of `|angular velocity|` (observation units).
    pub abs_angular_velocity_sum: f64,
    /// Both legs were once on the ground with the lander over the pad.
    pub touched_down_on_pad: bool,
    /// The episode ended with the lander beside the pad.
    pub ended_off_pad: bool,
}

impl Flight {
    /// Share of the episode's steps spent hovering on the main engine.
    pub fn hovering_share(&self) -> f64 {
        ratio(self.hovering_steps.into(), self.steps.into())
    }

    /// Mean `|angle|` over the airborne steps (0 without any).
    pub fn mean_abs_angle(&self) -> f64 {
        ratio(self.abs_angle_sum, self.airborne_steps.into())
    }

    /// Mean `|angular velocity|` over the airborne steps (0 without any).
    pub fn mean_abs_angular_velocity(&self) -> f64 {
        ratio(self.abs_angular_velocity_sum, self.airborne_steps.into())
    }

    /// Touched down on the pad, then ended beside it.
    pub fn left_pad(&self) -> bool {
        self.touched_down_on_pad && self.ended_off_pad
    }
}

fn ratio(sum: f64, count: f64) -> f64 {
    if count > 0.0 {
        sum / count
    } else {
        0.0
    }
}

/// Adds up a [`Flight`] step by step.
#[derive(Debug, Clone, Default)]
struct FlightTracker {
    flight: Option<Flight>,
}

impl FlightTracker {
    fn record(&mut self, step: &Step) {
        let f = self.flight.get_or_insert(Flight {
            steps: 0,
            airborne_steps: 0,
            hovering_steps: 0,
            abs_angle_sum: 0.0,
            abs_angular_velocity_sum: 0.0,
            touched_down_on_pad: false,
            ended_off_pad: false,
        });
        let o: Observation = step.obs;
        let value = |i: usize| f64::from(o[i]);
        let on_ground = (value(6) > 0.5, value(7) > 0.5);
        let over_pad = value(0).abs() <= PAD_HALF_WIDTH;
        f.steps += 1;
        if !on_ground.0 && !on_ground.1 {
            f.airborne_steps += 1;
            f.abs_angle_sum += value(4).abs();
            f.abs_angular_velocity_sum += value(5).abs();
            let still = value(2).abs() < STILL_SPEED && value(3).abs() < STILL_SPEED;
            f.hovering_steps += u32::from(still && step.main_power > 0.0);
        }
        f.touched_down_on_pad |= on_ground.0 && on_ground.1 && over_pad;
        f.ended_off_pad = !over_pad;
    }
}

/// Flies `config.episodes` held-out episodes with `policy` (the same
/// episodes [`crate::evaluate`] plays) and measures each one.
pub fn fly(policy: &mut dyn Policy, config: &EvalConfig) -> Result<Vec<Flight>, EnvError> {
    config.env.validate()?;
    (0..config.episodes as u64)
        .map(|i| {
            let mut tracker = FlightTracker::default();
            crate::fly_episode(config.env, config.seed_base + i, policy, |step| {
                tracker.record(step)
            })?;
            Ok(tracker.flight.expect("an episode has at least one step"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use lunarlab_env::{Action, BaselinePolicy, LunarLander, LunarLanderConfig, Policy};

    use super::{fly, Flight, PAD_HALF_WIDTH};
    use crate::EvalConfig;

    #[test]
    fn the_pad_half_width_is_the_envs_pad() {
        let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
        env.reset(Some(0));
        let state = env.public_state().unwrap();
        let half_world = 20.0 / 2.0;
        let to_obs = |x: f64| (x - half_world) / half_world;
        assert_eq!(to_obs(state.helipad_x1), -PAD_HALF_WIDTH);
        assert_eq!(to_obs(state.helipad_x2), PAD_HALF_WIDTH);
    }

    /// Fires the main engine at every step.
    struct MainEngine;

    impl Policy for MainEngine {
        fn act(&mut self, _obs: &lunarlab_env::Observation) -> Action {
            Action::Discrete(2)
        }
    }

    #[test]
    fn the_controller_lands_on_the_pad_and_stays_while_a_burning_lander_never_lands() {
        let config = EvalConfig {
            episodes: 20,
            ..EvalConfig::default()
        };
        let landed = fly(&mut BaselinePolicy::heuristic(false), &config).unwrap();
        let on_pad = landed.iter().filter(|f| f.touched_down_on_pad).count();
        assert!(on_pad >= 15, "{on_pad} of 20 on the pad");
        assert!(landed.iter().all(|f| f.airborne_steps < f.steps));
        let left = landed.iter().filter(|f| f.left_pad()).count();
        assert!(left <= 2, "the controller left the pad {left} times");
        let burning: Vec<Flight> = fly(&mut MainEngine, &config).unwrap();
        for f in &burning {
            assert!(!f.touched_down_on_pad);
            assert_eq!(f.airborne_steps, f.steps, "{f:?}");
            assert!(f.mean_abs_angle() >= 0.0 && f.hovering_share() <= 1.0);
        }
    }
}
