//! What a finished seed of a run amounts to, in the forms every reader of
//! run folders shares: the seed's `result.json` and the per-episode columns
//! both agent families log.

use std::collections::VecDeque;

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

/// First episode (1-based count) and env steps at which the trailing
/// 100-episode mean of `scores` reached 200.
pub fn solved_at(scores: &[f64], lengths: &[u64]) -> Option<(u64, u64)> {
    let mut window = VecDeque::new();
    let mut sum = 0.0;
    let mut steps = 0;
    for (i, (&s, &len)) in scores.iter().zip(lengths).enumerate() {
        window.push_back(s);
        sum += s;
        steps += len;
        if window.len() > 100 {
            sum -= window.pop_front().unwrap_or(0.0);
        }
        if window.len() == 100 && sum / 100.0 >= 200.0 {
            return Some((i as u64 + 1, steps));
        }
    }
    None
}

/// One training episode in the columns both families log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Return.
    pub score: f64,
    /// Steps.
    pub length: u32,
    /// Steps that fired an engine.
    pub fuel: u32,
    /// Exploration rate.
    pub epsilon: f64,
    /// Weight of the heuristic term that episode.
    pub heuristic_weight: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solved_needs_a_full_window_of_100() {
        let scores = vec![250.0; 150];
        let lengths = vec![10; 150];
        assert_eq!(solved_at(&scores, &lengths), Some((100, 1000)));
        assert_eq!(solved_at(&scores[..99], &lengths[..99]), None);
    }
}
