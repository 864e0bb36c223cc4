//! Anyone's policy scored as lunarlab's runs are: the episodes a Python
//! policy flew (`lunarlab.evaluate(policy)` flies them through the vector
//! env) summed up into the paper's four metrics per policy and across
//! policies with the same intervals `lunarlab eval` gives.

use lunarlab_episode::EpisodeSummary;
use lunarlab_eval::{MetricsAcross, PaperMetrics};
use lunarlab_train::{RunEvaluation, SeedMetrics};
use pyo3::prelude::*;

use crate::errors;

/// One episode as Python hands it: its return, length, steps that fired
/// an engine (any, the main one, a side one) and its last reward.
type Flown = (f64, u32, u32, u32, u32, f64);

/// The evaluation (`lunarlab eval`'s JSON) of every policy's `episodes`, the
/// policies numbered from 0 in order, the episodes reset from 2^40 +
/// `seed_offset` on.
#[pyfunction]
#[pyo3(signature = (per_policy, *, first_seed))]
pub(crate) fn evaluation_of_episodes(
    py: Python<'_>,
    per_policy: Vec<Vec<Flown>>,
    first_seed: u64,
) -> PyResult<String> {
    let counts: Vec<usize> = per_policy.iter().map(Vec::len).collect();
    if counts.is_empty() || counts.contains(&0) || counts.iter().any(|&n| n != counts[0]) {
        return Err(errors::invalid_config(
            py,
            format!(
                "episodes per policy = {counts:?}; allowed: at least one policy, each with the same number (at least 1)"
            ),
        ));
    }
    let per_seed: Vec<SeedMetrics> = per_policy
        .iter()
        .zip(0u64..)
        .map(|(episodes, seed)| {
            let summaries: Vec<EpisodeSummary> = episodes
                .iter()
                .map(
                    |&(score, length, fuel, main, side, terminal_reward)| EpisodeSummary {
                        score,
                        length,
                        fuel,
                        main_engine_steps: main,
                        side_engine_steps: side,
                        terminal_reward,
                        termination: None,
                        truncated: false,
                    },
                )
                .collect();
            SeedMetrics {
                seed,
                metrics: PaperMetrics::from_episodes(&summaries),
            }
        })
        .collect();
    let evaluation = RunEvaluation {
        episodes_per_seed: counts[0],
        first_seed,
        epsilon: 0.0,
        metrics: MetricsAcross::of(per_seed.iter().map(|s| &s.metrics)),
        per_seed,
    };
    Ok(serde_json::to_string(&evaluation).expect("an evaluation serialises"))
}
