//! A run's held-out evaluation and its summary: every seed's agent on the
//! same held-out episodes, the paper's four metrics across seeds.

use lunarlab_eval::{evaluate, fly, EvalConfig, Evaluation, Flight, MetricsAcross, PaperMetrics};
use lunarlab_runs::SeedResult;
use serde::Serialize;

use crate::{RunConfig, TrainError, Trainer};

use super::Run;

/// The file of a run's latest evaluation ([`Run::evaluate_and_record`]).
pub const EVALUATION: &str = "eval.json";

/// What a finished run amounts to (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The algorithm.
    pub algo: String,
    /// The heuristic's mode.
    pub heuristic: String,
    /// Seeds trained.
    pub seeds: usize,
    /// Held-out episodes each seed was evaluated on.
    pub eval_episodes_per_seed: usize,
    /// The four metrics across seeds.
    #[serde(flatten)]
    pub metrics: MetricsAcross,
    /// Each seed's result.
    pub per_seed: Vec<SeedResult>,
}

/// One seed's metrics in a [`RunEvaluation`].
#[derive(Debug, Clone, Serialize)]
pub struct SeedMetrics {
    /// The run seed.
    pub seed: u64,
    /// The paper's four metrics over its held-out episodes.
    pub metrics: PaperMetrics,
}

/// Every seed of a run evaluated on the same held-out episodes (what
/// `lunarlab eval` prints and writes to `eval.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunEvaluation {
    /// Held-out episodes per seed.
    pub episodes_per_seed: usize,
    /// Reset seed of the first.
    pub first_seed: u64,
    /// The agents' exploration while evaluated.
    pub epsilon: f64,
    /// Each seed's metrics.
    pub per_seed: Vec<SeedMetrics>,
    /// The four metrics across seeds.
    #[serde(flatten)]
    pub metrics: MetricsAcross,
}

/// Plays `episodes` held-out episodes with `agent` in its configuration's
/// environment.
pub(super) fn evaluate_agent(
    agent: &dyn Trainer,
    config: &RunConfig,
    episodes: usize,
    seed_base: u64,
    epsilon: f64,
) -> Result<Evaluation, TrainError> {
    let eval = EvalConfig {
        episodes,
        seed_base,
        env: config.agent.env(),
    };
    let mut policy = agent.policy(epsilon);
    Ok(evaluate(policy.as_mut(), &eval)?)
}

impl Run {
    /// Evaluates one seed's saved agent on `episodes` held-out episodes
    /// from reset seed `seed_base`, acting with `epsilon`.
    pub fn evaluate_seed(
        &self,
        seed: u64,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<Evaluation, TrainError> {
        if epsilon != 0.0 && self.config.agent.family() != crate::Family::Tabular {
            return Err(TrainError::GreedyOnly(epsilon));
        }
        let agent = self.load_seed(seed)?;
        evaluate_agent(agent.as_ref(), &self.config, episodes, seed_base, epsilon)
    }

    /// Flies one seed's saved agent greedily on `episodes` held-out
    /// episodes from reset seed `seed_base` (the episodes
    /// [`Run::evaluate_seed`] plays) and measures how it flies.
    pub fn fly_seed(
        &self,
        seed: u64,
        episodes: usize,
        seed_base: u64,
    ) -> Result<Vec<Flight>, TrainError> {
        let agent = self.load_seed(seed)?;
        let eval = EvalConfig {
            episodes,
            seed_base,
            env: self.config.agent.env(),
        };
        let mut policy = agent.policy(0.0);
        Ok(fly(policy.as_mut(), &eval)?)
    }

    /// The summary of a finished run, from its seeds' results, written to
    /// `summary.json`.
    pub fn summarise(&self, per_seed: Vec<SeedResult>) -> Result<RunSummary, TrainError> {
        let summary = RunSummary {
            algo: self.manifest.algo.clone(),
            heuristic: self.manifest.heuristic.clone(),
            seeds: per_seed.len(),
            eval_episodes_per_seed: per_seed.first().map_or(0, |r| r.evaluation.episodes.len()),
            metrics: MetricsAcross::of(per_seed.iter().map(|r| &r.evaluation.metrics)),
            per_seed,
        };
        self.dir.write_json("summary.json", &summary)?;
        Ok(summary)
    }

    /// Evaluates every seed's saved agent (see [`Run::evaluate_seed`]) and
    /// aggregates the paper's four metrics across them.
    pub fn evaluate(
        &self,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<RunEvaluation, TrainError> {
        let per_seed = self
            .seeds()
            .iter()
            .map(|&seed| {
                let metrics = self
                    .evaluate_seed(seed, episodes, seed_base, epsilon)?
                    .metrics;
                Ok(SeedMetrics { seed, metrics })
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        Ok(RunEvaluation {
            episodes_per_seed: episodes,
            first_seed: seed_base,
            epsilon,
            metrics: MetricsAcross::of(per_seed.iter().map(|s| &s.metrics)),
            per_seed,
        })
    }

    /// Evaluates every seed as [`Run::evaluate`] does and records the
    /// result in the run's `eval.json` (what `lunarlab eval` and Python's
    /// `lunarlab.evaluate` do).
    pub fn evaluate_and_record(
        &self,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<RunEvaluation, TrainError> {
        let report = self.evaluate(episodes, seed_base, epsilon)?;
        self.dir.write_json(EVALUATION, &report)?;
        Ok(report)
    }
}
