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
    /// The validation check whose weights were evaluated, when the run
    /// selects its best-validated weights.
    #[serde(default)]
    pub selected: Option<ValidationRow>,
    /// The held-out evaluation.
    pub evaluation: Evaluation,
}

/// One greedy validation check during training (a row of
/// `validation.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValidationRow {
    /// Training episodes done when it ran.
    pub episode: u64,
    /// Training environment steps done when it ran.
    pub env_steps: u64,
    /// Mean score over the validation episodes.
    pub score: f64,
    /// Fraction of them scoring at least 200.
    pub success: f64,
}
