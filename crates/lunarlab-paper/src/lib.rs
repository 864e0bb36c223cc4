//! The paper, as experiments and as a report. [`plan`] says what the
//! reproduction trains (which preset makes which row or curve, on how many
//! seeds); [`reproduce::train`] trains and evaluates it through
//! `lunarlab-train` into a [`Reproduction`]; and [`write`] turns that into a
//! [`lunarlab_report::Report`] (every table of the paper with its published
//! numbers, [`published`], beside ours, the figures, and each of the paper's
//! claims checked) written as `index.html` and `README.md`, with the raw
//! data as CSV. [`reproduce::reproduce`] does it all, figures included, for
//! `lunarlab reproduce` (which parses flags, shows progress and calls it)
//! and for Python's `lunarlab.reproduce`; neither holds the paper's logic.
//!
//! The tables are built in `tables`, the claims checked in `claims`, the raw
//! data laid out in `data`.

#![warn(missing_docs)]

mod claims;
mod data;
mod ours;
pub mod plan;
pub mod published;
pub mod reproduce;
pub mod schedule;
pub mod sweep;
mod tables;

pub use plan::{
    config_of, experiment_by_id, named_plan, Experiment, LunarlabPlan, Plan, Stage, EXPERIMENTS,
};

use data::{evaluation_csv, summary_csv, training_csv};
use tables::*;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use lunarlab_env::{BaselinePolicy, Episode, LunarLanderConfig, Pilot, Policy};
use lunarlab_eval::{
    across_seeds, Aggregate, EpisodeLog, Evaluation, PaperMetrics, EVAL_SEED_BASE,
};
use lunarlab_plot::{learning_curves, q_surface_heatmaps, QSurface, Series, Smoothing};
use lunarlab_render::Targets;
use lunarlab_report::{
    html, markdown, Block, Cell, Claim, Figure, Measured, Report, Section, Table, Verdict,
};
use lunarlab_runs::{SeedResult, ValidationRow};
use lunarlab_train::{Protocol, Run, RunConfig};
use published::{paper_row, PaperRow};

/// Why a reproduction's report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A plan preset is malformed or out of range.
    #[error("{origin}: {message}")]
    Plan {
        /// The preset's file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The results lack something every table needs.
    #[error("the reproduction is incomplete: {0}")]
    Incomplete(String),
    /// Training or evaluating an experiment failed.
    #[error("experiment {id}")]
    Experiment {
        /// The experiment.
        id: &'static str,
        /// Why.
        #[source]
        source: lunarlab_train::TrainError,
    },
    /// Training, evaluating or loading a run failed.
    #[error(transparent)]
    Train(#[from] lunarlab_train::TrainError),
    /// The environment refused an evaluation.
    #[error(transparent)]
    Env(#[from] lunarlab_env::EnvError),
    /// A chart could not be drawn.
    #[error(transparent)]
    Plot(#[from] lunarlab_plot::PlotError),
    /// A folder could not be made.
    #[error("cannot create {path}")]
    Create {
        /// The folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// An agent's GIF or strip could not be recorded.
    #[error(transparent)]
    Render(#[from] lunarlab_env::PlayError<lunarlab_render::RenderError>),
    /// A file could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The HTML or Markdown writer failed.
    #[error(transparent)]
    Report(#[from] lunarlab_report::ReportError),
    /// `results.json` could not be serialised.
    #[error("cannot serialise results.json")]
    Json(#[from] serde_json::Error),
}

/// Evaluation epsilons of the paper's epsilon table.
pub const EPSILONS: [f64; 3] = [0.0, 0.01, 0.05];
/// Where the Q-surface picture goes, relative to the report.
pub const Q_SURFACE_PNG: &str = "figures/qsurface-heuristic-dqn.png";
/// Where the Q-surface values go.
pub const Q_SURFACE_CSV: &str = "data/qsurface-heuristic-dqn.csv";
/// The title drawn on the Q-surface picture.
const Q_SURFACE_TITLE: &str = "Heuristic DQN: Q(x, y, 0, 0, 0, 0, 0, 0; a), seed 0";
/// Steps between two frames of an agent's strip.
pub const STRIP_EVERY: u32 = 40;
/// Frames per row of an agent's strip.
pub const STRIP_COLUMNS: usize = 4;
/// Bootstrap resamples behind every interval (the workspace's one number).
const RESAMPLES: usize = lunarlab_eval::BOOTSTRAP_RESAMPLES;
/// The experiment whose Q-values the report pictures (its seed 0).
const Q_SURFACE_OF: &str = "dqn-heuristic";
/// The experiment the epsilon table evaluates again.
const EPSILON_OF: &str = "table1-q-learning";

/// The rows of Table 1, in the paper's order, with the paper's own Double
/// DQN (its Algorithm 2) beside the standard one.
const TABLE_1: [&str; 10] = [
    "table1-q-learning",
    "table1-sarsa",
    "table1-monte-carlo",
    "dqn",
    "dqn-heuristic",
    "double-dqn",
    "double-dqn-paper",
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

/// The experiment ids of several groups above, in order.
fn ids_of(groups: &[&[&'static str]]) -> Vec<&'static str> {
    groups.iter().flat_map(|g| g.iter().copied()).collect()
}

/// One experiment, trained and evaluated on every seed.
pub struct Outcome {
    /// What was trained.
    pub experiment: Experiment,
    /// Its run folder, with its configuration.
    pub run: Run,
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
        self.run.config()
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
    fn metric(&self, metric: Metric) -> Aggregate {
        across(self.results.iter().map(|r| &r.evaluation), metric)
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
    /// Heuristic DQN's Q-surface, seed 0 (the paper's protocol only).
    pub q_surface: Option<QSurface>,
}

impl Reproduction {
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
    across_seeds(values)
}

/// A metric aggregated across seeds: one value per evaluation.
fn across<'a>(evaluations: impl Iterator<Item = &'a Evaluation>, metric: Metric) -> Aggregate {
    let values: Vec<f64> = evaluations.map(|e| metric.of(&e.metrics)).collect();
    agg(&values)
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

/// Episodes per point of Figure 2: the paper's 100 when the longest run is
/// long enough for two points (shorter runs then give fewer points), fewer
/// for smoke-test runs.
fn figure_2_block(r: &Reproduction) -> usize {
    let longest = FIGURE_2
        .iter()
        .flat_map(|id| r.outcome(id).logs.iter().map(Vec::len))
        .max()
        .unwrap_or(0);
    if longest >= 200 {
        100
    } else {
        (longest / 4).max(1)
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
             Runs stop when their 100-episode mean reaches 200; after a seed stops, line and band are \
             those of the seeds still training.",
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
                 potential-based form (not in the paper), {}; 100-episode moving average, band across seeds \
                 (of the seeds still training, once some have stopped).",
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

/// Draws the report's charts into `out`: every learning-curve figure and
/// the Q-surface (with its values as CSV). The strips and GIFs of
/// [`flights`] are [`draw_figures`]'s.
pub fn draw_charts(r: &Reproduction, out: &Path) -> Result<(), PaperError> {
    for dir in ["figures", "data"] {
        let path = out.join(dir);
        std::fs::create_dir_all(&path).map_err(|source| PaperError::Write { path, source })?;
    }
    if r.has(Protocol::Paper) {
        for figure in curve_figures(r) {
            draw_curves(
                r,
                out,
                &figure.file,
                &figure.title,
                &figure.ids,
                figure.smoothing,
            )?;
        }
    }
    if let Some(surface) = &r.q_surface {
        q_surface_heatmaps(out.join(Q_SURFACE_PNG), Q_SURFACE_TITLE, surface)?;
        write_file(out, Q_SURFACE_CSV, surface.to_csv().as_bytes())?;
    }
    ours::draw_charts(r, out)
}

/// One chart series per experiment of `ids`, labelled as the experiment,
/// its runs' values as `runs` takes them from the outcome.
fn labelled_series(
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

/// Draws learning curves of `ids` into `out/file`.
fn draw_curves(
    r: &Reproduction,
    out: &Path,
    file: &str,
    title: &str,
    ids: &[&str],
    smoothing: Smoothing,
) -> Result<(), PaperError> {
    let series = labelled_series(r, ids, Outcome::scores);
    learning_curves(out.join(file), title, &series, smoothing)?;
    Ok(())
}

/// One agent flown on the first held-out episode for its strip and GIF.
pub struct Flight {
    /// The agent's label.
    pub label: String,
    /// Its run (seed 0 flies), or none for gymnasium's heuristic.
    pub run: Option<Run>,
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
    let mut ids = Vec::new();
    if r.has(Protocol::Paper) {
        ids.extend(ids_of(&[&TABLE_1, &POTENTIAL]));
    }
    if r.has(Protocol::Lunarlab) {
        // A preset may train only some of lunarlab's rows (`only`).
        ids.extend(
            ours::FLOWN
                .into_iter()
                .filter(|id| r.outcomes.iter().any(|o| o.experiment.id == *id)),
        );
    }
    let mut flights: Vec<Flight> = ids
        .into_iter()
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

/// Every figure of the report into `out`: the charts ([`draw_charts`]) and
/// a strip and GIF of one held-out episode (the first, [`EVAL_SEED_BASE`])
/// of every [`flights`] agent, `jobs` flown at once.
pub fn draw_figures(r: &Reproduction, out: &Path, jobs: usize) -> Result<(), PaperError> {
    for dir in ["figures", "strips", "gifs", "data"] {
        let path = out.join(dir);
        std::fs::create_dir_all(&path).map_err(|source| PaperError::Create { path, source })?;
    }
    draw_charts(r, out)?;
    let flown = lunarlab_train::in_parallel(jobs, &flights(r), |flight| fly(flight, out));
    flown.into_iter().collect()
}

/// Records one flight's episode: its run's seed 0 acting greedily in the
/// environment it was trained in, or gymnasium's heuristic in the default
/// one.
fn fly(flight: &Flight, out: &Path) -> Result<(), PaperError> {
    let targets = Targets {
        gif: Some(&out.join(&flight.gif)),
        strip: Some(&out.join(&flight.strip)),
        every: STRIP_EVERY,
        columns: STRIP_COLUMNS,
    };
    let trained = match &flight.run {
        Some(run) => Some((run.load_seed(0)?, run.config().agent.env())),
        None => None,
    };
    let (policy, config): (Box<dyn Policy + '_>, _) = match &trained {
        Some((agent, config)) => (agent.policy(0.0), *config),
        None => (
            Box::new(BaselinePolicy::heuristic(false)),
            LunarLanderConfig::default(),
        ),
    };
    let episode = Episode {
        config,
        seed: EVAL_SEED_BASE,
        pilot: Pilot::Policy(policy),
    };
    lunarlab_render::record(episode, targets)?;
    Ok(())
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

/// The plan as TOML, after `--seeds`.
fn plan_toml(r: &Reproduction) -> String {
    toml::to_string(&r.plan)
        .map_or_else(|_| r.plan_text.trim().to_string(), |t| t.trim().to_string())
}

/// Why our numbers can differ from the paper's, from this run's numbers and
/// configurations.
fn differences(r: &Reproduction) -> String {
    let deep: Vec<f64> = TABLE_1[3..]
        .iter()
        .map(|id| r.outcome(id).metric(Metric::Score).mean)
        .collect();
    let (lo, hi) = deep
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let heuristic = *r.outcome("dqn-heuristic").config().agent.heuristic();
    let mc_fuel = r.outcome("table1-monte-carlo").metric(Metric::Fuel).mean;
    let monte_carlo = if mc_fuel > 10.0 {
        format!(
            "Our Monte Carlo agent fires an engine on {mc_fuel:.1} steps per episode where the paper's sits still (0.72): \
             its returns are mostly negative, so an untried action's zero value beats every tried one, and zero \
             initialisation makes it explore rather than freeze on action 0."
        )
    } else {
        format!("Our Monte Carlo agent, like the paper's, barely fires ({mc_fuel:.1} steps per episode).")
    };
    format!(
        "Why ours can differ from the paper: the deep agents stop training when their 100-episode training mean \
         first reaches 200 (the paper's early stop; it gives no threshold), and the policy of that moment is the one \
         evaluated: here the six deep agents of Table 1 score {lo:.1} to {hi:.1} on average. The paper gives no \
         seeds and no episode counts, and neither the heuristic's decay factor p nor the pad radius (here p = {} \
         every {} episodes and radius {}). {monte_carlo} The environment is gymnasium's LunarLander-v3, checked against \
         recordings of gymnasium itself.",
        heuristic.decay, heuristic.decay_every, heuristic.pad_radius,
    )
}

/// The report as data.
pub fn build(r: &Reproduction) -> Report {
    let description = &r.description;
    let command = match r.seeds_override {
        Some(n) => format!("lunarlab reproduce --preset {} --seeds {n}", r.preset),
        None => format!("lunarlab reproduce --preset {}", r.preset),
    };
    let facts = vec![
        format!("Command: {command}"),
        format!("Preset: {} ({description})", r.preset),
        format!(
            "Seeds: {} per experiment, Figure 2: {}; held-out evaluation: {} episodes per seed from reset seed 2^40",
            r.plan.seeds, r.plan.figure2_seeds, r.plan.eval_episodes
        ),
        format!("Machine: {}", r.machine),
        format!("Built by {}", r.built_by),
        "Wall time of each stage: timings.json beside this page (kept off the page, with the command line and --jobs, so that a report rebuilt on the same machine is the same bit for bit)".into(),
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
                "{}: frames every {STRIP_EVERY} steps of held-out episode 2^40 ({})",
                f.label, f.pilot
            ),
            link: Some(f.gif),
        })
        .collect();
    let mut sections = Vec::new();
    if r.has(Protocol::Paper) {
        sections.extend([
        section(
            "claims",
            "Which of the paper's claims held",
            vec![
                paragraph(
                    "Each claim is checked against the numbers below. For a comparison between agents, held means \
                     the 95% intervals across seeds separate in the claimed direction (and, for a claim about the size \
                     of a gain, that our gain is at least half the paper's); weak means only the means point that way, \
                     so more seeds would be needed; not held means our means say otherwise. Claims about counts, \
                     thresholds or positions state their own rule in the evidence.",
                ),
                Block::Claims(claims::claims(r)),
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
        ]);
    }
    if r.has(Protocol::Lunarlab) {
        sections.extend(ours::sections(r));
    }
    sections.extend([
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
                     The raw data is beside it: data/training-episodes.csv.gz (every training episode of every seed, \
                     gzip-compressed), data/validation-checks.csv (every greedy validation check during training, with the validation \
                     episodes it played: fewer than all when racing stopped it early), \
                     data/evaluation-episodes.csv (every held-out episode), data/summary.csv (every measured table \
                     cell, with its interval and the paper's value) and results.json (this report as data). \
                     The plan, with any --seeds applied:",
                ),
                Block::Preformatted(plan_toml(r)),
                paragraph(if r.has(Protocol::Paper) {
                    differences(r)
                } else {
                    String::new()
                }),
            ],
        ),
    ]);
    Report {
        title: "lunarlab: reproducing \"Vanishing Bias Heuristic-guided Reinforcement Learning\""
            .into(),
        facts,
        sections,
    }
}

/// `bytes` gzip-compressed (deterministically: no file name or time in
/// the header), so the training log of a full run is small enough to
/// commit beside the report that links it.
fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    encoder.write_all(bytes).expect("writing to memory");
    encoder.finish().expect("writing to memory")
}

/// Writes `bytes` to `out/name` atomically.
fn write_file(out: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, PaperError> {
    let path = out.join(name);
    lunarlab_io::write_atomic(&path, bytes).map_err(|source| PaperError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Writes `index.html`, `README.md`, `results.json` and the CSVs into
/// `out` (the figures must be drawn already: see [`curve_figures`],
/// [`flights`], [`Q_SURFACE_PNG`]) and returns their paths.
pub fn write(r: &Reproduction, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    r.check()?;
    let report = build(r);
    let mut written = vec![
        write_file(
            out,
            "data/training-episodes.csv.gz",
            &gzip(training_csv(r).as_bytes()),
        )?,
        write_file(
            out,
            "data/validation-checks.csv",
            data::validation_csv(r).as_bytes(),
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
    if let Some(choice) = ours::sweep_choice(r) {
        written.push(write_file(
            out,
            sweep::CHOSEN_FILE,
            choice.to_toml().as_bytes(),
        )?);
    }
    written.push(markdown::write_markdown(&report, out, "README.md")?);
    written.push(html::write_html(&report, out)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_experiment_is_drawn_or_tabled_once() {
        let mut ids = ids_of(&[&TABLE_1, &POTENTIAL, &TILES, &FIGURE_2]);
        ids.sort_unstable();
        let mut all: Vec<&str> = EXPERIMENTS
            .iter()
            .filter(|e| e.stage.part() == Protocol::Paper)
            .map(|e| e.id)
            .collect();
        all.sort_unstable();
        assert_eq!(ids, all);
        let mut unique: Vec<&str> = EXPERIMENTS.iter().map(|e| e.id).collect();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), EXPERIMENTS.len());
        assert!(EXPERIMENTS
            .iter()
            .filter(|e| e.stage != Stage::Tabular)
            .all(|e| !e.id.starts_with("tiles")));
    }

    #[test]
    fn an_incomplete_reproduction_is_refused_before_anything_is_written() {
        let nothing = Evaluation {
            episodes: Vec::new(),
            metrics: PaperMetrics::from_episodes(&[]),
        };
        let plan = Plan::from_toml(
            "seeds = 1\neval_episodes = 1\ntabular_sets = []\ndeep_sets = []\nfigure2_seeds = 1\nfigure2_sets = []",
            "test",
            None,
        )
        .unwrap();
        let r = Reproduction {
            preset: "test".into(),
            plan_text: String::new(),
            description: String::new(),
            plan,
            seeds_override: None,
            protocols: vec![Protocol::Paper],
            machine: String::new(),
            built_by: String::new(),
            outcomes: Vec::new(),
            epsilon: Vec::new(),
            gym: nothing,
            q_surface: None,
        };
        let dir = std::env::temp_dir().join("lunarlab-paper-incomplete-test");
        let err = write(&r, &dir).unwrap_err();
        assert!(matches!(err, PaperError::Incomplete(_)), "{err}");
        assert!(err.to_string().contains("table1-q-learning"), "{err}");
        assert!(!dir.join("index.html").exists());
    }

    #[test]
    fn every_reproduce_preset_is_a_valid_plan_of_valid_configs() {
        assert!(plan::REPRODUCE_PRESETS.len() >= 3);
        for (name, _) in plan::REPRODUCE_PRESETS {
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
        let e = crate::plan::experiment_by_id("sweep-off");
        assert_eq!(fewer.seeds_of(e), vec![100]);
        let (full, _) = named_plan("full", None).unwrap();
        let swept = crate::plan::experiment_by_id("lunarlab-dqn-heuristic-tuned");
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
