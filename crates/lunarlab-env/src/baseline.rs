//! Scripted baseline policies that need no training: gymnasium's heuristic
//! controller, uniformly random actions, and doing nothing.

use lunarlab_rng::Generator;

use crate::{heuristic_action, Action, Observation};

/// Offset between an episode's seed and its random policy's default seed, so
/// the policy's stream is independent of the environment's (the recorder in
/// `tools/record_gymnasium.py` uses the same convention).
pub const RANDOM_POLICY_SEED_OFFSET: u64 = 1_000_000;

/// A policy that maps an observation to an action without learning.
#[derive(Debug, Clone)]
pub enum BaselinePolicy {
    /// Gymnasium's hand-written landing controller.
    Heuristic,
    /// Uniform actions from numpy's `integers(0, 4)` (discrete) or two
    /// `uniform(-1, 1)` draws cast to f32 (continuous), on its own stream.
    Random(Generator),
    /// Always action 0 (discrete) or `[0, 0]` (continuous).
    Noop,
}

impl BaselinePolicy {
    /// The policy named `heuristic`, `random` or `noop`; `random` is seeded
    /// with `seed`. `None` for any other name.
    pub fn by_name(name: &str, seed: u64) -> Option<BaselinePolicy> {
        match name {
            "heuristic" => Some(BaselinePolicy::Heuristic),
            "random" => Some(BaselinePolicy::Random(Generator::from_seed(seed))),
            "noop" => Some(BaselinePolicy::Noop),
            _ => None,
        }
    }

    /// The action for `obs` in a discrete or continuous environment.
    pub fn act(&mut self, obs: &Observation, continuous: bool) -> Action {
        match self {
            BaselinePolicy::Heuristic => heuristic_action(obs, continuous),
            BaselinePolicy::Random(rng) if continuous => {
                Action::Continuous([rng.uniform(-1.0, 1.0) as f32, rng.uniform(-1.0, 1.0) as f32])
            }
            BaselinePolicy::Random(rng) => Action::Discrete(rng.integers(0, 4) as u8),
            BaselinePolicy::Noop => Action::noop(continuous),
        }
    }
}
