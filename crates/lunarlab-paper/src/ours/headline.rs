//! The headline table of lunarlab's part of the report: Table 1 under both
//! protocols, the paper's published numbers beside them.

use lunarlab_report::Table;

use super::{dash, failures, has, percent};
use crate::model::{Metric, Reproduction, RESAMPLES};
use crate::published::paper_row;
use crate::tables::{columns, iqm_cell, number, text};

/// The rows of the headline table: label, the paper's row, our run of it
/// under the paper's protocol, and under lunarlab's.
const HEADLINE: [(&str, &str, Option<&str>, &str); 14] = [
    (
        "Q Learning",
        "table1-q-learning",
        Some("table1-q-learning"),
        "lunarlab-q-learning",
    ),
    (
        "SARSA",
        "table1-sarsa",
        Some("table1-sarsa"),
        "lunarlab-sarsa",
    ),
    (
        "Monte Carlo",
        "table1-monte-carlo",
        Some("table1-monte-carlo"),
        "lunarlab-monte-carlo",
    ),
    ("DQN", "dqn", Some("dqn"), "lunarlab-dqn"),
    (
        "DQN+Heuristic (paper-literal constants)",
        "dqn-heuristic",
        Some("dqn-heuristic"),
        "lunarlab-dqn-heuristic",
    ),
    (
        "DQN+Heuristic (swept constants)",
        "dqn-heuristic",
        None,
        "lunarlab-dqn-heuristic-tuned",
    ),
    (
        "Double DQN",
        "double-dqn",
        Some("double-dqn"),
        "lunarlab-double-dqn",
    ),
    (
        "Double DQN (the paper's Algorithm 2)",
        "double-dqn",
        Some("double-dqn-paper"),
        "lunarlab-double-dqn-paper",
    ),
    (
        "Double DQN+Heuristic (swept constants)",
        "double-dqn-heuristic",
        None,
        "lunarlab-double-dqn-heuristic-tuned",
    ),
    (
        "Clipped DQN",
        "clipped-dqn",
        Some("clipped-dqn"),
        "lunarlab-clipped-dqn",
    ),
    (
        "Clipped DQN+Heuristic (swept constants)",
        "clipped-dqn-heuristic",
        None,
        "lunarlab-clipped-dqn-heuristic-tuned",
    ),
    (
        "DQN+Potential",
        "",
        Some("dqn-potential"),
        "lunarlab-dqn-potential",
    ),
    ("DQN+HuRL", "", None, "lunarlab-dqn-hurl"),
    (
        "DQN, buffer 10^4 (the paper's text)",
        "",
        None,
        "lunarlab-dqn-replay-1e4",
    ),
];

/// Table 1 under both protocols, the paper beside them.
pub(super) fn headline(r: &Reproduction) -> Table {
    let rows = HEADLINE
        .iter()
        .filter(|(_, _, _, ours)| has(r, ours))
        .map(|&(label, key, paper_run, ours)| {
            let o = r.outcome(ours);
            let paper = paper_row(key);
            let paper_score = paper.map_or_else(dash, |p| number(p.score, 2));
            let paper_success = paper.map_or_else(dash, |p| number(p.success, 2));
            let (paper_protocol_score, paper_protocol_success) =
                match paper_run.filter(|id| has(r, id)) {
                    Some(id) => {
                        let p = r.outcome(id);
                        (
                            iqm_cell(&p.metric(Metric::Score), 1),
                            iqm_cell(&p.metric(Metric::Success), 2),
                        )
                    }
                    None => (dash(), dash()),
                };
            let (crashed, hovered) = failures(o);
            vec![
                text(label),
                paper_score,
                paper_success,
                paper_protocol_score,
                paper_protocol_success,
                iqm_cell(&o.metric(Metric::Score), 1),
                iqm_cell(&o.metric(Metric::Success), 2),
                percent(crashed + hovered),
                number(o.seeds() as f64, 0),
            ]
        })
        .collect();
    Table {
        caption: "Table 1 under both protocols, the paper beside them".into(),
        basis: format!(
            "IQM across training seeds (interquartile mean, rliable style) of each seed's mean over {} held-out \
             episodes (reset seeds from 2^40), with its 95% stratified-bootstrap interval ({RESAMPLES} resamples). \
             Paper protocol: the paper's stop (first 100-episode training mean of 200), the final weights, \
             buffer 10^4. lunarlab protocol: the weights (or table) of the best greedy validation check \
             (validation episodes from reset seed 2^39, apart from training and test); the deep rows also \
             train a fixed budget of env steps with buffer 10^5 (the last row keeps 10^4), the tile-coded ones \
             the paper's budget; see the deviations above. Rows differ in seeds (the verdict rows have more): \
             see the last column. Crashed or hovering: held-out episodes that crashed, left the screen or hit \
             the 1000-step limit.",
            r.plan.eval_episodes
        ),
        columns: columns(
            "Agent",
            &[
                "Paper: score",
                "Paper: success",
                "Paper protocol: score",
                "Paper protocol: success",
                "lunarlab protocol: score",
                "lunarlab protocol: success",
                "lunarlab: crashed or hovering",
                "lunarlab: seeds",
            ],
        ),
        rows,
        notes: vec![
            "The paper's Double DQN numbers (104.82) are about its Algorithm 2, which selects x''s action with the target network and values it with the online one (the reverse of van Hasselt et al.); both it and the standard Double DQN are rows here, beside the same published row.".into(),
            "Swept constants: the heuristic's alpha0, p and k orientation chosen by the sweep below, on validation episodes only.".into(),
        ],
    }
}
