//! A study beyond the paper of learning to land in few env steps, with and
//! without a teacher: its rows checked every few thousand env steps, a
//! figure with the published agents marked, a table of steps to 200 and
//! the final agent beside the teacher on the same held-out episodes, and
//! the verdicts "fewer env steps", "beats its teacher" and "no lasting
//! bias". Two sections are studies: "Learning to land in few steps"
//! (`efficient.rs`) and "Continuous control" (`continuous.rs`).

use std::path::Path;

use lunarlab_episode::EpisodeSummary;
use lunarlab_eval::{Aggregate, Evaluation};
use lunarlab_plot::{learning_curves_marked, Reference, Smoothing};
use lunarlab_report::{Block, Claim, Section, Table, Verdict};
use lunarlab_runs::ValidationRow;

use super::guidance::no_lasting_bias;
use super::{
    censored, crashed, first, has, metric_over, step_budget, steps_to_200, trained_steps, verdict,
};
use crate::blocks::{figure, paragraph, section};
use crate::claims;
use crate::model::{agg, labelled_series, Metric, Outcome, Reproduction};
use crate::tables::{columns, mean_cell, number, text};
use crate::PaperError;

/// What makes one study's section.
pub(super) struct Study {
    /// The section's anchor and title.
    pub id: &'static str,
    pub title: &'static str,
    /// The paragraph that says what its rows are.
    pub intro: &'static str,
    /// Its rows, in the table's order; `curves` the ones the figure draws.
    pub rows: &'static [&'static str],
    pub curves: &'static [&'static str],
    /// The figure's file, title and caption, and how far it shows.
    pub png: &'static str,
    pub figure_title: &'static str,
    pub caption: &'static str,
    pub shown_steps: u64,
    /// The published agents marked on the figure: (env steps, label with
    /// its source).
    pub published: &'static [(f64, &'static str)],
    /// The table's caption, and the sentence of its basis that says where
    /// the presets' constants were chosen.
    pub table_caption: &'static str,
    pub chosen: &'static str,
    /// The teacher: its row's label, and its evaluation on the same
    /// held-out episodes.
    pub teacher_label: &'static str,
    pub teacher: fn(&Reproduction) -> Option<&Evaluation>,
    /// "`row` reaches 200 in fewer env steps than `base`" claims.
    pub fewer: &'static [(&'static str, &'static str)],
    /// The guided row, and the same agent without its teacher: "beats its
    /// teacher" and "no lasting bias".
    pub guided: &'static str,
    pub unguided: &'static str,
    /// The claims' category.
    pub category: &'static str,
}

/// Seeds a verdict needs to be held.
const VERDICT_SEEDS: usize = 10;

/// The figure's grid.
const GRID: u64 = 2_500;

/// The figure floors every score at this: a raced check's partial mean
/// can be far below any policy's full score (down to about -2,000), which
/// would leave the range that matters, 0 to 300, a thin strip.
const FIGURE_FLOOR: f64 = -300.0;

/// "No fall": once a row's across-seed mean first reaches 200, it must
/// stay at or above this.
const FALL_FLOOR: f64 = 170.0;

impl Study {
    /// The rows that were trained.
    fn trained(&self, r: &Reproduction) -> Vec<&'static str> {
        self.rows.iter().copied().filter(|id| has(r, id)).collect()
    }
}

/// Updates per env step of each seed, pretraining included: the last
/// episode's update count over its env steps.
fn updates_per_step(o: &Outcome) -> Vec<f64> {
    o.logs
        .iter()
        .filter_map(|log| log.last())
        .map(|last| last.updates.unwrap_or(0) as f64 / last.env_steps.max(1) as f64)
        .collect()
}

/// The fraction of `episodes` that crashed, flew out of bounds or hovered
/// to the time limit.
fn crashed_or_hovering(episodes: &[EpisodeSummary]) -> f64 {
    let bad = episodes
        .iter()
        .filter(|e| e.truncated || crashed(e))
        .count();
    bad as f64 / episodes.len().max(1) as f64
}

/// Each seed's [`crashed_or_hovering`] on its held-out episodes.
fn crashes_and_hovers(o: &Outcome) -> Vec<f64> {
    o.results
        .iter()
        .map(|r| crashed_or_hovering(&r.evaluation.episodes))
        .collect()
}

/// The across-seed mean of each seed's latest full check (one that played
/// every validation episode; a raced check's partial mean is biased low)
/// on a grid of [`GRID`] env steps up to `steps`.
fn latest_full_mean(validation: &[Vec<ValidationRow>], steps: u64) -> Vec<f64> {
    (1..=steps / GRID)
        .map(|i| {
            let at = i * GRID;
            let scores: Vec<f64> = validation
                .iter()
                .filter_map(|checks| {
                    checks
                        .iter()
                        .rev()
                        .find(|c| c.played.is_none() && c.env_steps <= at)
                })
                .map(|c| c.score)
                .collect();
            scores.iter().sum::<f64>() / scores.len().max(1) as f64
        })
        .collect()
}

/// The lowest point of a curve on the [`GRID`] after it first reaches
/// 200, with its env steps; `None` if it never does.
fn lowest_after_200(curve: &[f64]) -> Option<(f64, u64)> {
    let start = curve.iter().position(|&m| m >= 200.0)?;
    curve[start..]
        .iter()
        .enumerate()
        .map(|(i, &m)| (m, (start + i + 1) as u64 * GRID))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

fn table(s: &Study, r: &Reproduction) -> Option<Table> {
    let ids = s.trained(r);
    let o = r.outcome(ids.first()?);
    let mut rows: Vec<_> = ids
        .iter()
        .map(|id| {
            let o = r.outcome(id);
            vec![
                text(o.experiment.label),
                number(o.seeds() as f64, 0),
                mean_cell(&agg(&updates_per_step(o)), None, 2),
                mean_cell(&agg(&steps_to_200(o)), None, 0),
                text(format!("{} of {}", censored(o), o.seeds())),
                mean_cell(&metric_over(o, Metric::Score, o.seeds()), None, 1),
                mean_cell(&metric_over(o, Metric::Success, o.seeds()), None, 2),
                mean_cell(&agg(&crashes_and_hovers(o)), None, 3),
            ]
        })
        .collect();
    if let Some(teacher) = (s.teacher)(r) {
        rows.push(vec![
            text(s.teacher_label),
            text("-"),
            text("-"),
            text("-"),
            text("-"),
            number(teacher.metrics.average_score.mean, 1),
            number(teacher.metrics.probability_of_success.mean, 2),
            number(crashed_or_hovering(&teacher.episodes), 3),
        ]);
    }
    Some(Table {
        caption: s.table_caption.into(),
        basis: format!(
            "lunarlab protocol with a greedy check on {} validation episodes every {} env steps for every row, {} \
             per run, the controller's steps included. Updates per env step: the replay ratio, pretraining \
             included. Env steps to 200: until the first check scoring 200, counted at the steps trained for a \
             seed that never got there. Test score, success and crashes or hovers: the best-validated weights on \
             {} held-out episodes per seed; the controller flies the same episodes. Means across seeds with 95% \
             bootstrap intervals. {} Wall seconds to 200 depend on the machine and are kept off this page: \
             bench/wall_to_200.py measures them, one seed on one thread.",
            o.config().validation.episodes,
            o.config().validation.every_steps,
            budgets(r, &ids),
            r.plan.eval_episodes,
            s.chosen,
        ),
        columns: columns(
            "Agent",
            &[
                "Seeds",
                "Updates per env step",
                "Env steps to validation 200",
                "Seeds that never reached 200",
                "Test score",
                "Success",
                "Crashed or hovering",
            ],
        ),
        rows,
        notes: Vec::new(),
    })
}

/// "N env steps" when every row trains the same budget, else each row's.
fn budgets(r: &Reproduction, ids: &[&str]) -> String {
    let each: Vec<(&str, u64)> = ids
        .iter()
        .map(|id| r.outcome(id))
        .map(|o| (o.experiment.label, step_budget(o)))
        .collect();
    if each.iter().all(|&(_, b)| b == each[0].1) {
        return format!("{} env steps", each[0].1);
    }
    let listed: Vec<String> = each.iter().map(|(l, b)| format!("{l} {b}")).collect();
    format!("env steps ({})", listed.join(", "))
}

fn show(a: &Aggregate, d: usize) -> String {
    format!("{:.d$} [{:.d$}, {:.d$}]", a.mean, a.mean_ci.0, a.mean_ci.1)
}

/// Held needs [`VERDICT_SEEDS`] seeds: fewer give weak at most.
fn decided(v: Verdict, n: usize) -> Verdict {
    match v {
        Verdict::Held if n < VERDICT_SEEDS => Verdict::Weak,
        v => v,
    }
}

fn few(n: usize) -> String {
    if n < VERDICT_SEEDS {
        format!(" Only {n} seeds: held needs {VERDICT_SEEDS}.")
    } else {
        String::new()
    }
}

/// "`row` reaches 200 in fewer env steps than `base`", on their common seeds.
fn fewer_steps(s: &Study, r: &Reproduction, row: &str, base: &str) -> Option<Claim> {
    if !(has(r, row) && has(r, base)) {
        return None;
    }
    let (o, b) = (r.outcome(row), r.outcome(base));
    let n = o.seeds().min(b.seeds());
    let steps = agg(first(&steps_to_200(o), n));
    let steps_base = agg(first(&steps_to_200(b), n));
    Some(claims::claim(
        &format!(
            "{} reaches a validation score of 200 in fewer env steps than {}.",
            o.experiment.label, b.experiment.label
        ),
        s.category,
        decided(
            verdict(&claims::negate(&steps), &claims::negate(&steps_base)),
            n,
        ),
        format!(
            "On {n} training seeds, both checked every {} env steps: {} env steps against {}. Held needs the 95% \
             intervals to separate; weak, the means only.{}",
            o.config().validation.every_steps,
            show(&steps, 0),
            show(&steps_base, 0),
            few(n)
        ),
    ))
}

/// Held when the whole interval is above the teacher's score, weak when
/// the mean only is.
fn above_teacher(score: &Aggregate, teacher: f64) -> Verdict {
    if score.mean_ci.0 > teacher {
        Verdict::Held
    } else if score.mean > teacher {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

/// "It beats its teacher": the test score above the controller's on the
/// same held-out episodes.
fn beats_teacher(s: &Study, r: &Reproduction) -> Option<Claim> {
    let teacher = (s.teacher)(r)?;
    if !has(r, s.guided) {
        return None;
    }
    let o = r.outcome(s.guided);
    let n = o.seeds();
    let score = metric_over(o, Metric::Score, n);
    let teacher = teacher.metrics.average_score.mean;
    let v = above_teacher(&score, teacher);
    Some(claims::claim(
        &format!(
            "{} beats its teacher: its test score is above the controller's on the same episodes.",
            o.experiment.label
        ),
        "ours (learning, not copying)",
        decided(v, n),
        format!(
            "On {n} training seeds: {} against the controller's {teacher:.1}. Held needs the whole interval above \
             it; weak, the mean only.{}",
            show(&score, 1),
            few(n)
        ),
    ))
}

/// "It leaves no lasting bias": its final test score not below the same
/// agent's without the teacher, and no fall below [`FALL_FLOOR`] once its
/// mean validation score first reached 200.
fn no_bias(s: &Study, r: &Reproduction) -> Option<Claim> {
    if !(has(r, s.guided) && has(r, s.unguided)) {
        return None;
    }
    let (o, b) = (r.outcome(s.guided), r.outcome(s.unguided));
    let n = o.seeds().min(b.seeds());
    let score = metric_over(o, Metric::Score, n);
    let score_base = metric_over(b, Metric::Score, n);
    let shortest = (0..o.seeds()).map(|seed| trained_steps(o, seed)).min();
    let lowest = lowest_after_200(&latest_full_mean(&o.validation, shortest.unwrap_or(0)));
    let fell = lowest.is_some_and(|(m, _)| m < FALL_FLOOR);
    let v = match no_lasting_bias(&score, &score_base) {
        Verdict::Held if fell => Verdict::Weak,
        v => v,
    };
    let fall = match lowest {
        Some((m, at)) => format!(
            "after its across-seed mean of each seed's latest full check first reached 200, its lowest was {m:.1} \
             (at {at} env steps; held needs at least {FALL_FLOOR:.0})"
        ),
        None => "its across-seed mean of each seed's latest full check never reached 200".into(),
    };
    Some(claims::claim(
        &format!(
            "{} leaves no lasting bias: its final test score is not below {}'s, and it does not fall once it lands.",
            o.experiment.label, b.experiment.label
        ),
        "ours (guidance that vanishes: no lasting bias)",
        decided(v, n),
        format!(
            "On {n} training seeds: {} against {}; {fall}. Held needs the mean at or above the baseline's lower \
             bound and no fall; not held, the whole interval below it; weak, otherwise.{}",
            show(&score, 1),
            show(&score_base, 1),
            few(n)
        ),
    ))
}

/// The study's section, if its rows were trained.
pub(super) fn section_of(s: &Study, r: &Reproduction) -> Option<Section> {
    let table = table(s, r)?;
    let mut blocks = vec![
        paragraph(s.intro),
        figure(s.png, s.caption.into()),
        Block::Table(table),
    ];
    let verdicts: Vec<Claim> = s
        .fewer
        .iter()
        .map(|(row, base)| fewer_steps(s, r, row, base))
        .chain([beats_teacher(s, r), no_bias(s, r)])
        .flatten()
        .collect();
    if !verdicts.is_empty() {
        blocks.push(Block::Claims(verdicts));
    }
    Some(section(s.id, s.title, blocks))
}

/// Draws the study's figure: each curve row's validation curve over the
/// first `shown_steps` env steps, the published agents marked.
pub(super) fn draw(s: &Study, r: &Reproduction, out: &Path) -> Result<(), PaperError> {
    let ids: Vec<&str> = s.curves.iter().copied().filter(|id| has(r, id)).collect();
    if ids.is_empty() {
        return Ok(());
    }
    let series = labelled_series(r, &ids, |o| {
        o.validation
            .iter()
            .enumerate()
            .map(|(seed, c)| {
                let steps = trained_steps(o, seed).clamp(GRID, s.shown_steps);
                let grid = super::on_grid(c, steps, GRID);
                grid.into_iter().map(|v| v.max(FIGURE_FLOOR)).collect()
            })
            .collect()
    });
    let references: Vec<Reference> = s
        .published
        .iter()
        .map(|&(at, label)| Reference {
            at,
            label: label.into(),
        })
        .collect();
    learning_curves_marked(
        out.join(s.png),
        s.figure_title,
        &series,
        Smoothing::EnvSteps(GRID),
        &references,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use lunarlab_report::Verdict;
    use lunarlab_runs::ValidationRow;

    use super::{above_teacher, decided, latest_full_mean, lowest_after_200};
    use crate::claims::aggregate_of as score;

    #[test]
    fn beating_the_teacher_needs_the_whole_interval_above_it_and_ten_seeds() {
        assert_eq!(
            above_teacher(&score(252.8, 245.0, 260.0), 244.1),
            Verdict::Held
        );
        assert_eq!(
            above_teacher(&score(252.8, 242.0, 264.8), 244.1),
            Verdict::Weak
        );
        assert_eq!(
            above_teacher(&score(240.0, 230.0, 250.0), 244.1),
            Verdict::NotHeld
        );
        assert_eq!(decided(Verdict::Held, 9), Verdict::Weak);
        assert_eq!(decided(Verdict::Held, 10), Verdict::Held);
        assert_eq!(decided(Verdict::NotHeld, 2), Verdict::NotHeld);
    }

    fn check(env_steps: u64, score: f64, played: Option<u32>) -> ValidationRow {
        ValidationRow {
            episode: 0,
            env_steps,
            score,
            success: 0.0,
            played,
            steps: None,
        }
    }

    #[test]
    fn the_fall_is_measured_on_full_checks_only_after_first_reaching_200() {
        // Seed 0 reaches 240 at 5,000 env steps; its raced check at 7,500
        // (partial mean 0) is skipped, its full check at 10,000 scores 120.
        // Seed 1 scores 180 from 2,500 on.
        let seeds = vec![
            vec![
                check(2500, 100.0, None),
                check(5000, 240.0, None),
                check(7500, 0.0, Some(5)),
                check(10000, 120.0, None),
            ],
            vec![check(2500, 180.0, None)],
        ];
        let curve = latest_full_mean(&seeds, 10_000);
        assert_eq!(curve, vec![140.0, 210.0, 210.0, 150.0]);
        assert_eq!(lowest_after_200(&curve), Some((150.0, 10_000)));
        // Never at 200: no fall to speak of.
        assert_eq!(lowest_after_200(&[100.0, 199.9]), None);
    }
}
