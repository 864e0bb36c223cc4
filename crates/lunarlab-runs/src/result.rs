//! What a finished seed of a run amounts to: the seed's `result.json`.

use lunarlab_eval::Evaluation;
use serde::{Deserialize, Serialize};

/// What one seed ended with.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedResult {
    /// The run seed.
    pub seed: u64,
    /// Episodes trained.
    pub episodes: u64,
    /// Environment steps trained.
    pub env_steps: u64,
    /// Episodes and env steps when the 100-episode mean first reached 200.
    pub solved_at: Option<(u64, u64)>,
    /// The held-out evaluation.
    pub evaluation: Evaluation,
}
