//! [`Environment`]: what the training loop needs from a world, so the same
//! loop trains on Lunar Lander and on the small test MDPs with known answers.

use std::time::{Duration, Instant};

use lunarlab_env::{Action, EnvError, LunarLander, Observation, Step};

/// An episodic environment with Lunar Lander's observation and 4 actions.
pub trait Environment {
    /// Starts an episode seeded with `seed` and returns its first observation.
    fn reset(&mut self, seed: u64) -> Observation;
    /// Applies discrete action `action` (0..4).
    fn step(&mut self, action: usize) -> Result<Step, EnvError>;
}

impl Environment for LunarLander {
    fn reset(&mut self, seed: u64) -> Observation {
        LunarLander::reset(self, Some(seed))
    }

    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        LunarLander::step(self, Action::Discrete(action as u8))
    }
}

/// Wraps an environment and adds up the wall time spent inside it, so a
/// benchmark can split a training step into the environment's share and the
/// agent's.
pub struct Timed<E> {
    /// The wrapped environment.
    pub inner: E,
    /// Time spent in `reset` and `step` so far.
    pub elapsed: Duration,
    /// Steps taken so far.
    pub steps: u64,
}

impl<E> Timed<E> {
    /// Starts timing `inner` from zero.
    pub fn new(inner: E) -> Timed<E> {
        Timed {
            inner,
            elapsed: Duration::ZERO,
            steps: 0,
        }
    }
}

impl<E: Environment> Environment for Timed<E> {
    fn reset(&mut self, seed: u64) -> Observation {
        let start = Instant::now();
        let obs = self.inner.reset(seed);
        self.elapsed += start.elapsed();
        obs
    }

    fn step(&mut self, action: usize) -> Result<Step, EnvError> {
        let start = Instant::now();
        let step = self.inner.step(action);
        self.elapsed += start.elapsed();
        self.steps += 1;
        step
    }
}
