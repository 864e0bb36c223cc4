//! What the reproduction trains: every experiment of the paper (which preset
//! makes which row or curve) and the budget presets (`configs/reproduce/`).

use serde::{Deserialize, Serialize};

use crate::PaperError;

include!(concat!(env!("OUT_DIR"), "/plans.rs"));

/// The named `reproduce` preset (`configs/reproduce/NAME.toml`), with
/// `--seeds` applied, and its text.
pub fn named_plan(name: &str, seeds: Option<u64>) -> Result<(Plan, &'static str), PaperError> {
    let (_, text) = REPRODUCE_PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| {
            let names: Vec<&str> = REPRODUCE_PRESETS.iter().map(|p| p.0).collect();
            PaperError::Plan {
                origin: format!("--preset {name}"),
                message: format!(
                    "no such reproduce preset; choose one of {}",
                    names.join(", ")
                ),
            }
        })?;
    let plan = Plan::from_toml(text, &format!("configs/reproduce/{name}.toml"), seeds)?;
    Ok((plan, text))
}

/// A `reproduce` preset: how many seeds and how much training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Training seeds per experiment (0..seeds).
    pub seeds: u64,
    /// Held-out evaluation episodes per seed.
    pub eval_episodes: usize,
    /// `--set` overrides for every tile-coded agent.
    pub tabular_sets: Vec<String>,
    /// `--set` overrides for every deep agent at batch 64.
    pub deep_sets: Vec<String>,
    /// Training seeds of Figure 2's runs (0..figure2_seeds).
    pub figure2_seeds: u64,
    /// `--set` overrides for Figure 2's runs.
    pub figure2_sets: Vec<String>,
}

impl Plan {
    /// Parses a preset's TOML text (`origin` names it in errors) and
    /// applies `--seeds`, which replaces both seed counts.
    pub fn from_toml(text: &str, origin: &str, seeds: Option<u64>) -> Result<Plan, PaperError> {
        let mut plan: Plan = toml::from_str(text).map_err(|e| PaperError::Plan {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        if let Some(n) = seeds {
            plan.seeds = n;
            plan.figure2_seeds = n;
        }
        if plan.seeds == 0 || plan.figure2_seeds == 0 || plan.eval_episodes == 0 {
            return Err(PaperError::Plan {
                origin: origin.to_string(),
                message: "seeds, figure2_seeds and eval_episodes must be at least 1".into(),
            });
        }
        Ok(plan)
    }

    /// The `--set` overrides of a stage's experiments.
    pub fn sets(&self, stage: Stage) -> &[String] {
        match stage {
            Stage::Tabular => &self.tabular_sets,
            Stage::Deep => &self.deep_sets,
            Stage::Figure2 => &self.figure2_sets,
        }
    }

    /// The training seeds of a stage's experiments.
    pub fn seeds_of(&self, stage: Stage) -> Vec<u64> {
        match stage {
            Stage::Figure2 => (0..self.figure2_seeds).collect(),
            _ => (0..self.seeds).collect(),
        }
    }
}

/// Which part of the paper an experiment belongs to; stages train one
/// after the other so each one's time can be reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// Tile-coded agents: Table 1 rows 1-3, the tile-coding and epsilon tables.
    Tabular,
    /// Deep agents at batch 64: Table 1 rows 4-9, Figure 1, and the
    /// potential-based rows beyond the paper.
    Deep,
    /// DQN against heuristic DQN at batch 1024.
    Figure2,
}

impl Stage {
    /// Its name in progress lines and timings.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Tabular => "tile-coded agents",
            Stage::Deep => "deep agents (batch 64)",
            Stage::Figure2 => "Figure 2 (batch 1024)",
        }
    }
}

/// One configuration the reproduction trains on every seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Experiment {
    /// Its run folder's name, and the key of its row among the paper's
    /// published numbers (`crate::published`), if it has one.
    pub id: &'static str,
    /// Its label in tables and legends.
    pub label: &'static str,
    /// The training preset it starts from (`lunarlab presets`).
    pub preset: &'static str,
    /// A `--heuristic` override, for the potential-based rows.
    pub heuristic: Option<&'static str>,
    /// Its stage.
    pub stage: Stage,
}

const fn experiment(
    id: &'static str,
    label: &'static str,
    preset: &'static str,
    heuristic: Option<&'static str>,
    stage: Stage,
) -> Experiment {
    Experiment {
        id,
        label,
        preset,
        heuristic,
        stage,
    }
}

/// Everything the reproduction trains. The epsilon table evaluates
/// `table1-q-learning` again, so it needs no runs of its own.
pub const EXPERIMENTS: [Experiment; 19] = [
    experiment(
        "table1-q-learning",
        "Q Learning",
        "table1-q-learning",
        None,
        Stage::Tabular,
    ),
    experiment(
        "table1-sarsa",
        "SARSA",
        "table1-sarsa",
        None,
        Stage::Tabular,
    ),
    experiment(
        "table1-monte-carlo",
        "Monte Carlo",
        "table1-monte-carlo",
        None,
        Stage::Tabular,
    ),
    experiment(
        "tiles-t2-res1",
        "T=2, res1",
        "tiles-t2-res1",
        None,
        Stage::Tabular,
    ),
    experiment(
        "tiles-t2-res2",
        "T=2, res2",
        "tiles-t2-res2",
        None,
        Stage::Tabular,
    ),
    experiment(
        "tiles-t2-res3",
        "T=2, res3",
        "tiles-t2-res3",
        None,
        Stage::Tabular,
    ),
    experiment(
        "tiles-t4-res2",
        "T=4, res2",
        "tiles-t4-res2",
        None,
        Stage::Tabular,
    ),
    experiment(
        "tiles-t8-res2",
        "T=8, res2",
        "tiles-t8-res2",
        None,
        Stage::Tabular,
    ),
    experiment("dqn", "DQN", "dqn", None, Stage::Deep),
    experiment(
        "dqn-heuristic",
        "DQN+Heuristic",
        "dqn-heuristic",
        None,
        Stage::Deep,
    ),
    experiment("double-dqn", "Double DQN", "double-dqn", None, Stage::Deep),
    experiment(
        "double-dqn-heuristic",
        "Double DQN+Heuristic",
        "double-dqn-heuristic",
        None,
        Stage::Deep,
    ),
    experiment(
        "clipped-dqn",
        "Clipped DQN",
        "clipped-dqn",
        None,
        Stage::Deep,
    ),
    experiment(
        "clipped-dqn-heuristic",
        "Clipped DQN+Heuristic",
        "clipped-dqn-heuristic",
        None,
        Stage::Deep,
    ),
    experiment(
        "dqn-potential",
        "DQN+Potential",
        "dqn-heuristic",
        Some("potential"),
        Stage::Deep,
    ),
    experiment(
        "double-dqn-potential",
        "Double DQN+Potential",
        "double-dqn-heuristic",
        Some("potential"),
        Stage::Deep,
    ),
    experiment(
        "clipped-dqn-potential",
        "Clipped DQN+Potential",
        "clipped-dqn-heuristic",
        Some("potential"),
        Stage::Deep,
    ),
    experiment(
        "fig2-dqn-b1024",
        "DQN, batch 1024",
        "fig2-dqn-b1024",
        None,
        Stage::Figure2,
    ),
    experiment(
        "fig2-dqn-heuristic-b1024",
        "DQN+Heuristic, batch 1024",
        "fig2-dqn-heuristic-b1024",
        None,
        Stage::Figure2,
    ),
];

/// The experiment with this id.
pub fn experiment_by_id(id: &str) -> &'static Experiment {
    EXPERIMENTS
        .iter()
        .find(|e| e.id == id)
        .unwrap_or_else(|| panic!("no experiment {id:?}"))
}
