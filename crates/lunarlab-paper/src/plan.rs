//! What the reproduction trains: every experiment of the paper (which preset
//! makes which row or curve) and the budget presets (`configs/reproduce/`).

use lunarlab_env::seeds::SWEEP_SEED_BASE;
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
    /// Training seeds of each row of "Learning to land in few steps"
    /// (0..efficient_seeds; 0, the default, trains none of them: its rows
    /// are the efficient preset's).
    #[serde(default)]
    pub efficient_seeds: u64,
    /// `--set` overrides for those rows: their shared budget and check
    /// schedule, so that the baselines are checked as often as the new
    /// presets.
    #[serde(default)]
    pub efficient_sets: Vec<String>,
    /// Training seeds of each row of "Continuous control" (0..continuous_seeds;
    /// 0, the default, trains none of them; left out of a plan's text
    /// then, as before these rows existed).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub continuous_seeds: u64,
    /// `--set` overrides for those rows (a shorter budget in quick).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub continuous_sets: Vec<String>,
    /// If given, only these experiments of lunarlab's part are trained (the
    /// quick preset's short form of it); every id must be one of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub only: Option<Vec<String>>,
    /// Experiments of lunarlab's part this plan leaves to a preset of their
    /// own (the full preset's guidance rows: the guide preset); every id
    /// must be one of them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skip: Vec<String>,
}

impl LunarlabPlan {
    /// Whether the plan trains this experiment of lunarlab's part.
    fn trains(&self, id: &str) -> bool {
        self.only
            .as_ref()
            .is_none_or(|only| only.iter().any(|o| o == id))
            && !self.skip.iter().any(|s| s == id)
    }
}

fn yes() -> bool {
    true
}

fn is_yes(value: &bool) -> bool {
    *value
}

fn is_zero(value: &u64) -> bool {
    *value == 0
}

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
                if l.sweep_seeds > 0 {
                    l.sweep_seeds = n;
                }
            } else {
                l.seeds = n;
                l.verdict_seeds = l.verdict_seeds.max(n);
            }
            if l.efficient_seeds > 0 {
                l.efficient_seeds = n;
            }
            if l.continuous_seeds > 0 {
                l.continuous_seeds = n;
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
        if let Some(l) = plan.lunarlab.as_ref() {
            let ours = |id: &str| {
                EXPERIMENTS
                    .iter()
                    .any(|e| e.id == id && e.stage.part() == Protocol::Lunarlab)
            };
            let named = [
                ("only", l.only.as_deref().unwrap_or_default()),
                ("skip", &l.skip),
            ];
            for (key, ids) in named {
                if let Some(bad) = ids.iter().find(|id| !ours(id)) {
                    return Err(PaperError::Plan {
                        origin: origin.to_string(),
                        message: format!(
                            "[lunarlab] {key}: {bad:?} is not an experiment of lunarlab's protocol"
                        ),
                    });
                }
            }
        }
        if let Some(l) = &plan.lunarlab {
            let trains = [
                l.seeds,
                l.sweep_seeds,
                l.efficient_seeds,
                l.continuous_seeds,
            ];
            if trains.iter().all(|&n| n == 0) || l.verdict_seeds < l.seeds {
                return Err(PaperError::Plan {
                    origin: origin.to_string(),
                    message: format!(
                        "[lunarlab]: seeds = {}, sweep_seeds = {}, efficient_seeds = {} and continuous_seeds = {}: \
                         one of them must be at least 1, and verdict_seeds ({}) at least seeds",
                        l.seeds, l.sweep_seeds, l.efficient_seeds, l.continuous_seeds, l.verdict_seeds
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
            Stage::Efficient => lunarlab.map_or(none, |l| &l.efficient_sets),
            Stage::Continuous => lunarlab.map_or(none, |l| &l.continuous_sets),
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
            Stage::Efficient => (0..lunarlab.map_or(0, |l| l.efficient_seeds)).collect(),
            Stage::Continuous => (0..lunarlab.map_or(0, |l| l.continuous_seeds)).collect(),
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
    /// Tile-coded agents: Table 1 rows 1-3, the tile-coding and epsilon
    /// tables, first-visit Monte Carlo and the heuristic on the three.
    Tabular,
    /// Deep agents at batch 64: Table 1 rows 4-9, Figure 1, the
    /// potential-based rows beyond the paper, and DQN at batch 128 and at
    /// the ends of the paper's learning-rate range.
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
    /// lunarlab's protocol: learning to land in few env steps, the
    /// data-efficient presets against their baselines checked as often.
    Efficient,
    /// lunarlab's protocol: SAC and TD3 on continuous actions, and SAC
    /// guided by the continuous controller.
    Continuous,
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
            Stage::Efficient => "lunarlab protocol: learning to land in few steps",
            Stage::Continuous => "lunarlab protocol: continuous control",
            Stage::Ablation => "lunarlab protocol: ablation under the paper's stop",
        }
    }

    /// Every stage, in the order they train (the sweep before the rows
    /// whose constants it chose).
    pub const ALL: [Stage; 9] = [
        Stage::Tabular,
        Stage::Deep,
        Stage::Figure2,
        Stage::LunarlabTabular,
        Stage::Sweep,
        Stage::LunarlabDeep,
        Stage::Efficient,
        Stage::Continuous,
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

/// A row of [`EXPERIMENTS`]: the preset it trains, its label and its
/// stage. Its id is the preset's name unless [`Experiment::named`] gives
/// another.
const fn row(preset: &'static str, label: &'static str, stage: Stage) -> Experiment {
    Experiment {
        id: preset,
        label,
        preset,
        heuristic: None,
        stage,
        sets: &[],
        verdict: false,
    }
}

/// A row of the paper's tile-coded stage ([`Stage::Tabular`]).
const fn tabular(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Tabular)
}

/// A row of the paper's deep stage ([`Stage::Deep`]).
const fn deep(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Deep)
}

/// A run of Figure 2 ([`Stage::Figure2`]).
const fn figure_2(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Figure2)
}

/// An ablation run under the paper's stop ([`Stage::Ablation`]).
const fn ablation(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Ablation)
}

/// A tile-coded row of lunarlab's protocol ([`Stage::LunarlabTabular`]).
const fn lunarlab_tabular(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::LunarlabTabular)
}

/// A row of "Learning to land in few steps" ([`Stage::Efficient`]).
const fn efficient(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Efficient)
}

/// A row of "Continuous control" ([`Stage::Continuous`]).
const fn continuous(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Continuous)
}

/// A configuration of the heuristic sweep ([`Stage::Sweep`]).
const fn sweep_run(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::Sweep)
}

/// A deep row of lunarlab's protocol ([`Stage::LunarlabDeep`]).
const fn lunarlab_deep(preset: &'static str, label: &'static str) -> Experiment {
    row(preset, label, Stage::LunarlabDeep)
}

impl Experiment {
    /// The experiment under an id of its own (its preset trained again, or
    /// with changes).
    const fn named(self, id: &'static str) -> Experiment {
        Experiment { id, ..self }
    }

    /// The experiment with a `--heuristic` override.
    const fn with_heuristic(self, heuristic: &'static str) -> Experiment {
        Experiment {
            heuristic: Some(heuristic),
            ..self
        }
    }

    /// The experiment with overrides of its own.
    const fn with_sets(self, sets: &'static [&'static str]) -> Experiment {
        Experiment { sets, ..self }
    }

    /// The experiment trained on the verdict seeds.
    const fn on_verdict_seeds(self) -> Experiment {
        Experiment {
            verdict: true,
            ..self
        }
    }
}

/// One configuration of the heuristic sweep: the sweep's normalised
/// vanishing heuristic (`alpha0` the penalty per step at spawn, terminal
/// transitions left unbiased) at `alpha0 = $a` and decay `p = $p`, its `k`
/// the paper's (`literal`) or with `k1 << k2` (`inequality`); its id is
/// `sweep-FORM-aA-pP`.
macro_rules! sweep {
    (literal, $a:literal, $p:literal, $label:literal) => {
        sweep!(@row literal, $a, $p, $label, [])
    };
    (inequality, $a:literal, $p:literal, $label:literal) => {
        sweep!(@row inequality, $a, $p, $label, ["heuristic.k1=0.1", "heuristic.k2=1.0"])
    };
    (@row $form:ident, $a:literal, $p:literal, $label:literal, [$($k:literal),*]) => {
        sweep_run("dqn-heuristic", $label)
            .named(concat!("sweep-", stringify!($form), "-a", $a, "-p", $p))
            .with_sets(&[
                "heuristic.alpha_per_spawn_step=true",
                "heuristic.bias_terminal=false",
                $($k,)*
                concat!("heuristic.alpha0=", $a),
                concat!("heuristic.decay=", $p),
            ])
    };
}

/// Everything the reproduction trains, in the order it trains and reports
/// them. The epsilon table evaluates `table1-q-learning` again, so it needs
/// no runs of its own.
pub const EXPERIMENTS: [Experiment; 77] = [
    tabular("table1-q-learning", "Q Learning"),
    tabular("table1-sarsa", "SARSA"),
    tabular("table1-monte-carlo", "Monte Carlo"),
    tabular("tiles-t2-res1", "T=2, res1"),
    tabular("tiles-t2-res2", "T=2, res2"),
    tabular("tiles-t2-res3", "T=2, res3"),
    tabular("tiles-t4-res2", "T=4, res2"),
    tabular("tiles-t8-res2", "T=8, res2"),
    tabular("table1-monte-carlo", "Monte Carlo (first visit)")
        .named("mc-first-visit")
        .with_sets(&["algorithm=mc-first-visit"]),
    tabular("table1-q-learning", "Q Learning+Heuristic")
        .named("q-learning-heuristic")
        .with_heuristic("vanishing"),
    tabular("table1-sarsa", "SARSA+Heuristic")
        .named("sarsa-heuristic")
        .with_heuristic("vanishing"),
    tabular("table1-monte-carlo", "Monte Carlo+Heuristic")
        .named("monte-carlo-heuristic")
        .with_heuristic("vanishing"),
    deep("dqn", "DQN"),
    deep("dqn-heuristic", "DQN+Heuristic"),
    deep("double-dqn", "Double DQN"),
    deep("double-dqn-heuristic", "Double DQN+Heuristic"),
    deep("clipped-dqn", "Clipped DQN"),
    deep("clipped-dqn-heuristic", "Clipped DQN+Heuristic"),
    deep("dqn", "DQN, batch 128")
        .named("dqn-batch-128")
        .with_sets(&["batch_size=128"]),
    deep("dqn", "DQN, learning rate 10^-4")
        .named("dqn-lr-1e-4")
        .with_sets(&["learning_rate=1e-4"]),
    deep("dqn", "DQN, learning rate 10^-3")
        .named("dqn-lr-1e-3")
        .with_sets(&["learning_rate=1e-3"]),
    deep("dqn-heuristic", "DQN+Potential")
        .named("dqn-potential")
        .with_heuristic("potential"),
    deep("double-dqn-heuristic", "Double DQN+Potential")
        .named("double-dqn-potential")
        .with_heuristic("potential"),
    deep("clipped-dqn-heuristic", "Clipped DQN+Potential")
        .named("clipped-dqn-potential")
        .with_heuristic("potential"),
    figure_2("fig2-dqn-b1024", "DQN, batch 1024"),
    figure_2("fig2-dqn-heuristic-b1024", "DQN+Heuristic, batch 1024"),
    deep("double-dqn-paper", "Double DQN (the paper's Algorithm 2)"),
    ablation("dqn", "DQN, buffer 10^5")
        .named("dqn-replay-1e5")
        .with_sets(&["replay_capacity=100000"]),
    ablation("dqn-heuristic", "DQN+Heuristic, buffer 10^5")
        .named("dqn-heuristic-replay-1e5")
        .with_sets(&["replay_capacity=100000"]),
    lunarlab_tabular("table1-q-learning", "Q Learning").named("lunarlab-q-learning"),
    lunarlab_tabular("table1-sarsa", "SARSA").named("lunarlab-sarsa"),
    lunarlab_tabular("table1-monte-carlo", "Monte Carlo").named("lunarlab-monte-carlo"),
    sweep_run("dqn", "no heuristic").named("sweep-off"),
    sweep_run(
        "dqn-heuristic",
        "paper-literal (k1 = 1, k2 = 0.1, alpha0 = 100, p = 0.9)",
    )
    .named("sweep-paper-literal"),
    sweep!(literal, "0.3", "0.9", "literal k, alpha0 0.3, p 0.9"),
    sweep!(literal, "0.3", "0.97", "literal k, alpha0 0.3, p 0.97"),
    sweep!(literal, "1.0", "0.9", "literal k, alpha0 1, p 0.9"),
    sweep!(literal, "1.0", "0.97", "literal k, alpha0 1, p 0.97"),
    sweep!(literal, "3.0", "0.9", "literal k, alpha0 3, p 0.9"),
    sweep!(literal, "3.0", "0.97", "literal k, alpha0 3, p 0.97"),
    sweep!(inequality, "0.3", "0.9", "k1 << k2, alpha0 0.3, p 0.9"),
    sweep!(inequality, "0.3", "0.97", "k1 << k2, alpha0 0.3, p 0.97"),
    sweep!(inequality, "1.0", "0.9", "k1 << k2, alpha0 1, p 0.9"),
    sweep!(inequality, "1.0", "0.97", "k1 << k2, alpha0 1, p 0.97"),
    sweep!(inequality, "3.0", "0.9", "k1 << k2, alpha0 3, p 0.9"),
    sweep!(inequality, "3.0", "0.97", "k1 << k2, alpha0 3, p 0.97"),
    sweep_run(
        "dqn-heuristic-tuned",
        "check: the chosen constants with terminal transitions biased",
    )
    .named("sweep-terminal-biased")
    .with_sets(&["heuristic.bias_terminal=true"]),
    sweep_run("dqn-heuristic", "HuRL, lambda0 0.9")
        .named("sweep-hurl-l0.9")
        .with_heuristic("hurl")
        .with_sets(&["heuristic.lambda0=0.9", "heuristic.decay=0.97"]),
    sweep_run("dqn-heuristic", "HuRL, lambda0 0.95")
        .named("sweep-hurl-l0.95")
        .with_heuristic("hurl")
        .with_sets(&["heuristic.lambda0=0.95", "heuristic.decay=0.97"]),
    sweep_run("dqn-heuristic", "HuRL, lambda0 0.98")
        .named("sweep-hurl-l0.98")
        .with_heuristic("hurl")
        .with_sets(&["heuristic.lambda0=0.98", "heuristic.decay=0.97"]),
    lunarlab_deep("dqn", "DQN")
        .named("lunarlab-dqn")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-heuristic", "DQN+Heuristic (paper-literal)").named("lunarlab-dqn-heuristic"),
    lunarlab_deep("dqn-heuristic-tuned", "DQN+Heuristic (swept)")
        .named("lunarlab-dqn-heuristic-tuned")
        .on_verdict_seeds(),
    lunarlab_deep("double-dqn", "Double DQN").named("lunarlab-double-dqn"),
    lunarlab_deep("double-dqn-paper", "Double DQN (the paper's Algorithm 2)")
        .named("lunarlab-double-dqn-paper"),
    lunarlab_deep("dqn-heuristic-tuned", "Double DQN+Heuristic (swept)")
        .named("lunarlab-double-dqn-heuristic-tuned")
        .with_sets(&["algorithm=double-dqn"]),
    lunarlab_deep("clipped-dqn", "Clipped DQN").named("lunarlab-clipped-dqn"),
    lunarlab_deep("dqn-heuristic-tuned", "Clipped DQN+Heuristic (swept)")
        .named("lunarlab-clipped-dqn-heuristic-tuned")
        .with_sets(&["algorithm=clipped-dqn"]),
    lunarlab_deep("dqn-heuristic", "DQN+Potential")
        .named("lunarlab-dqn-potential")
        .with_heuristic("potential"),
    lunarlab_deep("dqn-hurl", "DQN+HuRL")
        .named("lunarlab-dqn-hurl")
        .on_verdict_seeds(),
    lunarlab_deep(
        "dqn-strong",
        "Strong DQN (Algorithm 2, 3-step, dueling, prioritized)",
    )
    .named("lunarlab-dqn-strong")
    .on_verdict_seeds(),
    lunarlab_deep("dqn-demos", "DQN+demonstrations")
        .named("lunarlab-dqn-demos")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-guided-explore", "DQN+guided exploration")
        .named("lunarlab-dqn-guided-explore")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-jumpstart", "DQN+jump-start")
        .named("lunarlab-dqn-jumpstart")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-guided", "Strong DQN+demonstrations (dqn-guided)")
        .named("lunarlab-dqn-guided")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-strong-guided-explore", "Strong DQN+guided exploration")
        .named("lunarlab-dqn-strong-guided-explore")
        .on_verdict_seeds(),
    lunarlab_deep("dqn-strong-jumpstart", "Strong DQN+jump-start")
        .named("lunarlab-dqn-strong-jumpstart")
        .on_verdict_seeds(),
    efficient("dqn-strong", "dqn-strong").named("efficient-dqn-strong"),
    efficient("dqn-guided", "dqn-guided").named("efficient-dqn-guided"),
    efficient("dqn-efficient", "dqn-efficient").named("efficient-dqn-efficient"),
    efficient("dqn-guided-efficient", "dqn-guided-efficient")
        .named("efficient-dqn-guided-efficient"),
    efficient(
        "dqn-guided-efficient",
        "cloned: dqn-guided-efficient's pretraining alone",
    )
    .named("efficient-dqn-cloned")
    .with_sets(&["episodes=10"]),
    continuous("sac", "sac").named("continuous-sac"),
    continuous("td3", "td3").named("continuous-td3"),
    continuous("sac-guided", "sac-guided").named("continuous-sac-guided"),
    lunarlab_deep("dqn", "DQN, buffer 10^4")
        .named("lunarlab-dqn-replay-1e4")
        .with_sets(&["replay_capacity=10000"]),
    lunarlab_deep("dqn-heuristic", "DQN+Heuristic, buffer 10^4")
        .named("lunarlab-dqn-heuristic-replay-1e4")
        .with_sets(&["replay_capacity=10000"]),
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

#[cfg(test)]
mod tests {
    use super::{
        config_of, experiment_by_id, named_plan, Plan, Protocol, Stage, EXPERIMENTS,
        REPRODUCE_PRESETS,
    };

    #[test]
    fn every_reproduce_preset_is_a_valid_plan_of_valid_configs() {
        assert!(REPRODUCE_PRESETS.len() >= 3);
        for (name, _) in REPRODUCE_PRESETS {
            let (plan, _) = named_plan(name, None).unwrap();
            for e in &EXPERIMENTS {
                config_of(&plan, e).unwrap_or_else(|err| panic!("{name}: {}: {err}", e.id));
            }
        }
        let (plan, _) = named_plan("full", Some(3)).unwrap();
        assert_eq!((plan.seeds, plan.figure2_seeds), (3, 3));
        let err = named_plan("nope", None).unwrap_err().to_string();
        assert!(err.contains("nope") && err.contains("quick"), "{err}");
    }

    #[test]
    fn the_quick_preset_trains_only_the_lunarlab_rows_it_names() {
        let (plan, _) = named_plan("quick", None).unwrap();
        let only = plan.lunarlab.as_ref().unwrap().only.clone().unwrap();
        for e in &EXPERIMENTS {
            let trained = !plan.seeds_of(e).is_empty();
            let expected = e.stage.part() == Protocol::Paper || only.iter().any(|id| id == e.id);
            assert_eq!(trained, expected, "{}", e.id);
        }
        let text =
            "seeds = 1\neval_episodes = 1\ntabular_sets = []\ndeep_sets = []\nfigure2_seeds = 1\n\
                    figure2_sets = []\n[lunarlab]\nseeds = 1\nverdict_seeds = 1\nsweep_seeds = 1\n\
                    tabular_sets = []\ndeep_sets = []\nsweep_sets = []\nonly = [\"lunarlab-nope\"]";
        let err = Plan::from_toml(text, "z.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("z.toml") && err.contains("lunarlab-nope"),
            "{err}"
        );
    }

    #[test]
    fn the_sweep_is_a_preset_of_its_own_and_full_trains_none_of_it() {
        let (sweep, _) = named_plan("sweep", None).unwrap();
        assert_eq!(sweep.protocols(), vec![Protocol::Lunarlab]);
        for e in &EXPERIMENTS {
            let seeds = sweep.seeds_of(e);
            if e.stage == Stage::Sweep {
                assert_eq!(seeds, vec![100, 101, 102], "{}", e.id);
            } else {
                assert!(seeds.is_empty(), "{}", e.id);
            }
        }
        // --seeds replaces the seeds of what it trains: the sweep's.
        let (fewer, _) = named_plan("sweep", Some(1)).unwrap();
        let e = experiment_by_id("sweep-off");
        assert_eq!(fewer.seeds_of(e), vec![100]);
        let (full, _) = named_plan("full", None).unwrap();
        let swept = experiment_by_id("lunarlab-dqn-heuristic-tuned");
        assert_eq!(full.seeds_of(swept).len(), 10);
        for e in EXPERIMENTS.iter().filter(|e| e.stage == Stage::Sweep) {
            assert!(full.seeds_of(e).is_empty(), "{}", e.id);
        }
        let err = Plan::from_toml("paper = false\neval_episodes = 1", "s.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("s.toml") && err.contains("[lunarlab]"),
            "{err}"
        );
    }

    #[test]
    fn the_guidance_rows_are_a_preset_of_their_own_and_full_trains_none_of_them() {
        let guided = [
            "lunarlab-dqn-demos",
            "lunarlab-dqn-guided-explore",
            "lunarlab-dqn-jumpstart",
            "lunarlab-dqn-guided",
            "lunarlab-dqn-strong-guided-explore",
            "lunarlab-dqn-strong-jumpstart",
        ];
        let (guide, _) = named_plan("guide", None).unwrap();
        let (full, _) = named_plan("full", None).unwrap();
        assert_eq!(guide.protocols(), vec![Protocol::Lunarlab]);
        for e in &EXPERIMENTS {
            let section =
                guided.contains(&e.id) || ["lunarlab-dqn", "lunarlab-dqn-strong"].contains(&e.id);
            let seeds = guide.seeds_of(e);
            if section {
                assert_eq!(seeds, (0..10).collect::<Vec<u64>>(), "{}", e.id);
                assert_eq!(
                    config_of(&guide, e).unwrap(),
                    config_of(&full, e).unwrap(),
                    "{}",
                    e.id
                );
            } else {
                assert!(seeds.is_empty(), "{}", e.id);
            }
            let in_full = !full.seeds_of(e).is_empty();
            if guided.contains(&e.id) {
                assert!(!in_full, "{}", e.id);
            }
        }
        assert_eq!(
            full.seeds_of(experiment_by_id("lunarlab-dqn-strong")).len(),
            10
        );
        let text = "paper = false\neval_episodes = 1\n[lunarlab]\nseeds = 1\nverdict_seeds = 1\nskip = [\"dqn\"]";
        let err = Plan::from_toml(text, "g.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("g.toml") && err.contains("skip") && err.contains("\"dqn\""),
            "{err}"
        );
    }

    #[test]
    fn the_continuous_rows_are_a_preset_of_their_own_on_their_presets_budgets() {
        let (continuous, _) = named_plan("continuous", None).unwrap();
        let (full, _) = named_plan("full", None).unwrap();
        let budgets = [
            ("continuous-sac", 500_000),
            ("continuous-td3", 300_000),
            ("continuous-sac-guided", 300_000),
        ];
        for e in &EXPERIMENTS {
            let seeds = continuous.seeds_of(e);
            match budgets.iter().find(|(id, _)| *id == e.id) {
                Some(&(_, budget)) => {
                    assert_eq!(e.stage, Stage::Continuous);
                    assert_eq!(seeds, (0..10).collect::<Vec<u64>>(), "{}", e.id);
                    assert!(full.seeds_of(e).is_empty(), "{}", e.id);
                    let config = config_of(&continuous, e).unwrap();
                    assert_eq!(config.stop.env_steps, budget, "{}", e.id);
                    assert_eq!(config.validation.every_steps, 2500, "{}", e.id);
                }
                None => assert!(seeds.is_empty(), "{}", e.id),
            }
        }
        // --seeds replaces its seeds; quick trains the guided row alone, short.
        let (fewer, _) = named_plan("continuous", Some(3)).unwrap();
        let guided = experiment_by_id("continuous-sac-guided");
        assert_eq!(fewer.seeds_of(guided), vec![0, 1, 2]);
        let (quick, _) = named_plan("quick", None).unwrap();
        assert_eq!(quick.seeds_of(guided), vec![0]);
        assert_eq!(config_of(&quick, guided).unwrap().stop.env_steps, 5_000);
        assert!(quick
            .seeds_of(experiment_by_id("continuous-sac"))
            .is_empty());
    }

    #[test]
    fn the_few_steps_rows_are_a_preset_of_their_own_checked_as_the_presets_say() {
        let (efficient, _) = named_plan("efficient", None).unwrap();
        assert_eq!(efficient.protocols(), vec![Protocol::Lunarlab]);
        let (full, _) = named_plan("full", None).unwrap();
        for e in &EXPERIMENTS {
            let seeds = efficient.seeds_of(e);
            if e.stage == Stage::Efficient {
                assert_eq!(seeds, (0..10).collect::<Vec<u64>>(), "{}", e.id);
                assert!(full.seeds_of(e).is_empty(), "{}", e.id);
                let config = config_of(&efficient, e).unwrap();
                assert_eq!(config.stop.env_steps, 300_000, "{}", e.id);
                assert_eq!(config.validation.every_steps, 2500, "{}", e.id);
                assert_eq!(config.validation.every, 0, "{}", e.id);
            } else {
                assert!(seeds.is_empty(), "{}", e.id);
            }
        }
        // The new presets' rows are `lunarlab train --preset NAME --protocol
        // lunarlab`, bit for bit: the shared sets restate their own values.
        for (id, preset) in [
            ("efficient-dqn-efficient", "dqn-efficient"),
            ("efficient-dqn-guided-efficient", "dqn-guided-efficient"),
        ] {
            let own = lunarlab_train::resolve(&lunarlab_train::Overrides {
                preset: Some(preset),
                protocol: Protocol::Lunarlab,
                ..lunarlab_train::Overrides::default()
            })
            .unwrap();
            assert_eq!(
                config_of(&efficient, experiment_by_id(id)).unwrap(),
                own,
                "{id}"
            );
        }
        // --seeds replaces the seeds of what it trains, and nothing else.
        let (fewer, _) = named_plan("efficient", Some(3)).unwrap();
        let l = fewer.lunarlab.as_ref().unwrap();
        assert_eq!((l.seeds, l.sweep_seeds, l.efficient_seeds), (0, 0, 3));
    }

    #[test]
    fn a_plan_with_zero_seeds_is_an_error_naming_its_file() {
        let err = Plan::from_toml(
            "seeds = 0\neval_episodes = 1\ntabular_sets = []\ndeep_sets = []\nfigure2_seeds = 1\nfigure2_sets = []",
            "configs/reproduce/x.toml",
            None,
        )
        .unwrap_err();
        assert!(
            err.to_string().starts_with("configs/reproduce/x.toml"),
            "{err}"
        );
        assert!(Plan::from_toml("seeds = 1\nnope = 2", "y", None).is_err());
    }
}
