//! Gymnasium's shape, as traits: an [`Env`] that is reset and stepped, and a
//! [`Policy`] that picks actions. Trainers and evaluators are written
//! against these, so they run on Lunar Lander in any configuration and on
//! the small test worlds whose answers are known.

use crate::{Action, EnvError, LunarLander, Observation, Step};

/// Number of discrete actions: 0 noop, 1 left engine, 2 main, 3 right.
pub const ACTIONS: usize = 4;

/// An episodic environment with Lunar Lander's observation: gymnasium's
/// `reset(seed=)` and `step(action)`, with `terminated` and `truncated`
/// kept apart in the [`Step`].
pub trait Env {
    /// Starts an episode (seeded with `seed`, or continuing the stream)
    /// and returns its first observation.
    fn reset(&mut self, seed: Option<u64>) -> Observation;
    /// Applies `action`; an action the environment cannot take is an error.
    fn step(&mut self, action: Action) -> Result<Step, EnvError>;
}

impl Env for LunarLander {
    fn reset(&mut self, seed: Option<u64>) -> Observation {
        LunarLander::reset(self, seed)
    }

    fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        LunarLander::step(self, action)
    }
}

/// Anything that picks an action for an observation: a trained agent, the
/// heuristic controller, a random policy.
pub trait Policy {
    /// The action to take in `obs`.
    fn act(&mut self, obs: &Observation) -> Action;
}

impl<P: Policy + ?Sized> Policy for &mut P {
    fn act(&mut self, obs: &Observation) -> Action {
        (**self).act(obs)
    }
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn act(&mut self, obs: &Observation) -> Action {
        (**self).act(obs)
    }
}
