//! lunarlab's protocol in the report: Table 1 under both protocols beside
//! the paper, the ablation behind each deviation, the heuristic sweep (judged
//! on validation episodes only), and learning speed as greedy validation
//! score against env steps, with the heuristic verdicts on their seeds.

use std::path::Path;

use lunarlab_env::Termination;
use lunarlab_episode::EpisodeSummary;
use lunarlab_eval::Aggregate;
use lunarlab_plot::{learning_curves, Smoothing};
use lunarlab_report::{Block, Cell, Claim, Section, Table, Verdict};
use lunarlab_runs::ValidationRow;

use crate::blocks::{figure, paragraph, section};
use crate::claims;
use crate::model::{across, agg, labelled_series, Metric, Outcome, Reproduction};
use crate::tables::{columns, mean_cell, number, seed_list, text};
use crate::PaperError;

mod continuous;
mod efficient;
mod guidance;
mod headline;
mod study;
mod swept;

use headline::headline;
pub(crate) use swept::sweep_choice;
use swept::{provenance, sweep_table};

/// The rows the learning-speed figure and verdicts compare, plain DQN first.
const SPEED: [&str; 5] = [
    "lunarlab-dqn",
    "lunarlab-dqn-heuristic-tuned",
    "lunarlab-dqn-hurl",
    "lunarlab-dqn-heuristic",
    "lunarlab-dqn-potential",
];

/// The agents of lunarlab's protocol whose episodes the report shows.
pub(super) const FLOWN: [&str; 4] = [
    "lunarlab-dqn",
    "lunarlab-dqn-heuristic-tuned",
    "lunarlab-dqn-hurl",
    "lunarlab-dqn-guided",
];

/// Where the learning-speed figure goes.
const SPEED_PNG: &str = "figures/validation-dqn.png";

/// Env steps between two points of a validation curve.
const GRID_STEPS: u64 = 10_000;

/// The first `n` seeds' values of a per-seed quantity.
fn first<T>(values: &[T], n: usize) -> &[T] {
    &values[..n.min(values.len())]
}

/// A validation curve on a grid of `step` env steps up to `budget`: at
/// each point, the score of the latest check at or before it (the first
/// check before there is one).
fn on_grid(checks: &[ValidationRow], budget: u64, step: u64) -> Vec<f64> {
    let points = budget / step;
    (1..=points)
        .map(|i| {
            let at = i * step;
            checks
                .iter()
                .rev()
                .find(|c| c.env_steps <= at)
                .or(checks.first())
                .map_or(f64::NAN, |c| c.score)
        })
        .collect()
}

/// How a row's checks race, for a caption: a raced check enters the curve
/// with its partial mean, which is biased low.
fn race_note(o: &Outcome) -> String {
    match o.config().validation.race {
        Some(race) => format!(
            " Checks race (first {}, z {}): a check that can no longer beat the best full check stops and \
             enters the curve with its partial mean, which is biased low; steps to 200 are unchanged by it.",
            race.first, race.z
        ),
        None => String::new(),
    }
}

/// The env-step budget of an outcome's runs.
fn step_budget(o: &Outcome) -> u64 {
    o.config().stop.env_steps
}

/// The env steps a seed trained: its budget, or fewer if its episode cap
/// ended it first.
fn trained_steps(o: &Outcome, seed: usize) -> u64 {
    o.results[seed].env_steps.min(step_budget(o))
}

/// Area under each seed's validation curve over the steps it trained,
/// divided by them: the mean greedy validation score during training.
fn area(o: &Outcome) -> Vec<f64> {
    o.validation
        .iter()
        .enumerate()
        .map(|(seed, checks)| {
            let grid = on_grid(checks, trained_steps(o, seed).max(GRID_STEPS), GRID_STEPS);
            grid.iter().sum::<f64>() / grid.len().max(1) as f64
        })
        .collect()
}

/// Env steps until the first validation score of at least 200, per seed; a
/// seed that never got there is counted at the steps it trained (a
/// censored value).
fn steps_to_200(o: &Outcome) -> Vec<f64> {
    o.validation
        .iter()
        .enumerate()
        .map(|(seed, checks)| {
            checks
                .iter()
                .find(|c| c.score >= 200.0)
                .map_or(trained_steps(o, seed), |c| {
                    c.env_steps.min(trained_steps(o, seed))
                }) as f64
        })
        .collect()
}

fn censored(o: &Outcome) -> usize {
    o.validation
        .iter()
        .filter(|checks| checks.iter().all(|c| c.score < 200.0))
        .count()
}

/// Whether a held-out episode crashed or flew out of bounds.
fn crashed(e: &EpisodeSummary) -> bool {
    matches!(
        e.termination,
        Some(Termination::Crashed | Termination::OutOfBounds)
    )
}

/// How often held-out episodes end badly: crashed or out of bounds, and
/// hovering until the time limit.
fn failures(o: &Outcome) -> (f64, f64) {
    let episodes: Vec<&EpisodeSummary> = o
        .results
        .iter()
        .flat_map(|r| &r.evaluation.episodes)
        .collect();
    let n = episodes.len().max(1) as f64;
    let crashed = episodes.iter().filter(|e| crashed(e)).count();
    let hovered = episodes.iter().filter(|e| e.truncated).count();
    (crashed as f64 / n, hovered as f64 / n)
}

fn has(r: &Reproduction, id: &str) -> bool {
    r.outcomes.iter().any(|o| o.experiment.id == id)
}

/// A metric across an outcome's first `seeds` seeds.
fn metric_over(o: &Outcome, metric: Metric, seeds: usize) -> Aggregate {
    across(
        first(&o.results, seeds).iter().map(|r| &r.evaluation),
        metric,
    )
}

fn dash() -> Cell {
    text("-")
}

fn percent(fraction: f64) -> Cell {
    text(format!("{:.1}%", 100.0 * fraction))
}

/// The ablation behind the two deviations a deep row has: the buffer, and
/// the stop rule with the weights it evaluates.
fn ablation(r: &Reproduction) -> Option<Table> {
    let seeds = r.plan.lunarlab.as_ref()?.seeds as usize;
    if !has(r, "lunarlab-dqn-replay-1e4") {
        return None;
    }
    let cells = [
        (
            "dqn",
            "lunarlab-dqn-replay-1e4",
            "dqn-replay-1e5",
            "lunarlab-dqn",
        ),
        (
            "dqn-heuristic",
            "lunarlab-dqn-heuristic-replay-1e4",
            "dqn-heuristic-replay-1e5",
            "lunarlab-dqn-heuristic",
        ),
    ];
    let rows = cells
        .iter()
        .map(|ids| {
            let label = if ids.0 == "dqn" {
                "DQN"
            } else {
                "DQN+Heuristic (paper-literal)"
            };
            let cell = |id: &str| {
                if has(r, id) {
                    mean_cell(&metric_over(r.outcome(id), Metric::Score, seeds), None, 1)
                } else {
                    dash()
                }
            };
            vec![
                text(label),
                cell(ids.0),
                cell(ids.1),
                cell(ids.2),
                cell(ids.3),
            ]
        })
        .collect();
    Some(Table {
        caption: "Ablation: replay buffer and model selection (lunarlab's deviations for the deep agents)".into(),
        basis: format!(
            "Mean held-out score across {}, with its 95% bootstrap interval. Paper stop: training \
             stops at the first 100-episode training mean of 200 and its final weights are evaluated. \
             Best-validated: a fixed budget of env steps, and the weights of the best greedy validation check.",
            seed_list(seeds),
        ),
        columns: columns(
            "Agent",
            &[
                "buffer 10^4, paper stop",
                "buffer 10^4, best-validated",
                "buffer 10^5, paper stop",
                "buffer 10^5, best-validated",
            ],
        ),
        rows,
        notes: vec![
            "The paper's text gives 10^4 for the buffer; its base code (Udacity's DQN) uses 10^5.".into(),
        ],
    })
}

/// Held when the intervals separate in the claimed direction, weak when
/// only the means do.
fn verdict(better: &Aggregate, worse: &Aggregate) -> Verdict {
    if better.mean_ci.0 > worse.mean_ci.1 {
        Verdict::Held
    } else if better.mean > worse.mean {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

fn speed_table(r: &Reproduction) -> Option<Table> {
    let ids: Vec<&str> = SPEED.iter().copied().filter(|id| has(r, id)).collect();
    let rows = ids
        .iter()
        .map(|id| {
            let o = r.outcome(id);
            vec![
                text(o.experiment.label),
                number(o.seeds() as f64, 0),
                mean_cell(&agg(&area(o)), None, 1),
                mean_cell(&agg(&steps_to_200(o)), None, 0),
                text(format!("{} of {}", censored(o), o.seeds())),
            ]
        })
        .collect();
    let o = r.outcome(ids.first()?);
    Some(Table {
        caption: "Learning speed: greedy validation score against env steps".into(),
        basis: format!(
            "lunarlab protocol, {} env steps per run. Mean validation score: the area under the greedy validation \
             curve ({} validation episodes from reset seed 2^39) divided by the budget.{} Steps to 200: env \
             steps until a check scores 200, counted at the budget for seeds that never did (censored). Means \
             across seeds with 95% bootstrap intervals. The swept constants were chosen on these same validation \
             episodes (with other training seeds), so the comparison leans their way, if anything.",
            step_budget(o),
            o.config().validation.episodes,
            race_note(o),
        ),
        columns: columns(
            "Agent",
            &[
                "Seeds",
                "Mean validation score",
                "Env steps to validation 200",
                "Seeds that never reached 200",
            ],
        ),
        rows,
        notes: Vec::new(),
    })
}

/// The heuristic questions, answered on the verdict seeds.
fn speed_claims(r: &Reproduction) -> Vec<Claim> {
    let plain = "lunarlab-dqn";
    if !has(r, plain) {
        return Vec::new();
    }
    let base = r.outcome(plain);
    [
        ("lunarlab-dqn-heuristic-tuned", "the swept vanishing-bias heuristic"),
        ("lunarlab-dqn-hurl", "HuRL"),
    ]
    .iter()
    .filter(|(id, _)| has(r, id))
    .flat_map(|&(id, what)| {
        let o = r.outcome(id);
        let n = base.seeds().min(o.seeds());
        let area_plain = agg(first(&area(base), n));
        let area_guided = agg(first(&area(o), n));
        let steps_plain = agg(first(&steps_to_200(base), n));
        let steps_guided = agg(first(&steps_to_200(o), n));
        let by_area = verdict(&area_guided, &area_plain);
        let by_steps = verdict(&claims::negate(&steps_guided), &claims::negate(&steps_plain));
        let show = |a: &Aggregate, d: usize| {
            format!("{:.d$} [{:.d$}, {:.d$}]", a.mean, a.mean_ci.0, a.mean_ci.1)
        };
        [
            claims::claim(
                &format!("DQN with {what} learns faster than plain DQN: a higher mean validation score over the budget."),
                "ours (the paper's claim that the heuristic speeds early training, tested fairly)",
                by_area,
                format!(
                    "On {n} training seeds: {} against {} for plain DQN. Held needs the 95% intervals to separate; weak, the means only.",
                    show(&area_guided, 1),
                    show(&area_plain, 1)
                ),
            ),
            claims::claim(
                &format!("DQN with {what} reaches a validation score of 200 in fewer env steps than plain DQN."),
                "ours",
                by_steps,
                format!(
                    "On {n} training seeds: {} env steps against {} (seeds that never reached 200 counted at the budget). \
                     Held needs the 95% intervals to separate; weak, the means only.",
                    show(&steps_guided, 0),
                    show(&steps_plain, 0)
                ),
            ),
        ]
    })
    .collect()
}

/// What the tile-coded agents gain from keeping their best-validated table.
fn tabular_table(r: &Reproduction) -> Option<Table> {
    let rows: Vec<Vec<Cell>> = [
        ("Q Learning", "table1-q-learning", "lunarlab-q-learning"),
        ("SARSA", "table1-sarsa", "lunarlab-sarsa"),
        ("Monte Carlo", "table1-monte-carlo", "lunarlab-monte-carlo"),
    ]
    .iter()
    .filter(|(_, _, ours)| has(r, ours))
    .map(|&(label, paper, ours)| {
        let o = r.outcome(ours);
        let selected: Vec<f64> = o
            .results
            .iter()
            .map(|s| s.selected.map_or(f64::NAN, |c| c.episode as f64))
            .collect();
        let final_table = if has(r, paper) {
            mean_cell(&r.outcome(paper).metric(Metric::Score), None, 1)
        } else {
            dash()
        };
        vec![
            text(label),
            final_table,
            mean_cell(&o.metric(Metric::Score), None, 1),
            mean_cell(&agg(&selected), None, 0),
        ]
    })
    .collect();
    let o = r.outcome(
        [
            "lunarlab-q-learning",
            "lunarlab-sarsa",
            "lunarlab-monte-carlo",
        ]
        .into_iter()
        .find(|id| has(r, id))?,
    );
    Some(Table {
        caption: "Tile-coded agents: the final table against the best-validated one".into(),
        basis: format!(
            "The same training ({} episodes, {}); the final table is the paper protocol's row, the best-validated \
             one the table of the best greedy check on {} validation episodes every {} episodes. Mean held-out \
             score across seeds with 95% bootstrap intervals.",
            o.budget(),
            seed_list(o.seeds()),
            o.config().validation.episodes,
            o.config().validation.every,
        ),
        columns: columns(
            "Agent",
            &["Final table", "Best-validated table", "Episode of the chosen table"],
        ),
        rows,
        notes: Vec::new(),
    })
}

/// Every deviation of lunarlab's protocol from the paper's, with what
/// justifies it.
fn deviations(r: &Reproduction) -> String {
    let dqn = r
        .outcomes
        .iter()
        .find(|o| o.experiment.id == "lunarlab-dqn");
    let (steps, every, episodes) = dqn.map_or((0, 0, 0), |o| {
        let v = o.config().validation;
        (step_budget(o), v.every, v.episodes)
    });
    format!(
        "Deviations of lunarlab's protocol from the paper's (configs/protocols/), each with its evidence: \
         (1) the deep agents train a fixed budget of {steps} env steps instead of stopping at the first 100-episode \
         training mean of 200, and (2) are evaluated with the weights of their best greedy validation check \
         ({episodes} episodes every {every} training episodes, reset seeds from 2^39, never a test seed) instead of \
         the weights of the stop: these two go together, and the ablation table's \"paper stop\" against \
         \"best-validated\" columns measure them together; \
         (3) the replay buffer is the paper's base code's 10^5, not its text's 10^4: the ablation table's buffer \
         columns; (4) the heuristic rows marked \"swept\" use the constants the sweep chose on validation episodes \
         (the paper-literal row keeps the paper's). The tile-coded agents keep the paper's budget and only select \
         their best-validated table (the tile-coded table below). Everything else is the paper's setup."
    )
}

/// The report's sections of lunarlab's protocol.
pub(super) fn sections(r: &Reproduction) -> Vec<Section> {
    let headline = headline(r);
    let rows = !headline.rows.is_empty();
    let mut blocks = vec![paragraph(deviations(r)), Block::Table(headline)];
    blocks.extend(ablation(r).map(Block::Table));
    blocks.extend(tabular_table(r).map(Block::Table));
    let mut speed = Vec::new();
    if has(r, SPEED[0]) {
        speed.push(figure(
            SPEED_PNG,
            format!(
                "Greedy validation score against training env steps under lunarlab's protocol: line = mean across \
                 seeds of each seed's latest check, on a grid of {GRID_STEPS} env steps (before a seed's first check, \
                 at episode 30, its first check's score); band = lowest to highest seed."
            ),
        ));
    }
    speed.extend(speed_table(r).map(Block::Table));
    let verdicts = speed_claims(r);
    if !verdicts.is_empty() {
        speed.push(Block::Claims(verdicts));
    }
    match sweep_table(r) {
        Some(table) => speed.push(Block::Table(table)),
        None => speed.extend(provenance(r).map(paragraph)),
    }
    // A reproduction of the sweep alone has no rows to table.
    let mut sections = Vec::new();
    if rows {
        sections.push(section(
            "lunarlab-protocol",
            "lunarlab's protocol: agents that land",
            blocks,
        ));
    }
    // The efficient preset trains none of this section's rows.
    if !speed.is_empty() {
        sections.push(section(
            "heuristic-tested",
            "The heuristic tested fairly: learning speed and the sweep",
            speed,
        ));
    }
    sections.extend(guidance::section_of(r));
    sections.extend(study::section_of(&efficient::FEW_STEPS, r));
    sections.extend(study::section_of(&continuous::CONTINUOUS, r));
    sections
}

/// Draws the learning-speed figure and the guidance section's.
pub(super) fn draw_charts(r: &Reproduction, out: &Path) -> Result<(), PaperError> {
    guidance::draw(r, out)?;
    study::draw(&efficient::FEW_STEPS, r, out)?;
    study::draw(&continuous::CONTINUOUS, r, out)?;
    let ids: Vec<&str> = SPEED.iter().copied().filter(|id| has(r, id)).collect();
    if ids.is_empty() {
        return Ok(());
    }
    draw_validation_curves(
        r,
        &out.join(SPEED_PNG),
        "Greedy validation score during training (lunarlab protocol)",
        &ids,
    )
}

/// Draws the greedy validation score of `ids` against env steps into `path`:
/// each seed's latest check on a grid of [`GRID_STEPS`], through the steps
/// it trained (the learning-speed figure and the guidance section's).
fn draw_validation_curves(
    r: &Reproduction,
    path: &Path,
    title: &str,
    ids: &[&str],
) -> Result<(), PaperError> {
    let series = labelled_series(r, ids, |o| {
        o.validation
            .iter()
            .enumerate()
            .map(|(seed, c)| on_grid(c, trained_steps(o, seed).max(GRID_STEPS), GRID_STEPS))
            .collect()
    });
    learning_curves(path, title, &series, Smoothing::EnvSteps(GRID_STEPS))?;
    Ok(())
}
