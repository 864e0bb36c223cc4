//! The raw data beside the report, as CSV.

use lunarlab_env::seeds::EVAL_SEED_BASE;
use std::fmt::Write as _;

use lunarlab_eval::Evaluation;
use lunarlab_report::{Block, Cell, Report};

use crate::groups::TABLE_1;
use crate::model::Reproduction;

/// Every training episode of every seed, as CSV.
pub(super) fn training_csv(r: &Reproduction) -> String {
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

pub(super) fn evaluation_rows(
    out: &mut String,
    agent: &str,
    seed: &str,
    epsilon: f64,
    e: &Evaluation,
) {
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
            EVAL_SEED_BASE + i as u64,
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
pub(super) fn evaluation_csv(r: &Reproduction) -> String {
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
    if let Some(continuous) = &r.gym_continuous {
        evaluation_rows(&mut out, "gym-heuristic-continuous", "", 0.0, continuous);
    }
    out
}

/// Every measured cell of every table, as CSV.
pub(super) fn summary_csv(report: &Report) -> String {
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

/// Every greedy validation check of every seed, as CSV. `played` is the
/// validation episodes the check played: all of them, or fewer when racing
/// stopped it early (its score and success are then over those only).
pub(super) fn validation_csv(r: &Reproduction) -> String {
    let mut out = String::from("experiment,seed,episode,env_steps,score,success,played\n");
    for o in &r.outcomes {
        let all = o.config().validation.episodes;
        for (result, checks) in o.results.iter().zip(&o.validation) {
            for c in checks {
                writeln!(
                    out,
                    "{},{},{},{},{},{},{}",
                    o.experiment.id,
                    result.seed,
                    c.episode,
                    c.env_steps,
                    c.score,
                    c.success,
                    c.played.map_or(all, |p| p as usize)
                )
                .expect("writing to a String cannot fail");
            }
        }
    }
    out
}
