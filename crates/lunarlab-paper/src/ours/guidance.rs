//! The report's "Guidance from the controller" section (lunarlab's, beyond
//! the paper): a strong DQN, and gymnasium's landing controller as a
//! teacher (demonstrations, guided exploration, jump-start), each compared
//! with its unguided baseline on the verdict seeds. Every controller step is
//! an env step, so it is in the curves and the steps to 200.

use std::path::Path;

use lunarlab_eval::Aggregate;
use lunarlab_report::{Block, Claim, Section, Table, Verdict};

use super::{
    area, draw_validation_curves, failures, first, has, metric_over, percent, step_budget,
    steps_to_200, verdict, GRID_STEPS,
};
use crate::blocks::{figure, paragraph, section};
use crate::claims;
use crate::model::{agg, Metric, Reproduction};
use crate::tables::{columns, mean_cell, number, text};
use crate::PaperError;

/// `(row, baseline)` of every comparison, in the table's order after the two
/// baselines.
const PAIRS: [(&str, &str); 6] = [
    ("lunarlab-dqn-demos", "lunarlab-dqn"),
    ("lunarlab-dqn-guided-explore", "lunarlab-dqn"),
    ("lunarlab-dqn-jumpstart", "lunarlab-dqn"),
    ("lunarlab-dqn-guided", "lunarlab-dqn-strong"),
    ("lunarlab-dqn-strong-guided-explore", "lunarlab-dqn-strong"),
    ("lunarlab-dqn-strong-jumpstart", "lunarlab-dqn-strong"),
];

/// Seeds a verdict needs to be held (the full preset's verdict seeds).
const VERDICT_SEEDS: usize = 10;

/// The two unguided baselines.
const BASELINES: [&str; 2] = ["lunarlab-dqn", "lunarlab-dqn-strong"];

/// Where the section's figure goes.
pub(super) const GUIDE_PNG: &str = "figures/validation-guidance.png";

/// The section's rows that were trained, baselines first; none when no
/// guided row was (the full preset leaves them to the guide preset).
fn rows(r: &Reproduction) -> Vec<&'static str> {
    if !PAIRS.iter().any(|(row, _)| has(r, row)) {
        return Vec::new();
    }
    BASELINES
        .into_iter()
        .chain(PAIRS.iter().map(|(row, _)| *row))
        .filter(|id| has(r, id))
        .collect()
}

fn table(r: &Reproduction) -> Option<Table> {
    let ids = rows(r);
    let o = r.outcome(ids.first()?);
    let rows = ids
        .iter()
        .map(|id| {
            let o = r.outcome(id);
            let (crashed, hovered) = failures(o);
            vec![
                text(o.experiment.label),
                number(o.seeds() as f64, 0),
                mean_cell(&agg(&steps_to_200(o)), None, 0),
                mean_cell(&agg(&area(o)), None, 1),
                mean_cell(&metric_over(o, Metric::Score, o.seeds()), None, 1),
                mean_cell(&metric_over(o, Metric::Success, o.seeds()), None, 2),
                percent(crashed + hovered),
            ]
        })
        .collect();
    Some(Table {
        caption: "Guidance from the controller: learning speed and the final agent".into(),
        basis: format!(
            "lunarlab protocol, {} env steps per run, the controller's steps included. Steps to 200: env steps \
             until a greedy check on {} validation episodes scores 200 (censored at the budget). Mean \
             validation score: the area under the validation curve over the budget. Test score and success: the \
             best-validated weights on the held-out episodes. Means across seeds with 95% bootstrap intervals. \
             The strong baseline and the guides' choice were made on training seeds 100 and 101 and validation \
             episodes only (scripts/strong-sweep.sh, scripts/guide-study.sh).",
            step_budget(o),
            o.config().validation.episodes,
        ),
        columns: columns(
            "Agent",
            &[
                "Seeds",
                "Env steps to validation 200",
                "Mean validation score",
                "Test score",
                "Success",
                "Crashed or hovering",
            ],
        ),
        rows,
        notes: Vec::new(),
    })
}

/// No lasting bias: the guided row's final test score is not below the
/// baseline's interval. Held when its mean is at or above the baseline's
/// lower bound; not held when its whole interval is below it; weak otherwise.
pub(super) fn no_lasting_bias(guided: &Aggregate, plain: &Aggregate) -> Verdict {
    if guided.mean >= plain.mean_ci.0 {
        Verdict::Held
    } else if guided.mean_ci.1 < plain.mean_ci.0 {
        Verdict::NotHeld
    } else {
        Verdict::Weak
    }
}

fn claims(r: &Reproduction) -> Vec<Claim> {
    let show = |a: &Aggregate, d: usize| {
        format!("{:.d$} [{:.d$}, {:.d$}]", a.mean, a.mean_ci.0, a.mean_ci.1)
    };
    let pairs = std::iter::once(("lunarlab-dqn-strong", "lunarlab-dqn")).chain(PAIRS);
    pairs
        .filter(|(row, base)| has(r, row) && has(r, base))
        .flat_map(|(row, base)| {
            let (o, b) = (r.outcome(row), r.outcome(base));
            let n = o.seeds().min(b.seeds());
            let steps = agg(first(&steps_to_200(o), n));
            let steps_base = agg(first(&steps_to_200(b), n));
            let score = metric_over(o, Metric::Score, n);
            let score_base = metric_over(b, Metric::Score, n);
            let (what, than) = (o.experiment.label, b.experiment.label);
            // An effect is claimed on 10 seeds: fewer give weak at most.
            let decided = |v: Verdict| match v {
                Verdict::Held if n < VERDICT_SEEDS => Verdict::Weak,
                v => v,
            };
            let few = if n < VERDICT_SEEDS {
                format!(" Only {n} seeds: held needs {VERDICT_SEEDS}.")
            } else {
                String::new()
            };
            [
                claims::claim(
                    &format!("{what} reaches a validation score of 200 in fewer env steps than {than}."),
                    "ours (guidance that vanishes: faster early training)",
                    decided(verdict(&claims::negate(&steps), &claims::negate(&steps_base))),
                    format!(
                        "On {n} training seeds, the controller's steps counted: {} env steps against {}. Held needs \
                         the 95% intervals to separate; weak, the means only.{few}",
                        show(&steps, 0),
                        show(&steps_base, 0)
                    ),
                ),
                claims::claim(
                    &format!("{what} leaves no lasting bias: its final test score is not below {than}'s."),
                    "ours (guidance that vanishes: no lasting bias)",
                    decided(no_lasting_bias(&score, &score_base)),
                    format!(
                        "On {n} training seeds: {} against {}. Held needs the mean at or above the baseline's lower \
                         bound; not held, the whole interval below it; weak, otherwise.{few}",
                        show(&score, 1),
                        show(&score_base, 1)
                    ),
                ),
            ]
        })
        .collect()
}

/// The section, if its rows were trained.
pub(super) fn section_of(r: &Reproduction) -> Option<Section> {
    let table = table(r)?;
    let mut blocks = vec![
        paragraph(
            "Beyond the paper: gymnasium's landing controller as a teacher whose bias fades to nothing, in the data \
             and actions rather than the reward. Demonstrations: the first 20 episodes are the controller's, kept in \
             a buffer of their own; each batch takes a share of them falling from a half to none by 100,000 env \
             steps (300,000 for dqn-guided), with DQfD's large-margin loss on the same schedule. Guided exploration: an exploration step \
             follows the controller with a probability falling from 0.5 to 0 by 100,000 steps. Jump-start: the \
             controller flies the first steps of each episode, fewer after each passed validation check, none \
             after 150,000 steps. The strong baseline is the paper's Algorithm 2 with 3-step returns, a dueling \
             head and prioritized replay.",
        ),
        figure(
            GUIDE_PNG,
            format!(
                "Greedy validation score against env steps, the controller's included: line = mean across seeds \
                 of each seed's latest check on a grid of {GRID_STEPS} env steps; band = lowest to highest seed."
            ),
        ),
        Block::Table(table),
    ];
    let verdicts = claims(r);
    if !verdicts.is_empty() {
        blocks.push(Block::Claims(verdicts));
    }
    Some(section(
        "guidance",
        "Guidance from the controller, against a strong DQN",
        blocks,
    ))
}

/// Draws the section's figure.
pub(super) fn draw(r: &Reproduction, out: &Path) -> Result<(), PaperError> {
    let ids = rows(r);
    if ids.is_empty() {
        return Ok(());
    }
    draw_validation_curves(
        r,
        &out.join(GUIDE_PNG),
        "Guidance from the controller: greedy validation score (lunarlab protocol)",
        &ids,
    )
}
