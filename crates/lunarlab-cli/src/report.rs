//! The reproduction report: turns the trained and evaluated experiments into
//! a [`lunarlab_report::Report`] (every table of the paper with its published
//! numbers beside ours, the figures, and each of the paper's claims checked),
//! and writes it as `index.html` and `README.md` with the raw data as CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use lunarlab_eval::paper::{paper_row, PaperRow};
use lunarlab_eval::{aggregate, Aggregate, Evaluation, PaperMetrics};
use lunarlab_plot::{QSurface, Smoothing};
use lunarlab_report::{
    html, markdown, Block, Cell, Claim, Figure, Measured, Report, Section, Table, Verdict,
};
use lunarlab_runs::RunDir;

use crate::agents::LogRow;
use crate::reproduce::{experiment_by_id, Experiment, Plan};
use crate::train::SeedResult;

/// Evaluation epsilons of the paper's epsilon table.
pub const EPSILONS: [f64; 3] = [0.0, 0.01, 0.05];
/// Where the Q-surface picture goes, relative to the report.
pub const Q_SURFACE_PNG: &str = "figures/qsurface-heuristic-dqn.png";
/// Where the Q-surface values go.
pub const Q_SURFACE_CSV: &str = "data/qsurface-heuristic-dqn.csv";
/// Bootstrap resamples behind every interval.
const RESAMPLES: usize = 2000;

/// The rows of Table 1, in the paper's order.
const TABLE_1: [&str; 9] = [
    "table1-q-learning",
    "table1-sarsa",
    "table1-monte-carlo",
    "dqn",
    "dqn-heuristic",
    "double-dqn",
    "double-dqn-heuristic",
    "clipped-dqn",
    "clipped-dqn-heuristic",
];
/// The potential-based rows beyond the paper.
const POTENTIAL: [&str; 3] = [
    "dqn-potential",
    "double-dqn-potential",
    "clipped-dqn-potential",
];
/// The tile-coding table's rows.
const TILES: [&str; 5] = [
    "tiles-t2-res1",
    "tiles-t2-res2",
    "tiles-t2-res3",
    "tiles-t4-res2",
    "tiles-t8-res2",
];
/// Figure 2's runs.
const FIGURE_2: [&str; 2] = ["fig2-dqn-b1024", "fig2-dqn-heuristic-b1024"];

/// One experiment, trained and evaluated on every seed.
pub struct Outcome {
    /// What was trained.
    pub experiment: Experiment,
    /// Its run folder.
    pub run: RunDir,
    /// Its resolved configuration (TOML).
    pub config: String,
    /// Each seed's result, in seed order.
    pub results: Vec<SeedResult>,
    /// Each seed's training log.
    pub logs: Vec<Vec<LogRow>>,
}

impl Outcome {
    /// Training returns, `[seed][episode]`.
    pub fn scores(&self) -> Vec<Vec<f64>> {
        self.logs
            .iter()
            .map(|log| log.iter().map(|r| r.score).collect())
            .collect()
    }

    /// One held-out metric aggregated across seeds.
    fn metric(&self, metric: Metric) -> Aggregate {
        across(self.results.iter().map(|r| &r.evaluation), metric)
    }

    /// The episode budget of its configuration.
    fn budget(&self) -> u64 {
        let table: toml::Table = self.config.parse().unwrap_or_default();
        ["episodes", "max_episodes"]
            .iter()
            .find_map(|k| table.get(*k).and_then(toml::Value::as_integer))
            .map_or(0, |v| v as u64)
    }

    /// Seeds whose 100-episode training mean reached 200.
    fn solved(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.solved_at.is_some())
            .count()
    }

    /// Episodes to a 100-episode mean of 200 per seed, a seed that never got
    /// there counted at the episodes it trained (a censored value).
    fn episodes_to_200(&self) -> Vec<f64> {
        self.results
            .iter()
            .map(|r| r.solved_at.map_or(r.episodes, |(e, _)| e) as f64)
            .collect()
    }

    fn seeds(&self) -> usize {
        self.results.len()
    }
}

/// Everything the report is made of.
pub struct Reproduction {
    /// The preset's name.
    pub preset: String,
    /// The preset's TOML text.
    pub plan_text: String,
    /// The plan it resolved to.
    pub plan: Plan,
    /// The command line.
    pub command: String,
    /// The machine it ran on.
    pub machine: String,
    /// Runs trained at once.
    pub jobs: usize,
    /// Every experiment.
    pub outcomes: Vec<Outcome>,
    /// The epsilon table: each epsilon's evaluations of the Q-learning seeds.
    pub epsilon: Vec<(f64, Vec<Evaluation>)>,
    /// Gymnasium's heuristic controller on the held-out episodes.
    pub gym: Evaluation,
    /// Heuristic DQN's Q-surface (seed 0) and its CSV.
    pub q_surface: (QSurface, String),
}

impl Reproduction {
    /// The outcome of experiment `id`.
    ///
    /// # Panics
    /// If the reproduction did not train it (every id in [`EXPERIMENTS`] is trained).
    pub fn outcome(&self, id: &str) -> &Outcome {
        self.outcomes
            .iter()
            .find(|o| o.experiment.id == id)
            .unwrap_or_else(|| panic!("experiment {id} was not run"))
    }
}

/// The paper's four metrics, in its tables' column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Metric {
    Fuel,
    Terminal,
    Score,
    Success,
}

impl Metric {
    const ALL: [Metric; 4] = [
        Metric::Fuel,
        Metric::Terminal,
        Metric::Score,
        Metric::Success,
    ];

    fn of(self, m: &PaperMetrics) -> f64 {
        match self {
            Metric::Fuel => m.average_fuel.mean,
            Metric::Terminal => m.average_terminal_score.mean,
            Metric::Score => m.average_score.mean,
            Metric::Success => m.probability_of_success.mean,
        }
    }

    fn paper(self, row: &PaperRow) -> f64 {
        match self {
            Metric::Fuel => row.fuel,
            Metric::Terminal => row.terminal,
            Metric::Score => row.score,
            Metric::Success => row.success,
        }
    }

    fn decimals(self) -> usize {
        match self {
            Metric::Fuel => 1,
            Metric::Terminal | Metric::Score | Metric::Success => 2,
        }
    }

    fn heading(self) -> &'static str {
        match self {
            Metric::Fuel => "Average fuel consumption",
            Metric::Terminal => "Average terminal score",
            Metric::Score => "Average score",
            Metric::Success => "Probability of success",
        }
    }
}

fn agg(values: &[f64]) -> Aggregate {
    aggregate(values, RESAMPLES, 0)
}

/// A metric aggregated across seeds: one value per evaluation.
fn across<'a>(evaluations: impl Iterator<Item = &'a Evaluation>, metric: Metric) -> Aggregate {
    let values: Vec<f64> = evaluations.map(|e| metric.of(&e.metrics)).collect();
    agg(&values)
}

/// The mean and its interval as a cell (no interval from a single value).
fn mean_cell(a: &Aggregate, paper: Option<f64>, decimals: usize) -> Cell {
    Cell::Measured(Measured {
        value: a.mean,
        interval: (a.n >= 2).then_some(a.mean_ci),
        paper,
        decimals,
    })
}

fn iqm_cell(a: &Aggregate, decimals: usize) -> Cell {
    Cell::Measured(Measured {
        value: a.iqm,
        interval: (a.n >= 2).then_some(a.iqm_ci),
        paper: None,
        decimals,
    })
}

fn text(s: impl Into<String>) -> Cell {
    Cell::Text(s.into())
}

fn number(value: f64, decimals: usize) -> Cell {
    Cell::Number { value, decimals }
}

fn columns(first: &str, rest: &[&str]) -> Vec<String> {
    std::iter::once(first)
        .chain(rest.iter().copied())
        .map(String::from)
        .collect()
}

fn metric_columns(first: &str) -> Vec<String> {
    let headings: Vec<&str> = Metric::ALL.iter().map(|m| m.heading()).collect();
    columns(first, &headings)
}

/// A row of the four metrics for an outcome, beside the paper's row `key`.
fn metric_row(label: &str, aggregate: impl Fn(Metric) -> Aggregate, key: &str) -> Vec<Cell> {
    let paper = paper_row(key);
    std::iter::once(text(label))
        .chain(Metric::ALL.iter().map(|&m| {
            mean_cell(
                &aggregate(m),
                paper.as_ref().map(|p| m.paper(p)),
                m.decimals(),
            )
        }))
        .collect()
}

fn seed_list(n: usize) -> String {
    match n {
        1 => "1 training seed (0)".to_string(),
        n => format!("{n} training seeds (0 to {})", n - 1),
    }
}

/// What stands behind a table of held-out metrics.
fn basis(r: &Reproduction, seeds: usize, training: &str) -> String {
    let e = r.plan.eval_episodes;
    format!(
        "{}, {training}; {e} held-out episodes per seed (reset seeds 2^40 to 2^40+{}), greedy. \
         Each cell: the mean across seeds of the per-seed metric, with its 95% stratified-bootstrap \
         interval across seeds ({RESAMPLES} resamples) in brackets; \"paper\" is the published value.",
        seed_list(seeds),
        e - 1
    )
}

fn tabular_training(o: &Outcome) -> String {
    format!("{} training episodes each", o.budget())
}

fn deep_training(outcomes: &[&Outcome]) -> String {
    let cap = outcomes.iter().map(|o| o.budget()).max().unwrap_or(0);
    let trained: Vec<f64> = outcomes
        .iter()
        .flat_map(|o| o.results.iter().map(|r| r.episodes as f64))
        .collect();
    let mean = trained.iter().sum::<f64>() / trained.len().max(1) as f64;
    format!(
        "deep agents trained until their 100-episode training mean reached 200 (the paper's early stop) \
         or {cap} episodes (on average {mean:.0} episodes)"
    )
}

fn table_1(r: &Reproduction) -> Table {
    let tabular = r.outcome(TABLE_1[0]);
    let deep: Vec<&Outcome> = TABLE_1[3..].iter().map(|id| r.outcome(id)).collect();
    Table {
        caption: "Table 1: evaluation results for different reinforcement learning algorithms".into(),
        basis: basis(
            r,
            tabular.seeds(),
            &format!(
                "tile-coded agents {}, {}",
                tabular_training(tabular),
                deep_training(&deep)
            ),
        ),
        columns: metric_columns("Algorithm"),
        rows: TABLE_1
            .iter()
            .map(|id| {
                let o = r.outcome(id);
                metric_row(o.experiment.label, |m| o.metric(m), id)
            })
            .collect(),
        notes: vec![
            "The paper does not say how many seeds or episodes stand behind its numbers; it evaluated \"100 experiments for each agent\".".into(),
        ],
    }
}

fn gym_metric(gym: &Evaluation, metric: Metric) -> Aggregate {
    let values: Vec<f64> = gym
        .episodes
        .iter()
        .map(|e| match metric {
            Metric::Fuel => f64::from(e.fuel),
            Metric::Terminal => e.terminal_reward,
            Metric::Score => e.score,
            Metric::Success => f64::from(u8::from(e.success())),
        })
        .collect();
    agg(&values)
}

fn table_1_beyond(r: &Reproduction) -> Table {
    let deep: Vec<&Outcome> = POTENTIAL.iter().map(|id| r.outcome(id)).collect();
    let mut rows: Vec<Vec<Cell>> = POTENTIAL
        .iter()
        .map(|id| {
            let o = r.outcome(id);
            metric_row(o.experiment.label, |m| o.metric(m), id)
        })
        .collect();
    rows.push(metric_row(
        "Gymnasium's heuristic controller",
        |m| gym_metric(&r.gym, m),
        "",
    ));
    Table {
        caption: "Table 1, extended: the potential-based heuristic and gymnasium's own controller (not in the paper)".into(),
        basis: basis(r, deep[0].seeds(), &deep_training(&deep)),
        columns: metric_columns("Agent"),
        rows,
        notes: vec![
            "+Potential replaces the paper's bias -alpha_t h(s) by the potential-based shaping gamma Phi(s') - Phi(s) with Phi = -alpha_t h, which leaves the optimal policy unchanged (Ng et al., 1999).".into(),
            "The heuristic controller is deterministic, so its interval is across its held-out episodes, not seeds.".into(),
        ],
    }
}

fn iqm_table(r: &Reproduction) -> Table {
    let ids: Vec<&str> = TABLE_1
        .iter()
        .chain(&POTENTIAL)
        .chain(&FIGURE_2)
        .copied()
        .collect();
    Table {
        caption: "Across seeds, rliable style: mean and interquartile mean (IQM)".into(),
        basis: format!(
            "Per-seed held-out averages ({} episodes each) aggregated across training seeds; \
             95% stratified-bootstrap intervals ({RESAMPLES} resamples). The IQM averages the middle \
             half of the seeds, so one diverged or lucky seed moves it less than the mean.",
            r.plan.eval_episodes
        ),
        columns: columns(
            "Agent",
            &[
                "Seeds",
                "Average score: mean",
                "Average score: IQM",
                "Probability of success: IQM",
            ],
        ),
        rows: ids
            .iter()
            .map(|id| {
                let o = r.outcome(id);
                let score = o.metric(Metric::Score);
                vec![
                    text(o.experiment.label),
                    number(o.seeds() as f64, 0),
                    mean_cell(&score, None, 2),
                    iqm_cell(&score, 2),
                    iqm_cell(&o.metric(Metric::Success), 2),
                ]
            })
            .collect(),
        notes: Vec::new(),
    }
}

fn sample_efficiency(r: &Reproduction) -> Table {
    let ids: Vec<&str> = TABLE_1[3..]
        .iter()
        .chain(&POTENTIAL)
        .chain(&FIGURE_2)
        .copied()
        .collect();
    Table {
        caption: "Sample efficiency: training until the 100-episode mean first reaches 200".into(),
        basis: "Per training seed, the first episode (and env step) at which the mean return of the \
                last 100 training episodes reached 200. \"Episodes to 200\" counts a seed that never \
                got there at the episodes it trained (a censored value, so the mean is a lower bound); \
                intervals are 95% stratified bootstraps across seeds."
            .into(),
        columns: columns(
            "Agent",
            &[
                "Reached 200",
                "Episodes to 200",
                "Env steps to 200 (solved seeds)",
                "Episodes trained",
                "Env steps trained",
            ],
        ),
        rows: ids
            .iter()
            .map(|id| {
                let o = r.outcome(id);
                let steps: Vec<f64> = o
                    .results
                    .iter()
                    .filter_map(|r| r.solved_at.map(|(_, s)| s as f64))
                    .collect();
                let trained: Vec<f64> = o.results.iter().map(|r| r.episodes as f64).collect();
                let trained_steps: Vec<f64> =
                    o.results.iter().map(|r| r.env_steps as f64).collect();
                vec![
                    text(o.experiment.label),
                    text(format!("{}/{}", o.solved(), o.seeds())),
                    mean_cell(&agg(&o.episodes_to_200()), None, 0),
                    if steps.is_empty() {
                        Cell::Empty
                    } else {
                        mean_cell(&agg(&steps), None, 0)
                    },
                    number(agg(&trained).mean, 0),
                    number(agg(&trained_steps).mean, 0),
                ]
            })
            .collect(),
        notes: vec![
            "The paper claims the heuristic helps most early in training but reports no episode counts, so there is no paper column.".into(),
        ],
    }
}

fn tile_table(r: &Reproduction) -> Table {
    let first = r.outcome(TILES[0]);
    Table {
        caption: "Evaluation results for different tile coding (Q-learning)".into(),
        basis: basis(r, first.seeds(), &tabular_training(first)),
        columns: metric_columns("Coding scheme"),
        rows: TILES
            .iter()
            .map(|id| {
                let o = r.outcome(id);
                metric_row(o.experiment.label, |m| o.metric(m), id)
            })
            .collect(),
        notes: vec![
            "res1 = (0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0, 0), res2 = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0, 0), res3 = (1.5, 1.5, 1.5, 1.5, 1.0, 1.0, 0, 0).".into(),
        ],
    }
}

fn epsilon_table(r: &Reproduction) -> Table {
    let q = r.outcome(TABLE_1[0]);
    Table {
        caption: "Evaluation results for different epsilon (Q-learning)".into(),
        basis: basis(r, q.seeds(), &tabular_training(q))
            .replace(", greedy.", ", acting epsilon-greedily with the row's epsilon."),
        columns: metric_columns("Evaluation epsilon"),
        rows: r
            .epsilon
            .iter()
            .map(|(epsilon, evaluations)| {
                metric_row(
                    &format!("epsilon={epsilon:.2}"),
                    |m| across(evaluations.iter(), m),
                    &format!("epsilon-{epsilon:.2}"),
                )
            })
            .collect(),
        notes: vec![
            "The paper does not say which trained agent it evaluated; these are Table 1's Q-learning agents, so the epsilon=0.00 row equals Table 1's Q-learning row.".into(),
        ],
    }
}

fn final_mean(o: &Outcome) -> Aggregate {
    let finals: Vec<f64> = o
        .scores()
        .iter()
        .map(|s| {
            let tail = &s[s.len().saturating_sub(100)..];
            tail.iter().sum::<f64>() / tail.len().max(1) as f64
        })
        .collect();
    agg(&finals)
}

fn figure_2_table(r: &Reproduction) -> Table {
    let outcomes: Vec<&Outcome> = FIGURE_2.iter().map(|id| r.outcome(id)).collect();
    Table {
        caption: "Figure 2's runs: DQN against heuristic DQN at batch 1024".into(),
        basis: basis(r, outcomes[0].seeds(), &deep_training(&outcomes)),
        columns: columns(
            "Agent",
            &[
                "Reached 200",
                "Last 100 training episodes",
                "Average score",
                "Probability of success",
            ],
        ),
        rows: outcomes
            .iter()
            .map(|o| {
                vec![
                    text(o.experiment.label),
                    text(format!("{}/{}", o.solved(), o.seeds())),
                    mean_cell(&final_mean(o), None, 2),
                    mean_cell(&o.metric(Metric::Score), None, 2),
                    mean_cell(&o.metric(Metric::Success), None, 2),
                ]
            })
            .collect(),
        notes: Vec::new(),
    }
}

/// A learning-curve figure: which experiments, how smoothed.
pub struct CurveFigure {
    /// File, relative to the report.
    pub file: String,
    /// Title drawn on the chart.
    pub title: String,
    /// Caption in the report.
    pub caption: String,
    /// The experiments drawn, one line each.
    pub ids: Vec<&'static str>,
    /// The smoothing.
    pub smoothing: Smoothing,
}

/// Episodes per point of Figure 2: the paper's 100 when the runs are long
/// enough for two points, fewer for short (smoke-test) runs.
fn figure_2_block(r: &Reproduction) -> usize {
    let shortest = FIGURE_2
        .iter()
        .flat_map(|id| r.outcome(id).logs.iter().map(Vec::len))
        .min()
        .unwrap_or(0);
    if shortest >= 200 {
        100
    } else {
        (shortest / 4).max(1)
    }
}

/// Every learning-curve figure of the report.
pub fn curve_figures(r: &Reproduction) -> Vec<CurveFigure> {
    let seeds = |id: &str| seed_list(r.outcome(id).seeds());
    let mut figures = vec![CurveFigure {
        file: "figures/figure1.png".into(),
        title: "Figure 1: training return at batch 64".into(),
        caption: format!(
            "Figure 1: training return of DQN, Double DQN and Clipped DQN at batch 64, {}; \
             line = mean across seeds of the 20-episode moving average, band = lowest to highest seed. \
             Runs stop when their 100-episode mean reaches 200, so the band thins out at the right.",
            seeds("dqn")
        ),
        ids: vec!["dqn", "double-dqn", "clipped-dqn"],
        smoothing: Smoothing::Trailing(20),
    }];
    for (rule, label) in [
        ("dqn", "DQN"),
        ("double-dqn", "Double DQN"),
        ("clipped-dqn", "Clipped DQN"),
    ] {
        figures.push(CurveFigure {
            file: format!("figures/heuristics-{rule}.png"),
            title: format!("{label}: no heuristic, vanishing bias, potential-based"),
            caption: format!(
                "{label} without a heuristic, with the paper's vanishing-bias heuristic and with its \
                 potential-based form (not in the paper), {}; 100-episode moving average, band across seeds.",
                seeds(rule)
            ),
            ids: ["", "-heuristic", "-potential"]
                .iter()
                .map(|suffix| experiment_by_id(&format!("{rule}{suffix}")).id)
                .collect(),
            smoothing: Smoothing::Trailing(100),
        });
    }
    let block = figure_2_block(r);
    figures.push(CurveFigure {
        file: "figures/figure2.png".into(),
        title: "Figure 2: DQN against heuristic DQN at batch 1024".into(),
        caption: format!(
            "Figure 2: DQN against heuristic DQN at batch 1024, {}; each point is the mean training \
             return of a block of {block} episodes (the paper averages every 100), band = lowest to highest seed.",
            seeds(FIGURE_2[0])
        ),
        ids: FIGURE_2.to_vec(),
        smoothing: Smoothing::Blocks(block),
    });
    figures
}

/// One agent flown on the first held-out episode for its strip and GIF.
pub struct Flight {
    /// The agent's label.
    pub label: String,
    /// Its run (seed 0 flies), or none for gymnasium's heuristic.
    pub run: Option<RunDir>,
    /// Which policy flew, for the caption.
    pub pilot: String,
    /// The GIF, relative to the report.
    pub gif: String,
    /// The strip, relative to the report.
    pub strip: String,
}

/// The agents whose episodes the report shows: Table 1's, the potential
/// rows and gymnasium's heuristic.
pub fn flights(r: &Reproduction) -> Vec<Flight> {
    let mut flights: Vec<Flight> = TABLE_1
        .iter()
        .chain(&POTENTIAL)
        .map(|id| {
            let o = r.outcome(id);
            Flight {
                label: o.experiment.label.to_string(),
                run: Some(o.run.clone()),
                pilot: "training seed 0".into(),
                gif: format!("gifs/{id}.gif"),
                strip: format!("strips/{id}.png"),
            }
        })
        .collect();
    flights.push(Flight {
        label: "Gymnasium's heuristic controller".into(),
        run: None,
        pilot: "a fixed controller, no training".into(),
        gif: "gifs/gym-heuristic.gif".into(),
        strip: "strips/gym-heuristic.png".into(),
    });
    flights
}

/// `a` above `b`: held when the intervals do not overlap, weak when only
/// the means are ordered.
fn above(a: &Aggregate, b: &Aggregate) -> Verdict {
    if a.n >= 2 && b.n >= 2 && a.mean_ci.0 > b.mean_ci.1 {
        Verdict::Held
    } else if a.mean > b.mean {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

/// `best` above every one of `others`: the weakest of the comparisons.
fn above_all(best: &Aggregate, others: &[Aggregate]) -> Verdict {
    others
        .iter()
        .map(|o| above(best, o))
        .fold(Verdict::Held, weakest)
}

fn weakest(a: Verdict, b: Verdict) -> Verdict {
    match (a, b) {
        (Verdict::NotHeld, _) | (_, Verdict::NotHeld) => Verdict::NotHeld,
        (Verdict::Weak, _) | (_, Verdict::Weak) => Verdict::Weak,
        _ => Verdict::Held,
    }
}

fn show(a: &Aggregate, decimals: usize) -> String {
    if a.n >= 2 {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            a.mean,
            a.mean_ci.0,
            a.mean_ci.1,
            d = decimals
        )
    } else {
        format!("{:.d$}", a.mean, d = decimals)
    }
}

fn claim(claim: &str, source: &str, verdict: Verdict, evidence: String) -> Claim {
    Claim {
        claim: claim.into(),
        source: source.into(),
        verdict,
        evidence,
    }
}

/// Where the Q-surface is highest (over actions and the grid).
fn q_peak(surface: &QSurface) -> (f64, f64, f64) {
    let mut best = (0.0, 0.0, f64::NEG_INFINITY);
    for grid in &surface.q {
        for (iy, row) in grid.iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                if v > best.2 {
                    best = (surface.xs[ix], surface.ys[iy], v);
                }
            }
        }
    }
    best
}

/// Every claim of the paper that its tables and figures can check.
fn claims(r: &Reproduction) -> Vec<Claim> {
    let m = |id: &str, metric| r.outcome(id).metric(metric);
    let score = |id: &str| m(id, Metric::Score);
    let label = |id: &str| r.outcome(id).experiment.label;
    let mut out = Vec::new();

    let others: Vec<Aggregate> = TABLE_1
        .iter()
        .filter(|id| **id != "dqn-heuristic")
        .map(|id| score(id))
        .collect();
    let (best_id, best) =
        TABLE_1
            .iter()
            .map(|id| (*id, score(id)))
            .fold(("", f64::NEG_INFINITY), |acc, (id, a)| {
                if a.mean > acc.1 {
                    (id, a.mean)
                } else {
                    acc
                }
            });
    out.push(claim(
        "Heuristic DQN has the best performance of all the algorithms (258.23 average score).",
        "Quantitative Analysis; Table 1",
        above_all(&score("dqn-heuristic"), &others),
        format!(
            "DQN+Heuristic scores {}; the best of Table 1 here is {} at {best:.2}.",
            show(&score("dqn-heuristic"), 2),
            label(best_id)
        ),
    ));

    let (h, d) = (score("dqn-heuristic"), score("dqn"));
    let (hs, ds) = (
        m("dqn-heuristic", Metric::Success),
        m("dqn", Metric::Success),
    );
    out.push(claim(
        "The heuristic improves DQN by near 60 average score and 30% more success.",
        "Quantitative Analysis",
        weakest(above(&h, &d), above(&hs, &ds)),
        format!(
            "Score {} against {} (difference {:+.2}; paper +59.39); success {} against {} (difference {:+.2}; paper +0.36).",
            show(&h, 2),
            show(&d, 2),
            h.mean - d.mean,
            show(&hs, 2),
            show(&ds, 2),
            hs.mean - ds.mean
        ),
    ));

    let heuristic_rows = [
        "dqn-heuristic",
        "double-dqn-heuristic",
        "clipped-dqn-heuristic",
    ];
    let satisfactory = heuristic_rows
        .iter()
        .map(|id| {
            let a = score(id);
            if a.n >= 2 && a.mean_ci.0 >= 200.0 {
                Verdict::Held
            } else if a.mean >= 200.0 {
                Verdict::Weak
            } else {
                Verdict::NotHeld
            }
        })
        .fold(Verdict::Held, weakest);
    out.push(claim(
        "All three heuristic-guided algorithms achieve satisfactory results (read here as an average score of at least 200).",
        "Quantitative Analysis",
        satisfactory,
        heuristic_rows
            .iter()
            .map(|id| format!("{} {}", label(id), show(&score(id), 2)))
            .collect::<Vec<_>>()
            .join("; "),
    ));

    let deep: Vec<(&str, Aggregate)> = TABLE_1[3..].iter().map(|id| (*id, score(id))).collect();
    let tabular: Vec<(&str, Aggregate)> = TABLE_1[..3].iter().map(|id| (*id, score(id))).collect();
    let worst_deep = deep
        .iter()
        .min_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("six deep rows");
    let best_tabular = tabular
        .iter()
        .max_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("three tabular rows");
    out.push(claim(
        "Even the worst NN-based method outperforms all the classical methods.",
        "Quantitative Analysis",
        above(&worst_deep.1, &best_tabular.1),
        format!(
            "Worst deep agent: {} {}; best tile-coded agent: {} {}.",
            label(worst_deep.0),
            show(&worst_deep.1, 2),
            label(best_tabular.0),
            show(&best_tabular.1, 2)
        ),
    ));

    let others: Vec<Aggregate> = deep
        .iter()
        .filter(|(id, _)| *id != "double-dqn")
        .map(|(_, a)| *a)
        .collect();
    let lowest = others
        .iter()
        .map(|o| above(o, &score("double-dqn")))
        .fold(Verdict::Held, weakest);
    out.push(claim(
        "Among the NN-based methods, Double DQN has the lowest average score (104.82).",
        "Quantitative Analysis",
        lowest,
        format!(
            "Double DQN {}; lowest deep agent here: {} {}.",
            show(&score("double-dqn"), 2),
            label(worst_deep.0),
            show(&worst_deep.1, 2)
        ),
    ));

    let (dh, dd) = (score("double-dqn-heuristic"), score("double-dqn"));
    out.push(claim(
        "The heuristic about doubles Double DQN's average score (228.52 against 104.82).",
        "Quantitative Analysis",
        above(&dh, &dd),
        format!(
            "Double DQN+Heuristic {} against Double DQN {}.",
            show(&dh, 2),
            show(&dd, 2)
        ),
    ));

    let (cf, hf) = (
        m("clipped-dqn", Metric::Fuel),
        m("dqn-heuristic", Metric::Fuel),
    );
    out.push(claim(
        "Heuristic DQN uses less fuel than Clipped DQN (201.34 against 206.09).",
        "Quantitative Analysis",
        above(&cf, &hf),
        format!(
            "Fuel: DQN+Heuristic {}, Clipped DQN {}.",
            show(&hf, 1),
            show(&cf, 1)
        ),
    ));

    let q = score("table1-q-learning");
    let rest: Vec<Aggregate> = TABLE_1[1..3].iter().map(|id| score(id)).collect();
    out.push(claim(
        "Among the classical algorithms, Q-learning achieves the best result.",
        "Quantitative Analysis",
        above_all(&q, &rest),
        format!(
            "Q-learning {}, SARSA {}, Monte Carlo {}.",
            show(&q, 2),
            show(&rest[0], 2),
            show(&rest[1], 2)
        ),
    ));

    let mc = score("table1-monte-carlo");
    let not_mc: Vec<Aggregate> = TABLE_1
        .iter()
        .filter(|id| **id != "table1-monte-carlo")
        .map(|id| score(id))
        .collect();
    out.push(claim(
        "The Monte Carlo algorithm performs the worst.",
        "Quantitative Analysis",
        not_mc
            .iter()
            .map(|o| above(o, &mc))
            .fold(Verdict::Held, weakest),
        format!("Monte Carlo {}.", show(&mc, 2)),
    ));

    let mc_fuel = m("table1-monte-carlo", Metric::Fuel);
    out.push(claim(
        "Monte Carlo decides to do nothing (average fuel 0.72): zero-valued Q dominates and action 0 is noop.",
        "Quantitative Analysis",
        if mc_fuel.n >= 2 && mc_fuel.mean_ci.1 < 10.0 {
            Verdict::Held
        } else if mc_fuel.mean < 10.0 {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "Monte Carlo fires an engine on {} steps per episode.",
            show(&mc_fuel, 1)
        ),
    ));

    let t2: Vec<Aggregate> = ["tiles-t2-res1", "tiles-t2-res3"]
        .iter()
        .map(|id| score(id))
        .collect();
    out.push(claim(
        "With 2 tilings, the second resolution (res2) achieves the highest average score.",
        "Quantitative Analysis; tile-coding table",
        above_all(&score("tiles-t2-res2"), &t2),
        format!(
            "res1 {}, res2 {}, res3 {}.",
            show(&t2[0], 2),
            show(&score("tiles-t2-res2"), 2),
            show(&t2[1], 2)
        ),
    ));

    let success = |id: &str| m(id, Metric::Success);
    let res2: Vec<Aggregate> = ["tiles-t2-res2", "tiles-t8-res2"]
        .iter()
        .map(|id| success(id))
        .collect();
    out.push(claim(
        "With res2, 4 tilings give the highest probability of success.",
        "Quantitative Analysis; tile-coding table",
        above_all(&success("tiles-t4-res2"), &res2),
        format!(
            "Success with T=2 {}, T=4 {}, T=8 {}.",
            show(&res2[0], 2),
            show(&success("tiles-t4-res2"), 2),
            show(&res2[1], 2)
        ),
    ));

    let eps: Vec<Aggregate> = r
        .epsilon
        .iter()
        .map(|(_, evals)| across(evals.iter(), Metric::Score))
        .collect();
    out.push(claim(
        "The smaller the evaluation epsilon, the better the average score.",
        "Quantitative Analysis; epsilon table",
        weakest(above(&eps[0], &eps[1]), above(&eps[1], &eps[2])),
        format!(
            "epsilon 0.00: {}; 0.01: {}; 0.05: {}.",
            show(&eps[0], 2),
            show(&eps[1], 2),
            show(&eps[2], 2)
        ),
    ));

    let to_200 = |id: &str| agg(&r.outcome(id).episodes_to_200());
    let clipped = to_200("clipped-dqn");
    out.push(claim(
        "Clipped DQN converges slightly faster than DQN and Double DQN.",
        "NN-based methods; Figure 1",
        above_all(
            &negate(&clipped),
            &[negate(&to_200("dqn")), negate(&to_200("double-dqn"))],
        ),
        format!(
            "Episodes to a 100-episode mean of 200: Clipped DQN {}, DQN {}, Double DQN {}.",
            show(&clipped, 0),
            show(&to_200("dqn"), 0),
            show(&to_200("double-dqn"), 0)
        ),
    ));

    let faster: Vec<(String, Verdict)> = [
        ("dqn", "DQN"),
        ("double-dqn", "Double DQN"),
        ("clipped-dqn", "Clipped DQN"),
    ]
    .iter()
    .map(|(rule, name)| {
        let (with, without) = (to_200(&format!("{rule}-heuristic")), to_200(rule));
        (
            format!(
                "{name} {} with, {} without",
                show(&with, 0),
                show(&without, 0)
            ),
            above(&negate(&with), &negate(&without)),
        )
    })
    .collect();
    out.push(claim(
        "The heuristic guides the agent early in training, so it learns faster (fewer episodes to solve).",
        "Abstract; NN-based methods",
        faster.iter().map(|f| f.1).fold(Verdict::Held, weakest),
        format!(
            "Episodes to 200: {}.",
            faster.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join("; ")
        ),
    ));

    let (plain, guided) = (r.outcome(FIGURE_2[0]), r.outcome(FIGURE_2[1]));
    out.push(claim(
        "At batch 1024, DQN diverges while heuristic DQN still converges and solves the problem.",
        "NN-based methods; Figure 2",
        if guided.solved() == guided.seeds() && plain.solved() == 0 {
            Verdict::Held
        } else if guided.solved() > plain.solved() {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "Seeds reaching a 100-episode mean of 200 within {} episodes: DQN {}/{}, heuristic DQN {}/{}; last-100-episode training mean {} against {}.",
            plain.budget(),
            plain.solved(),
            plain.seeds(),
            guided.solved(),
            guided.seeds(),
            show(&final_mean(plain), 1),
            show(&final_mean(guided), 1)
        ),
    ));

    let (x, y, v) = q_peak(&r.q_surface.0);
    let distance = x.hypot(y);
    out.push(claim(
        "Heuristic DQN's Q-values over (x, y) are highest near the landing pad at [0, 0].",
        "Visualization; Q-value figure",
        if distance <= 0.25 {
            Verdict::Held
        } else if distance <= 0.5 {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "The highest Q on the grid (seed 0, all four actions) is {v:.2} at x = {x:.1}, y = {y:.1}, {distance:.2} from [0, 0]."
        ),
    ));
    out
}

/// An aggregate of the negated values, so "fewer episodes" reads as "above".
fn negate(a: &Aggregate) -> Aggregate {
    Aggregate {
        n: a.n,
        mean: -a.mean,
        iqm: -a.iqm,
        mean_ci: (-a.mean_ci.1, -a.mean_ci.0),
        iqm_ci: (-a.iqm_ci.1, -a.iqm_ci.0),
    }
}

fn figure(path: &str, caption: String) -> Block {
    Block::Figure(Figure {
        path: path.into(),
        caption,
        link: None,
    })
}

fn paragraph(text: impl Into<String>) -> Block {
    Block::Paragraph(text.into())
}

fn section(id: &str, title: &str, blocks: Vec<Block>) -> Section {
    Section {
        id: id.into(),
        title: title.into(),
        blocks,
    }
}

/// The report as data.
pub fn build(r: &Reproduction) -> Report {
    let description = crate::config::leading_comment(&r.plan_text);
    let facts = vec![
        format!("Command: {}", r.command),
        format!("Preset: {} ({description})", r.preset),
        format!(
            "Seeds: {} per experiment, Figure 2: {}; held-out evaluation: {} episodes per seed from reset seed 2^40",
            r.plan.seeds, r.plan.figure2_seeds, r.plan.eval_episodes
        ),
        format!("Machine: {}; {} runs at a time", r.machine, r.jobs),
        format!(
            "lunarlab {}, commit {}",
            env!("CARGO_PKG_VERSION"),
            env!("LUNARLAB_GIT_COMMIT")
        ),
        "Wall time of each stage: timings.json beside this page (kept off the page so that a rebuilt report is the same bit for bit)".into(),
    ];
    let curves = curve_figures(r);
    let curve = |file: &str| {
        let c = curves
            .iter()
            .find(|c| c.file == file)
            .expect("a known figure");
        figure(&c.file, c.caption.clone())
    };
    let gallery = flights(r)
        .into_iter()
        .map(|f| Figure {
            path: f.strip,
            caption: format!(
                "{}: frames every 40 steps of held-out episode 2^40 ({})",
                f.label, f.pilot
            ),
            link: Some(f.gif),
        })
        .collect();
    let sections = vec![
        section(
            "claims",
            "Which of the paper's claims held",
            vec![
                paragraph(
                    "Each claim is checked against the numbers below. Held: ours agree and the 95% intervals \
                     separate the compared agents. Weak: the means point the same way but the intervals overlap, \
                     so more seeds would be needed. Not held: our means say otherwise.",
                ),
                Block::Claims(claims(r)),
            ],
        ),
        section(
            "table-1",
            "Table 1: every algorithm",
            vec![
                Block::Table(table_1(r)),
                Block::Table(table_1_beyond(r)),
            ],
        ),
        section(
            "seeds",
            "Across seeds: interquartile mean",
            vec![Block::Table(iqm_table(r))],
        ),
        section(
            "sample-efficiency",
            "Sample efficiency",
            vec![Block::Table(sample_efficiency(r))],
        ),
        section(
            "tile-coding",
            "Tile coding",
            vec![Block::Table(tile_table(r))],
        ),
        section("epsilon", "Epsilon", vec![Block::Table(epsilon_table(r))]),
        section(
            "figure-1",
            "Figure 1 and the heuristics' learning curves",
            vec![
                curve("figures/figure1.png"),
                curve("figures/heuristics-dqn.png"),
                curve("figures/heuristics-double-dqn.png"),
                curve("figures/heuristics-clipped-dqn.png"),
            ],
        ),
        section(
            "figure-2",
            "Figure 2: batch 1024",
            vec![
                curve("figures/figure2.png"),
                Block::Table(figure_2_table(r)),
            ],
        ),
        section(
            "q-surface",
            "Q-value surfaces of heuristic DQN",
            vec![figure(
                Q_SURFACE_PNG,
                "Q(x, y, 0, 0, 0, 0, 0, 0; a) of heuristic DQN (training seed 0) for x, y from -1 to 1 in steps of 0.1, \
                 one heat map per action on a shared colour scale, as the paper's Visualization section plots them."
                    .into(),
            )],
        ),
        section(
            "episodes",
            "Episodes of every agent",
            vec![
                paragraph(
                    "Each agent (training seed 0) flies the first held-out episode, reset seed 2^40; the strips show \
                     every 40th frame and the last, and each links its GIF.",
                ),
                Block::Gallery(gallery),
            ],
        ),
        section(
            "method",
            "Method, data and differences from the paper",
            vec![
                paragraph(
                    "Every number on this page was computed by this run of lunarlab reproduce from the runs under runs/. \
                     The raw data is beside it: data/training-episodes.csv (every training episode of every seed), \
                     data/evaluation-episodes.csv (every held-out episode), data/summary.csv (every table cell) and \
                     results.json (this report as data). The preset was:",
                ),
                Block::Preformatted(r.plan_text.trim().to_string()),
                paragraph(
                    "Why ours can differ from the paper: the deep agents stop training when their 100-episode training \
                     mean first reaches 200 (the paper's early stop), so their held-out scores cluster around 200; the \
                     paper gives no threshold, no seeds and no episode counts, and neither the heuristic's decay \
                     factor p nor the pad radius (p = 0.9 and radius 0.2 here, from a sweep); our Monte Carlo agent \
                     does not sit still, because its returns are mostly negative, so an untried action's zero value beats \
                     every tried one instead of the noop's. The environment is gymnasium's LunarLander-v3, checked \
                     against recordings of gymnasium itself.",
                ),
            ],
        ),
    ];
    Report {
        title: "lunarlab: reproducing \"Vanishing Bias Heuristic-guided Reinforcement Learning\""
            .into(),
        facts,
        sections,
    }
}

/// Every training episode of every seed, as CSV.
fn training_csv(r: &Reproduction) -> String {
    let mut out =
        String::from("experiment,seed,episode,score,length,fuel,epsilon,heuristic_weight\n");
    for o in &r.outcomes {
        for (result, log) in o.results.iter().zip(&o.logs) {
            for (i, row) in log.iter().enumerate() {
                writeln!(
                    out,
                    "{},{},{},{},{},{},{},{}",
                    o.experiment.id,
                    result.seed,
                    i + 1,
                    row.score,
                    row.length,
                    row.fuel,
                    row.epsilon,
                    row.heuristic_weight
                )
                .expect("writing to a String cannot fail");
            }
        }
    }
    out
}

fn evaluation_rows(out: &mut String, agent: &str, seed: &str, epsilon: f64, e: &Evaluation) {
    for (i, ep) in e.episodes.iter().enumerate() {
        let outcome = match (ep.termination, ep.truncated) {
            (Some(t), _) => format!("{t:?}").to_lowercase(),
            (None, true) => "time-limit".to_string(),
            (None, false) => "unfinished".to_string(),
        };
        writeln!(
            out,
            "{agent},{seed},{epsilon},{},{},{},{},{},{},{},{outcome}",
            i + 1,
            lunarlab_eval::EVAL_SEED_BASE + i as u64,
            ep.score,
            ep.length,
            ep.fuel,
            ep.terminal_reward,
            u8::from(ep.success())
        )
        .expect("writing to a String cannot fail");
    }
}

/// Every held-out episode of every seed (and of each epsilon), as CSV.
fn evaluation_csv(r: &Reproduction) -> String {
    let mut out = String::from(
        "agent,seed,epsilon,episode,reset_seed,score,length,fuel,terminal_reward,success,outcome\n",
    );
    for o in &r.outcomes {
        for result in &o.results {
            evaluation_rows(
                &mut out,
                o.experiment.id,
                &result.seed.to_string(),
                0.0,
                &result.evaluation,
            );
        }
    }
    for (epsilon, evaluations) in r.epsilon.iter().filter(|(e, _)| *e > 0.0) {
        for (result, e) in r.outcome(TABLE_1[0]).results.iter().zip(evaluations) {
            evaluation_rows(&mut out, TABLE_1[0], &result.seed.to_string(), *epsilon, e);
        }
    }
    evaluation_rows(&mut out, "gym-heuristic", "", 0.0, &r.gym);
    out
}

/// Every measured cell of every table, as CSV.
fn summary_csv(report: &Report) -> String {
    let mut out = String::from("table,row,column,value,ci_low,ci_high,paper,paper_outside_ci\n");
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    for section in &report.sections {
        for block in &section.blocks {
            let Block::Table(table) = block else {
                continue;
            };
            for row in &table.rows {
                let label = match row.first() {
                    Some(Cell::Text(t)) => t.as_str(),
                    _ => "",
                };
                for (cell, column) in row.iter().zip(&table.columns) {
                    let Cell::Measured(m) = cell else {
                        continue;
                    };
                    let (lo, hi) = m
                        .interval
                        .map_or((String::new(), String::new()), |(lo, hi)| {
                            (lo.to_string(), hi.to_string())
                        });
                    let paper = m.paper.map_or(String::new(), |p| p.to_string());
                    writeln!(
                        out,
                        "{},{},{},{},{lo},{hi},{paper},{}",
                        quote(&table.caption),
                        quote(label),
                        quote(column),
                        m.value,
                        m.differs()
                    )
                    .expect("writing to a String cannot fail");
                }
            }
        }
    }
    out
}

fn write_file(out: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf> {
    let path = out.join(name);
    lunarlab_io::write_atomic(&path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// Writes `index.html`, `README.md`, `results.json` and the CSVs into
/// `out` (the figures must be drawn already) and returns their paths.
pub fn write(r: &Reproduction, out: &Path) -> Result<Vec<PathBuf>> {
    let report = build(r);
    let mut written = vec![
        write_file(
            out,
            "data/training-episodes.csv",
            training_csv(r).as_bytes(),
        )?,
        write_file(
            out,
            "data/evaluation-episodes.csv",
            evaluation_csv(r).as_bytes(),
        )?,
        write_file(out, "data/summary.csv", summary_csv(&report).as_bytes())?,
        write_file(
            out,
            "results.json",
            serde_json::to_string_pretty(&report)?.as_bytes(),
        )?,
    ];
    written.push(markdown::write_markdown(&report, out, "README.md")?);
    written.push(html::write_html(&report, out)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{Stage, EXPERIMENTS};

    fn aggregate_of(mean: f64, lo: f64, hi: f64) -> Aggregate {
        Aggregate {
            n: 5,
            mean,
            iqm: mean,
            mean_ci: (lo, hi),
            iqm_ci: (lo, hi),
        }
    }

    #[test]
    fn verdicts_need_separated_intervals_to_hold() {
        let high = aggregate_of(250.0, 240.0, 260.0);
        let low = aggregate_of(200.0, 190.0, 210.0);
        let close = aggregate_of(245.0, 200.0, 255.0);
        assert_eq!(above(&high, &low), Verdict::Held);
        assert_eq!(above(&high, &close), Verdict::Weak);
        assert_eq!(above(&low, &high), Verdict::NotHeld);
        assert_eq!(above_all(&high, &[low, close]), Verdict::Weak);
        assert_eq!(above(&negate(&low), &negate(&high)), Verdict::Held);
    }

    #[test]
    fn every_experiment_is_drawn_or_tabled_once() {
        let mut ids: Vec<&str> = TABLE_1
            .iter()
            .chain(&POTENTIAL)
            .chain(&TILES)
            .chain(&FIGURE_2)
            .copied()
            .collect();
        ids.sort_unstable();
        let mut all: Vec<&str> = EXPERIMENTS.iter().map(|e| e.id).collect();
        all.sort_unstable();
        assert_eq!(ids, all);
        assert!(EXPERIMENTS
            .iter()
            .filter(|e| e.stage != Stage::Tabular)
            .all(|e| !e.id.starts_with("tiles")));
    }
}
