//! What the reproduction trains: every experiment of the paper (which preset
//! makes which row or curve) and the budget presets (`configs/reproduce/`).

use lunarlab_train::{resolve, Overrides, Protocol, RunConfig, TrainError};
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
    /// Whether it trains the paper's protocol (`false`: only its
    /// `[lunarlab]` table, as the sweep preset; the keys below but
    /// `eval_episodes` are then left out).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub paper: bool,
    /// Training seeds per experiment (0..seeds).
    #[serde(default)]
    pub seeds: u64,
    /// Held-out evaluation episodes per seed.
    pub eval_episodes: usize,
    /// `--set` overrides for every tile-coded agent.
    #[serde(default)]
    pub tabular_sets: Vec<String>,
    /// `--set` overrides for every deep agent at batch 64.
    #[serde(default)]
    pub deep_sets: Vec<String>,
    /// Training seeds of Figure 2's runs (0..figure2_seeds).
    #[serde(default)]
    pub figure2_seeds: u64,
    /// `--set` overrides for Figure 2's runs.
    #[serde(default)]
    pub figure2_sets: Vec<String>,
    /// The experiments of lunarlab's protocol, if the preset plans them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lunarlab: Option<LunarlabPlan>,
}

/// How much of lunarlab's protocol a preset trains (its `[lunarlab]`
/// table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LunarlabPlan {
    /// Training seeds of each row (0..seeds; 0 trains no row, as the sweep
    /// preset).
    pub seeds: u64,
    /// Training seeds of the rows the heuristic verdicts compare (0..verdict_seeds).
    pub verdict_seeds: u64,
    /// Training seeds of each heuristic-sweep configuration, from
    /// [`SWEEP_SEED_BASE`], apart from the rows' seeds; 0 trains no sweep,
    /// and the swept rows' constants are the recorded choice of the sweep
    /// preset ([`crate::sweep::RECORDED`]).
    #[serde(default)]
    pub sweep_seeds: u64,
    /// `--set` overrides for the tile-coded rows.
    #[serde(default)]
    pub tabular_sets: Vec<String>,
    /// `--set` overrides for the deep rows.
    #[serde(default)]
    pub deep_sets: Vec<String>,
    /// `--set` overrides for the sweep's runs.
    #[serde(default)]
    pub sweep_sets: Vec<String>,
    /// If given, only these experiments of lunarlab's part are trained (the
    /// quick preset's short form of it); every id must be one of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub only: Option<Vec<String>>,
}

impl LunarlabPlan {
    /// Whether the plan trains this experiment of lunarlab's part.
    fn trains(&self, id: &str) -> bool {
        self.only
            .as_ref()
            .is_none_or(|only| only.iter().any(|o| o == id))
    }
}

fn yes() -> bool {
    true
}

fn is_yes(value: &bool) -> bool {
    *value
}

/// The first training seed of the heuristic sweep.
pub const SWEEP_SEED_BASE: u64 = 100;

impl Plan {
    /// Parses a preset's TOML text (`origin` names it in errors) and
    /// applies `--seeds`, which replaces both seed counts.
    pub fn from_toml(text: &str, origin: &str, seeds: Option<u64>) -> Result<Plan, PaperError> {
        let mut plan: Plan = toml::from_str(text).map_err(|e| PaperError::Plan {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        if let (Some(n), true) = (seeds, plan.paper) {
            plan.seeds = n;
            plan.figure2_seeds = n;
        }
        if let (Some(n), Some(l)) = (seeds, plan.lunarlab.as_mut()) {
            // A preset of the sweep alone has its seeds replaced instead.
            if l.seeds == 0 {
                l.sweep_seeds = n;
            } else {
                l.seeds = n;
                l.verdict_seeds = l.verdict_seeds.max(n);
            }
        }
        if plan.eval_episodes == 0 || (plan.paper && (plan.seeds == 0 || plan.figure2_seeds == 0)) {
            return Err(PaperError::Plan {
                origin: origin.to_string(),
                message: "seeds, figure2_seeds and eval_episodes must be at least 1".into(),
            });
        }
        if !plan.paper && plan.lunarlab.is_none() {
            return Err(PaperError::Plan {
                origin: origin.to_string(),
                message: "paper = false needs a [lunarlab] table: the preset would train nothing"
                    .into(),
            });
        }
        if let Some(only) = plan.lunarlab.as_ref().and_then(|l| l.only.as_ref()) {
            let ours = |id: &str| {
                EXPERIMENTS
                    .iter()
                    .any(|e| e.id == id && e.stage.part() == Protocol::Lunarlab)
            };
            if let Some(bad) = only.iter().find(|id| !ours(id)) {
                return Err(PaperError::Plan {
                    origin: origin.to_string(),
                    message: format!(
                        "[lunarlab] only: {bad:?} is not an experiment of lunarlab's protocol"
                    ),
                });
            }
        }
        if let Some(l) = &plan.lunarlab {
            if (l.seeds == 0 && l.sweep_seeds == 0) || l.verdict_seeds < l.seeds {
                return Err(PaperError::Plan {
                    origin: origin.to_string(),
                    message: format!(
                        "[lunarlab]: seeds = {} and sweep_seeds = {}: one of them must be at least 1, \
                         and verdict_seeds ({}) at least seeds",
                        l.seeds, l.sweep_seeds, l.verdict_seeds
                    ),
                });
            }
        }
        Ok(plan)
    }

    /// The `--set` overrides of a stage's experiments.
    pub fn sets(&self, stage: Stage) -> &[String] {
        let lunarlab = self.lunarlab.as_ref();
        let none: &[String] = &[];
        match stage {
            Stage::Tabular => &self.tabular_sets,
            Stage::Deep => &self.deep_sets,
            Stage::Figure2 => &self.figure2_sets,
            Stage::LunarlabTabular => lunarlab.map_or(none, |l| &l.tabular_sets),
            Stage::Sweep => lunarlab.map_or(none, |l| &l.sweep_sets),
            Stage::LunarlabDeep => lunarlab.map_or(none, |l| &l.deep_sets),
            Stage::Ablation => &self.deep_sets,
        }
    }

    /// The training seeds of an experiment (none for one the plan leaves out).
    pub fn seeds_of(&self, experiment: &Experiment) -> Vec<u64> {
        let lunarlab = self.lunarlab.as_ref();
        if experiment.stage.part() == Protocol::Lunarlab
            && lunarlab.is_some_and(|l| !l.trains(experiment.id))
        {
            return Vec::new();
        }
        match experiment.stage {
            Stage::Figure2 | Stage::Tabular | Stage::Deep if !self.paper => Vec::new(),
            Stage::Figure2 => (0..self.figure2_seeds).collect(),
            Stage::Tabular | Stage::Deep => (0..self.seeds).collect(),
            Stage::Sweep => {
                let n = lunarlab.map_or(0, |l| l.sweep_seeds);
                (SWEEP_SEED_BASE..SWEEP_SEED_BASE + n).collect()
            }
            Stage::LunarlabTabular | Stage::LunarlabDeep | Stage::Ablation => {
                let n = lunarlab.map_or(0, |l| {
                    if experiment.verdict {
                        l.verdict_seeds
                    } else {
                        l.seeds
                    }
                });
                (0..n).collect()
            }
        }
    }

    /// The protocols the preset plans.
    pub fn protocols(&self) -> Vec<Protocol> {
        let mut protocols = Vec::new();
        if self.paper {
            protocols.push(Protocol::Paper);
        }
        if self.lunarlab.is_some() {
            protocols.push(Protocol::Lunarlab);
        }
        protocols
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
    /// lunarlab's protocol: Table 1's tile-coded rows, best-validated.
    LunarlabTabular,
    /// lunarlab's protocol: the heuristic's constants swept, judged on
    /// validation episodes only.
    Sweep,
    /// lunarlab's protocol: the deep rows, the ablations and the verdicts.
    LunarlabDeep,
    /// The ablation's runs under the paper's protocol with one of lunarlab's
    /// changes (they belong to lunarlab's part of the report).
    Ablation,
}

impl Stage {
    /// Its name in progress lines and timings.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Tabular => "tile-coded agents",
            Stage::Deep => "deep agents (batch 64)",
            Stage::Figure2 => "Figure 2 (batch 1024)",
            Stage::LunarlabTabular => "lunarlab protocol: tile-coded agents",
            Stage::Sweep => "lunarlab protocol: heuristic sweep",
            Stage::LunarlabDeep => "lunarlab protocol: deep agents",
            Stage::Ablation => "lunarlab protocol: ablation under the paper's stop",
        }
    }

    /// Every stage, in the order they train (the sweep before the rows
    /// whose constants it chose).
    pub const ALL: [Stage; 7] = [
        Stage::Tabular,
        Stage::Deep,
        Stage::Figure2,
        Stage::LunarlabTabular,
        Stage::Sweep,
        Stage::LunarlabDeep,
        Stage::Ablation,
    ];

    /// The protocol its experiments train with.
    pub fn protocol(self) -> Protocol {
        match self {
            Stage::Tabular | Stage::Deep | Stage::Figure2 | Stage::Ablation => Protocol::Paper,
            _ => Protocol::Lunarlab,
        }
    }

    /// The protocol whose part of the report it belongs to (it is trained
    /// when that protocol is).
    pub fn part(self) -> Protocol {
        match self {
            Stage::Tabular | Stage::Deep | Stage::Figure2 => Protocol::Paper,
            _ => Protocol::Lunarlab,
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
    /// `--set` overrides of its own, after the plan's.
    pub sets: &'static [&'static str],
    /// Trained on the verdict seeds (lunarlab's rows the heuristic verdicts
    /// compare).
    pub verdict: bool,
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
        sets: &[],
        verdict: false,
    }
}

/// An experiment with overrides of its own.
const fn with_sets(e: Experiment, sets: &'static [&'static str]) -> Experiment {
    Experiment { sets, ..e }
}

/// An experiment trained on the verdict seeds.
const fn verdict(e: Experiment) -> Experiment {
    Experiment { verdict: true, ..e }
}

/// The sweep's normalised vanishing heuristic: `alpha0` is the penalty per
/// step at spawn, and terminal transitions are left unbiased.
macro_rules! sweep {
    ($id:literal, $label:literal, [$($set:literal),*]) => {
        with_sets(
            experiment($id, $label, "dqn-heuristic", None, Stage::Sweep),
            &["heuristic.alpha_per_spawn_step=true", "heuristic.bias_terminal=false", $($set),*],
        )
    };
}

/// Everything the reproduction trains. The epsilon table evaluates
/// `table1-q-learning` again, so it needs no runs of its own.
pub const EXPERIMENTS: [Experiment; 62] = [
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
    experiment(
        "double-dqn-paper",
        "Double DQN (the paper's Algorithm 2)",
        "double-dqn-paper",
        None,
        Stage::Deep,
    ),
    with_sets(
        experiment(
            "dqn-replay-1e5",
            "DQN, buffer 10^5",
            "dqn",
            None,
            Stage::Ablation,
        ),
        &["replay_capacity=100000"],
    ),
    with_sets(
        experiment(
            "dqn-heuristic-replay-1e5",
            "DQN+Heuristic, buffer 10^5",
            "dqn-heuristic",
            None,
            Stage::Ablation,
        ),
        &["replay_capacity=100000"],
    ),
    experiment(
        "lunarlab-q-learning",
        "Q Learning",
        "table1-q-learning",
        None,
        Stage::LunarlabTabular,
    ),
    experiment(
        "lunarlab-sarsa",
        "SARSA",
        "table1-sarsa",
        None,
        Stage::LunarlabTabular,
    ),
    experiment(
        "lunarlab-monte-carlo",
        "Monte Carlo",
        "table1-monte-carlo",
        None,
        Stage::LunarlabTabular,
    ),
    experiment("sweep-off", "no heuristic", "dqn", None, Stage::Sweep),
    experiment(
        "sweep-paper-literal",
        "paper-literal (k1 = 1, k2 = 0.1, alpha0 = 100, p = 0.9)",
        "dqn-heuristic",
        None,
        Stage::Sweep,
    ),
    sweep!(
        "sweep-literal-a0.3-p0.9",
        "literal k, alpha0 0.3, p 0.9",
        ["heuristic.alpha0=0.3", "heuristic.decay=0.9"]
    ),
    sweep!(
        "sweep-literal-a0.3-p0.97",
        "literal k, alpha0 0.3, p 0.97",
        ["heuristic.alpha0=0.3", "heuristic.decay=0.97"]
    ),
    sweep!(
        "sweep-literal-a1.0-p0.9",
        "literal k, alpha0 1, p 0.9",
        ["heuristic.alpha0=1.0", "heuristic.decay=0.9"]
    ),
    sweep!(
        "sweep-literal-a1.0-p0.97",
        "literal k, alpha0 1, p 0.97",
        ["heuristic.alpha0=1.0", "heuristic.decay=0.97"]
    ),
    sweep!(
        "sweep-literal-a3.0-p0.9",
        "literal k, alpha0 3, p 0.9",
        ["heuristic.alpha0=3.0", "heuristic.decay=0.9"]
    ),
    sweep!(
        "sweep-literal-a3.0-p0.97",
        "literal k, alpha0 3, p 0.97",
        ["heuristic.alpha0=3.0", "heuristic.decay=0.97"]
    ),
    sweep!(
        "sweep-inequality-a0.3-p0.9",
        "k1 << k2, alpha0 0.3, p 0.9",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=0.3",
            "heuristic.decay=0.9"
        ]
    ),
    sweep!(
        "sweep-inequality-a0.3-p0.97",
        "k1 << k2, alpha0 0.3, p 0.97",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=0.3",
            "heuristic.decay=0.97"
        ]
    ),
    sweep!(
        "sweep-inequality-a1.0-p0.9",
        "k1 << k2, alpha0 1, p 0.9",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=1.0",
            "heuristic.decay=0.9"
        ]
    ),
    sweep!(
        "sweep-inequality-a1.0-p0.97",
        "k1 << k2, alpha0 1, p 0.97",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=1.0",
            "heuristic.decay=0.97"
        ]
    ),
    sweep!(
        "sweep-inequality-a3.0-p0.9",
        "k1 << k2, alpha0 3, p 0.9",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=3.0",
            "heuristic.decay=0.9"
        ]
    ),
    sweep!(
        "sweep-inequality-a3.0-p0.97",
        "k1 << k2, alpha0 3, p 0.97",
        [
            "heuristic.k1=0.1",
            "heuristic.k2=1.0",
            "heuristic.alpha0=3.0",
            "heuristic.decay=0.97"
        ]
    ),
    with_sets(
        experiment(
            "sweep-terminal-biased",
            "check: the chosen constants with terminal transitions biased",
            "dqn-heuristic-tuned",
            None,
            Stage::Sweep,
        ),
        &["heuristic.bias_terminal=true"],
    ),
    with_sets(
        experiment(
            "sweep-hurl-l0.9",
            "HuRL, lambda0 0.9",
            "dqn-heuristic",
            Some("hurl"),
            Stage::Sweep,
        ),
        &["heuristic.lambda0=0.9", "heuristic.decay=0.97"],
    ),
    with_sets(
        experiment(
            "sweep-hurl-l0.95",
            "HuRL, lambda0 0.95",
            "dqn-heuristic",
            Some("hurl"),
            Stage::Sweep,
        ),
        &["heuristic.lambda0=0.95", "heuristic.decay=0.97"],
    ),
    with_sets(
        experiment(
            "sweep-hurl-l0.98",
            "HuRL, lambda0 0.98",
            "dqn-heuristic",
            Some("hurl"),
            Stage::Sweep,
        ),
        &["heuristic.lambda0=0.98", "heuristic.decay=0.97"],
    ),
    verdict(experiment(
        "lunarlab-dqn",
        "DQN",
        "dqn",
        None,
        Stage::LunarlabDeep,
    )),
    experiment(
        "lunarlab-dqn-heuristic",
        "DQN+Heuristic (paper-literal)",
        "dqn-heuristic",
        None,
        Stage::LunarlabDeep,
    ),
    verdict(experiment(
        "lunarlab-dqn-heuristic-tuned",
        "DQN+Heuristic (swept)",
        "dqn-heuristic-tuned",
        None,
        Stage::LunarlabDeep,
    )),
    experiment(
        "lunarlab-double-dqn",
        "Double DQN",
        "double-dqn",
        None,
        Stage::LunarlabDeep,
    ),
    experiment(
        "lunarlab-double-dqn-paper",
        "Double DQN (the paper's Algorithm 2)",
        "double-dqn-paper",
        None,
        Stage::LunarlabDeep,
    ),
    with_sets(
        experiment(
            "lunarlab-double-dqn-heuristic-tuned",
            "Double DQN+Heuristic (swept)",
            "dqn-heuristic-tuned",
            None,
            Stage::LunarlabDeep,
        ),
        &["algorithm=double-dqn"],
    ),
    experiment(
        "lunarlab-clipped-dqn",
        "Clipped DQN",
        "clipped-dqn",
        None,
        Stage::LunarlabDeep,
    ),
    with_sets(
        experiment(
            "lunarlab-clipped-dqn-heuristic-tuned",
            "Clipped DQN+Heuristic (swept)",
            "dqn-heuristic-tuned",
            None,
            Stage::LunarlabDeep,
        ),
        &["algorithm=clipped-dqn"],
    ),
    experiment(
        "lunarlab-dqn-potential",
        "DQN+Potential",
        "dqn-heuristic",
        Some("potential"),
        Stage::LunarlabDeep,
    ),
    verdict(experiment(
        "lunarlab-dqn-hurl",
        "DQN+HuRL",
        "dqn-hurl",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-strong",
        "Strong DQN (Algorithm 2, 3-step, dueling, prioritized)",
        "dqn-strong",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-demos",
        "DQN+demonstrations",
        "dqn-demos",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-guided-explore",
        "DQN+guided exploration",
        "dqn-guided-explore",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-jumpstart",
        "DQN+jump-start",
        "dqn-jumpstart",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-guided",
        "Strong DQN+demonstrations (dqn-guided)",
        "dqn-guided",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-strong-guided-explore",
        "Strong DQN+guided exploration",
        "dqn-strong-guided-explore",
        None,
        Stage::LunarlabDeep,
    )),
    verdict(experiment(
        "lunarlab-dqn-strong-jumpstart",
        "Strong DQN+jump-start",
        "dqn-strong-jumpstart",
        None,
        Stage::LunarlabDeep,
    )),
    with_sets(
        experiment(
            "lunarlab-dqn-replay-1e4",
            "DQN, buffer 10^4",
            "dqn",
            None,
            Stage::LunarlabDeep,
        ),
        &["replay_capacity=10000"],
    ),
    with_sets(
        experiment(
            "lunarlab-dqn-heuristic-replay-1e4",
            "DQN+Heuristic, buffer 10^4",
            "dqn-heuristic",
            None,
            Stage::LunarlabDeep,
        ),
        &["replay_capacity=10000"],
    ),
];

/// The configuration an experiment trains under a plan: its preset, under
/// its stage's protocol, with the plan's overrides and then its own.
pub fn config_of(plan: &Plan, e: &Experiment) -> Result<RunConfig, TrainError> {
    let sets: Vec<String> = plan
        .sets(e.stage)
        .iter()
        .cloned()
        .chain(e.sets.iter().map(|s| s.to_string()))
        .collect();
    resolve(&Overrides {
        preset: Some(e.preset),
        heuristic: e.heuristic,
        protocol: e.stage.protocol(),
        sets: &sets,
        ..Overrides::default()
    })
}

/// The experiment with this id.
pub fn experiment_by_id(id: &str) -> &'static Experiment {
    EXPERIMENTS
        .iter()
        .find(|e| e.id == id)
        .unwrap_or_else(|| panic!("no experiment {id:?}"))
}
