//! Scripted baseline policies that need no training: gymnasium's heuristic
//! controller, uniformly random actions, and doing nothing.

use lunarlab_rng::Generator;

use crate::{heuristic_action, Action, Observation, Policy};

/// Who flies a [`BaselinePolicy`].
#[derive(Debug, Clone)]
enum Pilot {
    Heuristic,
    Random(Generator),
    Noop,
}

/// A policy that maps an observation to an action without learning, for
/// a discrete or a continuous environment.
#[derive(Debug, Clone)]
pub struct BaselinePolicy {
    pilot: Pilot,
    continuous: bool,
}

impl BaselinePolicy {
    /// Gymnasium's hand-written landing controller.
    pub fn heuristic(continuous: bool) -> BaselinePolicy {
        BaselinePolicy {
            pilot: Pilot::Heuristic,
            continuous,
        }
    }

    /// Uniform actions on a stream seeded with `seed`: numpy's
    /// `integers(0, 4)` (discrete) or two `uniform(-1, 1)` draws cast to f32
    /// (continuous).
    pub fn random(seed: u64, continuous: bool) -> BaselinePolicy {
        BaselinePolicy {
            pilot: Pilot::Random(Generator::from_seed(seed)),
            continuous,
        }
    }

    /// Always action 0 (discrete) or `[0, 0]` (continuous).
    pub fn noop(continuous: bool) -> BaselinePolicy {
        BaselinePolicy {
            pilot: Pilot::Noop,
            continuous,
        }
    }

    /// The policy named `heuristic`, `random` or `noop`; `random` is seeded
    /// with `seed`. `None` for any other name.
    pub fn by_name(name: &str, seed: u64, continuous: bool) -> Option<BaselinePolicy> {
        match name {
            "heuristic" => Some(BaselinePolicy::heuristic(continuous)),
            "random" => Some(BaselinePolicy::random(seed, continuous)),
            "noop" => Some(BaselinePolicy::noop(continuous)),
            _ => None,
        }
    }
}

impl Policy for BaselinePolicy {
    fn act(&mut self, obs: &Observation) -> Action {
        match &mut self.pilot {
            Pilot::Heuristic => heuristic_action(obs, self.continuous),
            Pilot::Random(rng) if self.continuous => {
                // A float32 Box's sample: drawn in float64, stored as float32.
                let mut draw = || f64::from(rng.uniform(-1.0, 1.0) as f32);
                Action::Continuous([draw(), draw()])
            }
            Pilot::Random(rng) => Action::Discrete(rng.integers(0, 4) as u8),
            Pilot::Noop => Action::noop(self.continuous),
        }
    }
}
