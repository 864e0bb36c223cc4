//! The hand-written landing controller gymnasium ships as `heuristic`: a PD
//! controller that tilts towards the pad and holds a hover height that shrinks
//! with the horizontal offset. Written from its documented behaviour; computed
//! in f32 like gymnasium's, which does its arithmetic on the float32 observation.

use crate::{Action, Observation};

/// The controller's two set-point errors for an observation.
fn todo(s: &Observation) -> (f32, f32) {
    // Tilt towards the centre, more when moving away from it; at most 0.4 rad.
    let angle_target = (s[0] * 0.5 + s[2] * 1.0).clamp(-0.4, 0.4);
    // Hover higher the further the lander is from the pad horizontally.
    let hover_target = 0.55 * s[0].abs();
    let mut angle_todo = (angle_target - s[4]) * 0.5 - s[5] * 1.0;
    let mut hover_todo = (hover_target - s[1]) * 0.5 - s[3] * 0.5;
    if s[6] != 0.0 || s[7] != 0.0 {
        // Legs down: stop steering and only brake the fall. Gymnasium sets
        // the Python int 0, whose `-0 * 20` is +0.0; -0.0 here gives the
        // same sign once negated.
        angle_todo = -0.0;
        hover_todo = -s[3] * 0.5;
    }
    (angle_todo, hover_todo)
}

/// The heuristic's action for an observation, discrete or continuous.
pub fn heuristic_action(s: &Observation, continuous: bool) -> Action {
    let (angle_todo, hover_todo) = todo(s);
    if continuous {
        Action::Continuous([
            f64::from((hover_todo * 20.0 - 1.0).clamp(-1.0, 1.0)),
            f64::from((-angle_todo * 20.0).clamp(-1.0, 1.0)),
        ])
    } else if hover_todo > angle_todo.abs() && hover_todo > 0.05 {
        Action::Discrete(2)
    } else if angle_todo < -0.05 {
        Action::Discrete(3)
    } else if angle_todo > 0.05 {
        Action::Discrete(1)
    } else {
        Action::Discrete(0)
    }
}
