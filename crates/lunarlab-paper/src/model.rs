//! What the report is made of: every experiment's [`Outcome`] gathered in a
//! [`Reproduction`], and the paper's four [`Metric`]s aggregated across seeds.
//! A reproduction serialises (its experiments by id, each configuration as
//! its `config.toml` text), so the report can be rendered again from it.

use std::path::PathBuf;

use lunarlab_episode::EpisodeLog;
use lunarlab_eval::{across_seeds, Aggregate, Evaluation, Flight, PaperMetrics};
use lunarlab_plot::{QSurface, Series};
use lunarlab_runs::{SeedResult, ValidationRow};
use lunarlab_train::{Protocol, RunConfig};
use serde::{Deserialize, Serialize};

use crate::groups::behaviour_of;
use crate::plan::{Experiment, Plan, EXPERIMENTS};
use crate::published::PaperRow;
use crate::sweep::SweepChoice;
use crate::PaperError;

/// Evaluation epsilons of the paper's epsilon table.
pub const EPSILONS: [f64; 3] = [0.0, 0.01, 0.05];
/// Bootstrap resamples behind every interval (the workspace's one number).
pub(crate) const RESAMPLES: usize = lunarlab_eval::BOOTSTRAP_RESAMPLES;

/// One experiment, trained and evaluated on every seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outcome {
    /// What was trained (stored as its id).
    #[serde(with = "crate::serialised::experiment")]
    pub experiment: Experiment,
    /// Its configuration (stored as its `config.toml` text).
    #[serde(with = "crate::serialised::config")]
    pub config: RunConfig,
    /// Its run folder, relative to the report.
    pub run: PathBuf,
    /// Each seed's result, in seed order.
    pub results: Vec<SeedResult>,
    /// Each seed's training log.
    pub logs: Vec<Vec<EpisodeLog>>,
    /// Each seed's validation checks (none under the paper's protocol).
    pub validation: Vec<Vec<ValidationRow>>,
}

impl Outcome {
    /// Its configuration.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// Its training episode budget.
    pub fn budget(&self) -> u64 {
        self.config().agent.episodes()
    }

    /// Training returns, `[seed][episode]`.
    pub fn scores(&self) -> Vec<Vec<f64>> {
        self.logs
            .iter()
            .map(|log| log.iter().map(|r| r.score).collect())
            .collect()
    }

    /// One held-out metric aggregated across seeds.
    pub(crate) fn metric(&self, metric: Metric) -> Aggregate {
        across(self.results.iter().map(|r| &r.evaluation), metric)
    }

    /// Seeds whose 100-episode training mean reached 200.
    pub(crate) fn solved(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.solved_at.is_some())
            .count()
    }

    /// Episodes to a 100-episode mean of 200 per seed, a seed that never got
    /// there counted at the episodes it trained (a censored value).
    pub(crate) fn episodes_to_200(&self) -> Vec<f64> {
        self.results
            .iter()
            .map(|r| r.solved_at.map_or(r.episodes, |(e, _)| e) as f64)
            .collect()
    }

    /// How many seeds it trained.
    pub(crate) fn seeds(&self) -> usize {
        self.results.len()
    }
}

/// Everything the report is made of.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reproduction {
    /// The preset's name.
    pub preset: String,
    /// The preset's TOML text.
    pub plan_text: String,
    /// The preset's description (its leading comment).
    pub description: String,
    /// The plan it resolved to.
    pub plan: Plan,
    /// `--seeds`, if it replaced the preset's.
    pub seeds_override: Option<u64>,
    /// The protocols it trained.
    pub protocols: Vec<Protocol>,
    /// The machine it ran on.
    pub machine: String,
    /// The program that built the report, e.g. "lunarlab 0.1.0, commit abc".
    pub built_by: String,
    /// Every experiment.
    pub outcomes: Vec<Outcome>,
    /// The epsilon table: each epsilon's evaluations of the Q-learning
    /// seeds (the paper's protocol only).
    pub epsilon: Vec<(f64, Vec<Evaluation>)>,
    /// Gymnasium's heuristic controller on the held-out episodes.
    pub gym: Evaluation,
    /// Its continuous form on the same episodes, when continuous agents
    /// were trained (their teacher).
    pub gym_continuous: Option<Evaluation>,
    /// Heuristic DQN's Q-surface, seed 0 (the paper's protocol only).
    #[serde(with = "crate::serialised::surface")]
    pub q_surface: Option<QSurface>,
    /// How the agents of the paper's qualitative claims fly on the
    /// held-out episodes (the paper's protocol only).
    pub behaviour: Vec<Behaviour>,
    /// The heuristic sweep's choice as recorded when this ran
    /// ([`crate::sweep::RECORDED_PATH`]; lunarlab's protocol only): what the
    /// swept rows were checked against, and what a sweep is compared with,
    /// so that the report renders the same after the record changes. Data
    /// from before it was kept reads as `None`: the record built in stands.
    #[serde(default)]
    pub recorded_sweep: Option<SweepChoice>,
}

/// An experiment's id, named apart so that serde does not take the field
/// for text borrowed from what it reads.
type Id = &'static str;

/// How one experiment's agents fly: every seed's greedy flights over the
/// held-out episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Behaviour {
    /// The experiment.
    #[serde(with = "crate::serialised::id")]
    pub id: Id,
    /// Each seed's flights, in seed order.
    pub per_seed: Vec<Vec<Flight>>,
}

impl Behaviour {
    /// A measure of a flight averaged over each seed's episodes, then
    /// aggregated across seeds.
    pub(crate) fn measure(&self, of: impl Fn(&Flight) -> f64) -> Aggregate {
        let per_seed: Vec<f64> = self
            .per_seed
            .iter()
            .map(|flights| flights.iter().map(&of).sum::<f64>() / flights.len().max(1) as f64)
            .collect();
        agg(&per_seed)
    }
}

impl Reproduction {
    /// The sweep choice this reproduction ran with: its own record, or for
    /// data from before records were kept, the one built in.
    pub fn sweep_record(&self) -> Option<SweepChoice> {
        self.recorded_sweep
            .clone()
            .or_else(|| SweepChoice::recorded().ok())
    }

    /// Checks that every experiment has results on at least one seed, with
    /// a log per seed, and that the epsilon table and the reference row are
    /// there: what the tables and claims index without looking.
    pub fn check(&self) -> Result<(), PaperError> {
        let trained = EXPERIMENTS
            .iter()
            .filter(|e| self.protocols.contains(&e.stage.part()))
            .filter(|e| !self.plan.seeds_of(e).is_empty());
        for e in trained {
            let o = self
                .outcomes
                .iter()
                .find(|o| o.experiment.id == e.id)
                .ok_or_else(|| PaperError::Incomplete(format!("no runs of {}", e.id)))?;
            if o.results.is_empty() || o.logs.len() != o.results.len() {
                return Err(PaperError::Incomplete(format!(
                    "{}: {} results and {} logs",
                    e.id,
                    o.results.len(),
                    o.logs.len()
                )));
            }
        }
        let epsilons: Vec<f64> = self.epsilon.iter().map(|(e, _)| *e).collect();
        let paper = self.has(Protocol::Paper);
        if paper && (epsilons != EPSILONS || self.epsilon.iter().any(|(_, evals)| evals.is_empty()))
        {
            return Err(PaperError::Incomplete(
                "the epsilon table needs evaluations at 0, 0.01 and 0.05".into(),
            ));
        }
        if paper && self.q_surface.is_none() {
            return Err(PaperError::Incomplete("no Q-surface".into()));
        }
        if paper {
            for id in behaviour_of() {
                if !self
                    .behaviour
                    .iter()
                    .any(|b| b.id == id && !b.per_seed.is_empty())
                {
                    return Err(PaperError::Incomplete(format!("{id} was not flown")));
                }
            }
        }
        if self.gym.episodes.is_empty() {
            return Err(PaperError::Incomplete(
                "gymnasium's heuristic was not evaluated".into(),
            ));
        }
        Ok(())
    }

    /// Whether it trained a protocol's experiments.
    pub fn has(&self, protocol: Protocol) -> bool {
        self.protocols.contains(&protocol)
    }

    /// The outcome of experiment `id`.
    ///
    /// # Panics
    /// If the reproduction did not train it ([`Reproduction::check`] says so first).
    pub fn outcome(&self, id: &str) -> &Outcome {
        self.outcomes
            .iter()
            .find(|o| o.experiment.id == id)
            .unwrap_or_else(|| panic!("experiment {id} was not run"))
    }

    /// How experiment `id`'s agents fly.
    ///
    /// # Panics
    /// If it was not flown ([`Reproduction::check`] says so first).
    pub fn behaviour(&self, id: &str) -> &Behaviour {
        self.behaviour
            .iter()
            .find(|b| b.id == id)
            .unwrap_or_else(|| panic!("experiment {id} was not flown"))
    }
}

/// The paper's four metrics, in its tables' column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Metric {
    Fuel,
    Terminal,
    Score,
    Success,
}

impl Metric {
    pub(crate) const ALL: [Metric; 4] = [
        Metric::Fuel,
        Metric::Terminal,
        Metric::Score,
        Metric::Success,
    ];

    pub(crate) fn of(self, m: &PaperMetrics) -> f64 {
        match self {
            Metric::Fuel => m.average_fuel.mean,
            Metric::Terminal => m.average_terminal_score.mean,
            Metric::Score => m.average_score.mean,
            Metric::Success => m.probability_of_success.mean,
        }
    }

    pub(crate) fn paper(self, row: &PaperRow) -> f64 {
        match self {
            Metric::Fuel => row.fuel,
            Metric::Terminal => row.terminal,
            Metric::Score => row.score,
            Metric::Success => row.success,
        }
    }

    pub(crate) fn decimals(self) -> usize {
        match self {
            Metric::Fuel => 1,
            Metric::Terminal | Metric::Score | Metric::Success => 2,
        }
    }

    pub(crate) fn heading(self) -> &'static str {
        match self {
            Metric::Fuel => "Average fuel consumption",
            Metric::Terminal => "Average terminal score",
            Metric::Score => "Average score",
            Metric::Success => "Probability of success",
        }
    }
}

pub(crate) fn agg(values: &[f64]) -> Aggregate {
    across_seeds(values)
}

/// A metric aggregated across seeds: one value per evaluation.
pub(crate) fn across<'a>(
    evaluations: impl Iterator<Item = &'a Evaluation>,
    metric: Metric,
) -> Aggregate {
    let values: Vec<f64> = evaluations.map(|e| metric.of(&e.metrics)).collect();
    agg(&values)
}

/// One chart series per experiment of `ids`, labelled as the experiment,
/// its runs' values as `runs` takes them from the outcome.
pub(crate) fn labelled_series(
    r: &Reproduction,
    ids: &[&str],
    runs: impl Fn(&Outcome) -> Vec<Vec<f64>>,
) -> Vec<Series> {
    ids.iter()
        .map(|id| {
            let o = r.outcome(id);
            Series {
                label: o.experiment.label.to_string(),
                runs: runs(o),
            }
        })
        .collect()
}
