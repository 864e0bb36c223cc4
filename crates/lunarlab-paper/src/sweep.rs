//! The heuristic sweep's choice: which sweep configuration won each group
//! (by mean validation score), recorded with its provenance. The sweep is a
//! preset of its own (`reproduce --preset sweep`, which writes its choice
//! as [`CHOSEN_FILE`] beside its report); the full preset's swept rows
//! train with the recorded choice ([`RECORDED`]), checked before anything
//! trains, and its report states where the constants came from.

use serde::{Deserialize, Serialize};

use crate::plan::{config_of, experiment_by_id, named_plan};
use crate::{PaperError, Plan, Stage, EXPERIMENTS};

/// Where the recorded choice lives in the repository.
pub const RECORDED_PATH: &str = "configs/reproduce/chosen/sweep.toml";

/// The recorded choice (embedded, so `reproduce` works from any folder).
pub const RECORDED: &str = include_str!("../../../configs/reproduce/chosen/sweep.toml");

/// What a reproduction that trained the sweep writes beside its report.
pub const CHOSEN_FILE: &str = "sweep-chosen.toml";

/// The groups of the sweep, and the preset of the rows that use each
/// group's winner.
pub const GROUPS: [(&str, &str); 2] = [
    ("vanishing-bias", "dqn-heuristic-tuned"),
    ("HuRL", "dqn-hurl"),
];

/// A sweep's choice and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepChoice {
    /// The `reproduce` preset that ran the sweep.
    pub preset: String,
    /// Its training seeds.
    pub seeds: Vec<u64>,
    /// Its budget of env steps per run.
    pub env_steps: u64,
    /// The program that ran it, e.g. "lunarlab 0.1.0, commit abc".
    pub built_by: String,
    /// Each group's winner.
    pub chosen: Vec<Chosen>,
}

/// One group's winner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chosen {
    /// The group ([`GROUPS`]).
    pub group: String,
    /// The winning sweep experiment.
    pub experiment: String,
    /// Its mean validation score across the sweep's seeds (the area under
    /// the greedy validation curve over the budget).
    pub mean_validation_score: f64,
}

impl SweepChoice {
    /// Parses a choice (`origin` names it in errors) and checks that each
    /// group is known and its winner is a sweep experiment.
    pub fn from_toml(text: &str, origin: &str) -> Result<SweepChoice, PaperError> {
        let bad = |message: String| PaperError::Plan {
            origin: origin.to_string(),
            message,
        };
        let choice: SweepChoice = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        for c in &choice.chosen {
            if !GROUPS.iter().any(|(g, _)| *g == c.group) {
                return Err(bad(format!(
                    "group = {:?}: not a group of the sweep (one of vanishing-bias, HuRL)",
                    c.group
                )));
            }
            if !EXPERIMENTS
                .iter()
                .any(|e| e.id == c.experiment && e.stage == Stage::Sweep)
            {
                return Err(bad(format!(
                    "experiment = {:?}: not an experiment of the sweep",
                    c.experiment
                )));
            }
        }
        Ok(choice)
    }

    /// The recorded choice, [`RECORDED`].
    pub fn recorded() -> Result<SweepChoice, PaperError> {
        SweepChoice::from_toml(RECORDED, RECORDED_PATH)
    }

    /// As TOML, with a comment naming what wrote it.
    pub fn to_toml(&self) -> String {
        format!(
            "# The heuristic sweep's choice, written by lunarlab reproduce --preset {}: to have the full\n\
             # preset's swept rows train with it, copy it to {RECORDED_PATH} and set the rows'\n\
             # presets (configs/dqn/dqn-heuristic-tuned.toml, configs/dqn/dqn-hurl.toml) to its constants.\n{}",
            self.preset,
            toml::to_string(self).expect("a choice serialises")
        )
    }
}

/// The `[heuristic]` table an experiment trains with under `plan`.
fn heuristic_under(plan: &Plan, e: &crate::Experiment) -> Result<toml::Value, PaperError> {
    let config =
        config_of(plan, e).map_err(|source| PaperError::Experiment { id: e.id, source })?;
    Ok(toml::Value::try_from(*config.agent.heuristic()).expect("a heuristic serialises"))
}

/// The `[heuristic]` table a sweep experiment trains with under the sweep
/// preset.
fn heuristic_of(experiment: &str) -> Result<toml::Value, PaperError> {
    let (plan, _) = named_plan("sweep", None)?;
    heuristic_under(&plan, experiment_by_id(experiment))
}

/// The chosen configuration's constants as `key = value` text.
pub fn constants(experiment: &str) -> Result<String, PaperError> {
    let table = heuristic_of(experiment)?;
    let keys: Vec<String> = table
        .as_table()
        .map(|t| t.iter().map(|(k, v)| format!("{k} = {v}")).collect())
        .unwrap_or_default();
    Ok(keys.join(", "))
}

/// Checks that every swept row the plan trains holds the constants of its
/// group's winner in `choice`: the error names the row's preset file, each
/// key that differs with both values, and the choice's file.
pub fn check_rows(plan: &Plan, choice: &SweepChoice, origin: &str) -> Result<(), PaperError> {
    for c in &choice.chosen {
        let Some((_, preset)) = GROUPS.iter().find(|(g, _)| *g == c.group) else {
            continue;
        };
        let chosen = heuristic_of(&c.experiment)?;
        let rows = EXPERIMENTS
            .iter()
            .filter(|e| e.preset == *preset && e.stage == Stage::LunarlabDeep)
            .filter(|e| !plan.seeds_of(e).is_empty());
        for row in rows {
            let has = heuristic_under(plan, row)?;
            let (Some(has), Some(chosen)) = (has.as_table(), chosen.as_table()) else {
                continue;
            };
            let differ: Vec<String> = chosen
                .iter()
                .filter(|(k, v)| has.get(*k) != Some(v))
                .map(|(k, v)| {
                    let row_value = has.get(k).map_or("nothing".into(), |h| h.to_string());
                    format!("heuristic.{k} is {row_value}, the sweep chose {v}")
                })
                .collect();
            if !differ.is_empty() {
                return Err(PaperError::Plan {
                    origin: format!("configs/dqn/{preset}.toml (row {})", row.id),
                    message: format!(
                        "{}; the choice is {:?} in {origin}: set the preset's constants to it, or record another choice",
                        differ.join("; "),
                        c.experiment
                    ),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{check_rows, named_plan, SweepChoice, RECORDED, RECORDED_PATH};

    #[test]
    fn the_recorded_choice_is_the_sweep_presets_and_the_full_rows_hold_it() {
        let choice = SweepChoice::recorded().unwrap();
        let (sweep, _) = named_plan("sweep", None).unwrap();
        let l = sweep.lunarlab.as_ref().unwrap();
        assert_eq!(choice.preset, "sweep");
        assert_eq!(choice.seeds.len() as u64, l.sweep_seeds);
        assert_eq!(
            l.sweep_sets,
            [format!("stop.env_steps={}", choice.env_steps)]
        );
        let groups: Vec<&str> = choice.chosen.iter().map(|c| c.group.as_str()).collect();
        assert_eq!(groups, ["vanishing-bias", "HuRL"]);
        for preset in ["full", "quick", "tiny"] {
            let (plan, _) = named_plan(preset, None).unwrap();
            check_rows(&plan, &choice, RECORDED_PATH).unwrap();
        }
        let round_trip = SweepChoice::from_toml(&choice.to_toml(), "written").unwrap();
        assert_eq!(round_trip, choice);
    }

    #[test]
    fn a_row_without_the_chosen_constants_is_an_error_naming_preset_key_and_values() {
        let mut choice = SweepChoice::recorded().unwrap();
        choice.chosen[0].experiment = "sweep-literal-a1.0-p0.9".into();
        let (plan, _) = named_plan("full", None).unwrap();
        let err = check_rows(&plan, &choice, "mine.toml")
            .unwrap_err()
            .to_string();
        for part in [
            "configs/dqn/dqn-heuristic-tuned.toml",
            "heuristic.alpha0 is 0.3, the sweep chose 1.0",
            "mine.toml",
        ] {
            assert!(err.contains(part), "{err}");
        }
        let bad = RECORDED.replace("sweep-hurl-l0.98", "dqn");
        let err = SweepChoice::from_toml(&bad, RECORDED_PATH)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(RECORDED_PATH) && err.contains("\"dqn\""),
            "{err}"
        );
    }
}
