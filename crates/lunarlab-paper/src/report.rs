//! The report as data: its facts, and its sections in the order they read
//! (the paper's claims, tables and figures, lunarlab's protocol, the
//! gallery, and the method).

use lunarlab_report::{Block, Figure, Report, Section};
use lunarlab_train::Protocol;

use crate::blocks::{figure, paragraph, section};
use crate::claims;
use crate::figures::{curve_figures, flights, Q_SURFACE_PNG, STRIP_EVERY};
use crate::groups::TABLE_1;
use crate::model::{Metric, Reproduction};
use crate::ours;
use crate::tables::{
    behaviour_table, epsilon_table, figure_2_table, iqm_table, other_experiments_table,
    sample_efficiency, table_1, table_1_beyond, tile_table,
};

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
    let mut sections = Vec::new();
    if r.has(Protocol::Paper) {
        sections.extend(paper_sections(r));
    }
    if r.has(Protocol::Lunarlab) {
        sections.extend(ours::sections(r));
    }
    sections.extend([episodes_section(r), method_section(r)]);
    Report {
        title: "lunarlab: reproducing \"Vanishing Bias Heuristic-guided Reinforcement Learning\""
            .into(),
        facts: facts(r),
        sections,
    }
}

/// The facts above the report: how it was made, on what, by what.
fn facts(r: &Reproduction) -> Vec<String> {
    let description = &r.description;
    let command = match r.seeds_override {
        Some(n) => format!("lunarlab reproduce --preset {} --seeds {n}", r.preset),
        None => format!("lunarlab reproduce --preset {}", r.preset),
    };
    let seeds = match (&r.plan.lunarlab, r.plan.paper) {
        // A preset of lunarlab's part alone: the counts it trains.
        (Some(l), false) => [
            (l.seeds, "per row"),
            (l.verdict_seeds, "per verdict row"),
            (l.sweep_seeds, "per sweep configuration"),
            (l.efficient_seeds, "per few-steps row"),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect::<Vec<_>>()
        .join(", "),
        _ => format!(
            "{} per experiment, Figure 2: {}",
            r.plan.seeds, r.plan.figure2_seeds
        ),
    };
    vec![
        format!("Command: {command}"),
        format!("Preset: {} ({description})", r.preset),
        format!(
            "Seeds: {seeds}; held-out evaluation: {} episodes per seed from reset seed 2^40",
            r.plan.eval_episodes
        ),
        format!("Machine: {}", r.machine),
        format!("Built by {}", r.built_by),
        "Wall time of each stage: timings.json beside this page (kept off the page, with the command line and --jobs, so that a report rebuilt on the same machine is the same bit for bit)".into(),
    ]
}

/// The sections of the paper's protocol: its claims checked, then its
/// tables and figures in the paper's order.
fn paper_sections(r: &Reproduction) -> Vec<Section> {
    let mut sections = vec![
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
            vec![Block::Table(table_1(r)), Block::Table(table_1_beyond(r))],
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
            "other-experiments",
            "The paper's other experiments",
            vec![Block::Table(other_experiments_table(r))],
        ),
        section(
            "behaviour",
            "How they fly",
            vec![Block::Table(behaviour_table(r))],
        ),
    ];
    sections.extend(paper_figures(r));
    sections
}

/// The paper's figures: Figure 1 with the heuristics' curves, Figure 2 and
/// the Q-value surfaces.
fn paper_figures(r: &Reproduction) -> [Section; 3] {
    let curves = curve_figures(r);
    let curve = |file: &str| {
        let c = curves
            .iter()
            .find(|c| c.file == file)
            .expect("a known figure");
        figure(&c.file, c.caption.clone())
    };
    [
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
    ]
}

/// The gallery: every flown agent's strip, linking its GIF.
fn episodes_section(r: &Reproduction) -> Section {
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
    )
}

/// The method: where the data is, the plan, and why ours can differ.
fn method_section(r: &Reproduction) -> Section {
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
    )
}
