//! The report's tables: each of the paper's, with its published numbers
//! beside ours, and the ones that go beyond it.

use lunarlab_eval::{Aggregate, Evaluation, Flight, PaperMetrics, PAD_HALF_WIDTH, STILL_SPEED};
use lunarlab_report::{Cell, Measured, Table};

use crate::groups::{behaviour_of, ids_of, FIGURE_2, OTHER_EXPERIMENTS, POTENTIAL, TABLE_1, TILES};
use crate::model::{across, agg, Metric, Outcome, Reproduction, RESAMPLES};
use crate::published::paper_row;

/// The mean and its interval as a cell (no interval from a single value).
pub(super) fn mean_cell(a: &Aggregate, paper: Option<f64>, decimals: usize) -> Cell {
    Cell::Measured(Measured {
        value: a.mean,
        interval: (a.n >= 2).then_some(a.mean_ci),
        paper,
        decimals,
    })
}

pub(super) fn iqm_cell(a: &Aggregate, decimals: usize) -> Cell {
    Cell::Measured(Measured {
        value: a.iqm,
        interval: (a.n >= 2).then_some(a.iqm_ci),
        paper: None,
        decimals,
    })
}

pub(super) fn text(s: impl Into<String>) -> Cell {
    Cell::Text(s.into())
}

pub(super) fn number(value: f64, decimals: usize) -> Cell {
    Cell::Number { value, decimals }
}

pub(super) fn columns(first: &str, rest: &[&str]) -> Vec<String> {
    std::iter::once(first)
        .chain(rest.iter().copied())
        .map(String::from)
        .collect()
}

pub(super) fn metric_columns(first: &str) -> Vec<String> {
    let headings: Vec<&str> = Metric::ALL.iter().map(|m| m.heading()).collect();
    columns(first, &headings)
}

/// A row of the four metrics for an outcome, beside the paper's row `key`.
pub(super) fn metric_row(
    label: &str,
    aggregate: impl Fn(Metric) -> Aggregate,
    key: &str,
) -> Vec<Cell> {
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

/// One row of the four metrics per experiment, beside the paper's rows.
pub(super) fn outcome_rows(r: &Reproduction, ids: &[&str]) -> Vec<Vec<Cell>> {
    ids.iter()
        .map(|id| {
            let o = r.outcome(id);
            metric_row(o.experiment.label, |m| o.metric(m), published_key(id))
        })
        .collect()
}

/// The published row an experiment is compared with: its own, except that
/// the paper's own Double DQN reading sits beside the paper's Double DQN
/// row, which its numbers are about.
pub(super) fn published_key(id: &str) -> &str {
    match id {
        "double-dqn-paper" => "double-dqn",
        other => other,
    }
}

pub(super) fn seed_list(n: usize) -> String {
    match n {
        1 => "1 training seed (0)".to_string(),
        n => format!("{n} training seeds (0 to {})", n - 1),
    }
}

/// What stands behind a table of held-out metrics.
pub(super) fn basis(r: &Reproduction, seeds: usize, training: &str) -> String {
    let e = r.plan.eval_episodes;
    format!(
        "{}, {training}; {e} held-out episodes per seed (reset seeds 2^40 to 2^40+{}), greedy. \
         Each cell: the mean across seeds of the per-seed metric, with its 95% stratified-bootstrap \
         interval across seeds ({RESAMPLES} resamples) in brackets; \"paper\" is the published value.{}",
        seed_list(seeds),
        e - 1,
        few_seeds(seeds)
    )
}

/// A warning for intervals from so few seeds that they only span them.
pub(super) fn few_seeds(seeds: usize) -> &'static str {
    match seeds {
        1 => " With one seed there is no interval.",
        2 | 3 => {
            " With so few seeds the interval is little more than the range of the seeds' values."
        }
        _ => "",
    }
}

pub(super) fn tabular_training(o: &Outcome) -> String {
    format!("{} training episodes each", o.budget())
}

/// The training of a table of tile-coded and deep rows.
fn mixed_training(tabular: &Outcome, deep: &[&Outcome]) -> String {
    format!(
        "tile-coded agents {}, {}",
        tabular_training(tabular),
        deep_training(deep)
    )
}

pub(super) fn deep_training(outcomes: &[&Outcome]) -> String {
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

pub(super) fn table_1(r: &Reproduction) -> Table {
    let tabular = r.outcome(TABLE_1[0]);
    let deep: Vec<&Outcome> = TABLE_1[3..].iter().map(|id| r.outcome(id)).collect();
    Table {
        caption: "Table 1: evaluation results for different reinforcement learning algorithms".into(),
        basis: basis(
            r,
            tabular.seeds(),
            &mixed_training(tabular, &deep),
        ),
        columns: metric_columns("Algorithm"),
        rows: outcome_rows(r, &TABLE_1),
        notes: vec![
            "The paper does not say how many seeds or episodes stand behind its numbers; it evaluated \"100 experiments for each agent\".".into(),
        ],
    }
}

pub(super) fn gym_metric(gym: &Evaluation, metric: Metric) -> Aggregate {
    let values: Vec<f64> = gym
        .episodes
        .iter()
        .map(|e| metric.of(&PaperMetrics::from_episodes(std::slice::from_ref(e))))
        .collect();
    agg(&values)
}

pub(super) fn table_1_beyond(r: &Reproduction) -> Table {
    let deep: Vec<&Outcome> = POTENTIAL.iter().map(|id| r.outcome(id)).collect();
    let mut rows = outcome_rows(r, &POTENTIAL);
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

pub(super) fn iqm_table(r: &Reproduction) -> Table {
    let ids = ids_of(&[&TABLE_1, &POTENTIAL, &FIGURE_2]);
    Table {
        caption: "Across seeds, rliable style: mean and interquartile mean (IQM)".into(),
        basis: format!(
            "Per-seed held-out averages ({} episodes each) aggregated across training seeds; \
             95% stratified-bootstrap intervals ({RESAMPLES} resamples). The IQM averages the middle \
             half of the seeds, so one diverged or lucky seed moves it less than the mean; with fewer \
             than 4 seeds it is the mean.{}",
            r.plan.eval_episodes,
            few_seeds(r.plan.seeds as usize)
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

pub(super) fn sample_efficiency(r: &Reproduction) -> Table {
    let ids = ids_of(&[&TABLE_1[3..], &POTENTIAL, &FIGURE_2]);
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

pub(super) fn tile_table(r: &Reproduction) -> Table {
    let first = r.outcome(TILES[0]);
    Table {
        caption: "Evaluation results for different tile coding (Q-learning)".into(),
        basis: basis(r, first.seeds(), &tabular_training(first)),
        columns: metric_columns("Coding scheme"),
        rows: outcome_rows(r, &TILES),
        notes: vec![
            "res1 = (0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0, 0), res2 = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0, 0), res3 = (1.5, 1.5, 1.5, 1.5, 1.0, 1.0, 0, 0).".into(),
        ],
    }
}

pub(super) fn epsilon_table(r: &Reproduction) -> Table {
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

pub(super) fn final_mean(o: &Outcome) -> Aggregate {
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

pub(super) fn figure_2_table(r: &Reproduction) -> Table {
    let outcomes: Vec<&Outcome> = FIGURE_2.iter().map(|id| r.outcome(id)).collect();
    Table {
        caption: "Figure 2's runs: DQN against heuristic DQN at batch 1024".into(),
        basis: format!(
            "\"Reached 200\" and \"Last 100 training episodes\" (mean training return of each seed's last \
             100 episodes, averaged across seeds) come from training; the other two columns from held-out \
             evaluation. {}",
            basis(r, outcomes[0].seeds(), &deep_training(&outcomes))
        ),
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

pub(super) fn other_experiments_table(r: &Reproduction) -> Table {
    let tabular = r.outcome("mc-first-visit");
    let deep: Vec<&Outcome> = OTHER_EXPERIMENTS[..3]
        .iter()
        .map(|id| r.outcome(id))
        .collect();
    Table {
        caption: "The paper's other experiments: batch 128, the ends of its learning-rate range, first-visit Monte \
                  Carlo and the heuristic on the classical methods"
            .into(),
        basis: basis(
            r,
            tabular.seeds(),
            &mixed_training(tabular, &deep),
        ),
        columns: metric_columns("Agent"),
        rows: outcome_rows(r, &OTHER_EXPERIMENTS),
        notes: vec![
            "The paper names these experiments in its text but tables none of them. Each row changes one thing of a \
             Table 1 row, which it is compared with: DQN (batch 64, learning rate 5 x 10^-4), Monte Carlo (every \
             visit), Q Learning, SARSA; the heuristic is the paper's, with the constants of DQN+Heuristic."
                .into(),
            "Batch 1024 is Figure 2's DQN run, below.".into(),
        ],
    }
}

/// A measure of one flight, as a number.
type FlightMeasure = fn(&Flight) -> f64;

pub(super) fn behaviour_table(r: &Reproduction) -> Table {
    let measures: [(&str, FlightMeasure); 5] = [
        (
            "Hovering on the main engine (share of steps)",
            Flight::hovering_share,
        ),
        ("Mean |angle| in flight (rad)", Flight::mean_abs_angle),
        (
            "Mean |angular velocity| in flight",
            Flight::mean_abs_angular_velocity,
        ),
        ("Touched down on the pad", |f| {
            f64::from(u8::from(f.touched_down_on_pad))
        }),
        ("Left the pad after touching down", |f| {
            f64::from(u8::from(f.left_pad()))
        }),
    ];
    let headings: Vec<&str> = measures.iter().map(|(h, _)| *h).collect();
    Table {
        caption: "How they fly: the measures behind the paper's qualitative claims".into(),
        basis: format!(
            "Each agent flies the held-out episodes of its evaluation greedily; each cell is the mean across seeds of \
             the per-seed mean over episodes, with its 95% stratified-bootstrap interval across seeds. In flight: \
             neither leg on the ground. Hovering: in flight, |vx| and |vy| under {STILL_SPEED} (observation units), \
             main engine firing. On the pad: both legs down with |x| <= {PAD_HALF_WIDTH}; left it: the episode ends \
             with |x| beyond that.{}",
            few_seeds(r.plan.seeds as usize)
        ),
        columns: columns("Agent", &headings),
        rows: behaviour_of()
            .iter()
            .map(|id| {
                let b = r.behaviour(id);
                std::iter::once(text(r.outcome(id).experiment.label))
                    .chain(measures.iter().map(|(_, of)| mean_cell(&b.measure(of), None, 3)))
                    .collect()
            })
            .collect(),
        notes: Vec::new(),
    }
}
