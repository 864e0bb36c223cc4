//! Each of the paper's claims that its tables and figures can check, with a
//! verdict computed from our numbers.
//!
//! The claims are a table, [`CLAIMS`]: each entry holds the claim, where the
//! paper makes it, the rule that says what held, weak and not held mean for
//! it, and a small check that applies the rule to a [`Reproduction`]. A claim
//! is added, dropped or re-judged by editing its entry and its check, without
//! reading the others.

use lunarlab_eval::Aggregate;
use lunarlab_plot::QSurface;
use lunarlab_report::{Claim, Verdict};

use crate::groups::{FIGURE_2, TABLE_1};
use crate::model::{across, agg, Metric, Reproduction};
use crate::tables::final_mean;

mod others;
mod qualitative;
mod verdicts;

#[cfg(test)]
pub(crate) use verdicts::aggregate_of;
pub(crate) use verdicts::negate;
use verdicts::{above, above_all, at_least, below_all, gain, show, under, weakest};

/// A checked claim as the report shows it.
pub(super) fn claim(claim: &str, source: &str, verdict: Verdict, evidence: String) -> Claim {
    Claim {
        claim: claim.into(),
        source: source.into(),
        verdict,
        evidence,
    }
}

/// Where the Q-surface is highest (over actions and the grid points with
/// `y >= min_y`).
pub(super) fn q_peak(surface: &QSurface, min_y: f64) -> (f64, f64, f64) {
    let mut best = (0.0, 0.0, f64::NEG_INFINITY);
    for grid in &surface.q {
        for (iy, row) in grid.iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                if v > best.2 && surface.ys[iy] >= min_y {
                    best = (surface.xs[ix], surface.ys[iy], v);
                }
            }
        }
    }
    best
}

/// Where the report states a claim's rule.
enum RuleShown {
    /// Once, above all the claims: the shared rule for comparisons
    /// (separated intervals, or only the means, in the claimed direction).
    AboveClaims,
    /// After the claim's evidence: a rule the shared one does not cover.
    AfterEvidence,
}

/// One claim of the paper that its tables and figures can check.
struct PaperClaim {
    /// The claim, in the paper's words or close to them.
    text: &'static str,
    /// Where the paper makes it.
    source: &'static str,
    /// What our numbers must show for each verdict.
    rule: &'static str,
    /// Where the report states `rule`.
    rule_shown: RuleShown,
    /// The verdict from our numbers, and the numbers behind it as a
    /// sentence; [`claims`] adds the rule after it when it is shown there.
    check: fn(&Reproduction) -> (Verdict, String),
}

/// Every claim of the paper that its tables and figures can check, in the
/// order the report lists them.
const CLAIMS: [PaperClaim; 27] = [
    PaperClaim {
        text: "Heuristic DQN has the best performance of all the algorithms (258.23 average score).",
        source: "Quantitative Analysis; Table 1",
        rule: "Held when DQN+Heuristic's score interval lies above every other Table 1 row's; \
             weak when its mean is only above every other mean.",
        rule_shown: RuleShown::AboveClaims,
        check: heuristic_dqn_is_best,
    },
    PaperClaim {
        text: "The heuristic improves DQN by near 60 average score and 30% more success.",
        source: "Quantitative Analysis",
        rule: "Held needs separated intervals and at least half the paper's gain in both.",
        rule_shown: RuleShown::AfterEvidence,
        check: heuristic_improves_dqn,
    },
    PaperClaim {
        text: "All three heuristic-guided algorithms achieve satisfactory results (read here as an average score of at least 200).",
        source: "Quantitative Analysis",
        rule: "Held needs every lower interval bound at 200 or more; weak, every mean.",
        rule_shown: RuleShown::AfterEvidence,
        check: heuristic_agents_are_satisfactory,
    },
    PaperClaim {
        text: "Even the worst NN-based method outperforms all the classical methods.",
        source: "Quantitative Analysis",
        rule: "Held when every deep agent's score interval lies above every tile-coded agent's; \
             weak when every deep mean is only above every tile-coded mean.",
        rule_shown: RuleShown::AboveClaims,
        check: worst_deep_beats_classical,
    },
    PaperClaim {
        text: "Among the NN-based methods, Double DQN has the lowest average score (104.82).",
        source: "Quantitative Analysis",
        rule: "Held when every other deep agent's score interval lies above Double DQN's; \
             weak when every other deep mean is only above Double DQN's.",
        rule_shown: RuleShown::AboveClaims,
        check: double_dqn_is_lowest_deep,
    },
    PaperClaim {
        text: "The heuristic about doubles Double DQN's average score (228.52 against 104.82).",
        source: "Quantitative Analysis",
        rule: "Held needs separated intervals and at least half the paper's gain.",
        rule_shown: RuleShown::AfterEvidence,
        check: heuristic_doubles_double_dqn,
    },
    PaperClaim {
        text: "Heuristic DQN uses less fuel than Clipped DQN (201.34 against 206.09).",
        source: "Quantitative Analysis",
        rule: "Held when Clipped DQN's fuel interval lies above DQN+Heuristic's; \
             weak when only its mean is higher.",
        rule_shown: RuleShown::AboveClaims,
        check: heuristic_dqn_saves_fuel,
    },
    PaperClaim {
        text: "Among the classical algorithms, Q-learning achieves the best result.",
        source: "Quantitative Analysis",
        rule: "Held when Q-learning's score interval lies above SARSA's and Monte Carlo's; \
             weak when its mean is only above theirs.",
        rule_shown: RuleShown::AboveClaims,
        check: q_learning_is_best_classical,
    },
    PaperClaim {
        text: "The Monte Carlo algorithm performs the worst.",
        source: "Quantitative Analysis",
        rule: "Held when every other Table 1 row's score interval lies above Monte Carlo's; \
             weak when every other mean is only above Monte Carlo's.",
        rule_shown: RuleShown::AboveClaims,
        check: monte_carlo_is_worst,
    },
    PaperClaim {
        text: "Monte Carlo decides to do nothing (average fuel 0.72): zero-valued Q dominates and action 0 is noop.",
        source: "Quantitative Analysis",
        rule: "Held needs the upper interval bound below 10 steps; weak, the mean.",
        rule_shown: RuleShown::AfterEvidence,
        check: monte_carlo_does_nothing,
    },
    PaperClaim {
        text: "With 2 tilings, the second resolution (res2) achieves the highest average score.",
        source: "Quantitative Analysis; tile-coding table",
        rule: "Held when res2's score interval at 2 tilings lies above res1's and res3's; \
             weak when its mean is only above theirs.",
        rule_shown: RuleShown::AboveClaims,
        check: res2_is_best_with_two_tilings,
    },
    PaperClaim {
        text: "With res2, 4 tilings give the highest probability of success.",
        source: "Quantitative Analysis; tile-coding table",
        rule: "Held when the success interval of 4 tilings at res2 lies above those of 2 and 8 tilings; \
             weak when its mean is only above theirs.",
        rule_shown: RuleShown::AboveClaims,
        check: four_tilings_succeed_most,
    },
    PaperClaim {
        text: "The smaller the evaluation epsilon, the better the average score.",
        source: "Quantitative Analysis; epsilon table",
        rule: "Held when the score interval at epsilon 0 lies above the one at 0.01, and that above the one at 0.05; \
             weak when the means are only in that order.",
        rule_shown: RuleShown::AboveClaims,
        check: smaller_epsilon_scores_better,
    },
    PaperClaim {
        text: "Clipped DQN converges slightly faster than DQN and Double DQN.",
        source: "NN-based methods; Figure 1",
        rule: "Held when Clipped DQN's interval of episodes to 200 lies below DQN's and Double DQN's; \
             weak when its mean is only lower than theirs.",
        rule_shown: RuleShown::AboveClaims,
        check: clipped_dqn_converges_fastest,
    },
    PaperClaim {
        text: "The heuristic guides the agent early in training, so it learns faster (fewer episodes to solve).",
        source: "Abstract; NN-based methods",
        rule: "Held when, for each of DQN, Double DQN and Clipped DQN, the interval of episodes to 200 with \
             the heuristic lies below the one without; weak when each mean is only lower.",
        rule_shown: RuleShown::AboveClaims,
        check: heuristic_learns_faster,
    },
    PaperClaim {
        text: "At batch 1024, DQN diverges while heuristic DQN still converges and solves the problem.",
        source: "NN-based methods; Figure 2",
        rule: "Held needs every heuristic seed and no plain seed to get there; weak, more heuristic seeds than plain ones.",
        rule_shown: RuleShown::AfterEvidence,
        check: heuristic_survives_batch_1024,
    },
    PaperClaim {
        text: "We experimented with batch size of 64, 128 and 1024, and find that batch size 64 gives better results.",
        source: "Neural Network Setup",
        rule: "Held when DQN's score interval at batch 64 lies above those at 128 and 1024; \
             weak when its mean is only above theirs.",
        rule_shown: RuleShown::AboveClaims,
        check: others::batch_64_is_best,
    },
    PaperClaim {
        text: "The learning rate ranges from 10^-4 to 10^-3 (read here: DQN does about as well anywhere in that range).",
        source: "Neural Network Setup",
        rule: "Held when DQN's mean score at 10^-4 and at 10^-3 is each within 30 of the one at 5 x 10^-4 and \
             their intervals overlap it; weak when only the means are within 30.",
        rule_shown: RuleShown::AfterEvidence,
        check: others::learning_rate_range_works,
    },
    PaperClaim {
        text: "The performance of the first-visit MC is worse than the every-visit one's.",
        source: "Quantitative Analysis",
        rule: "Held when every-visit Monte Carlo's score interval lies above first-visit's; \
             weak when its mean is only higher.",
        rule_shown: RuleShown::AboveClaims,
        check: others::first_visit_is_worse,
    },
    PaperClaim {
        text: "The heuristic generalises to all the aforementioned methods (r_t replaced by r_t - alpha_t h): it helps \
               Q-learning, SARSA and Monte Carlo too.",
        source: "Heuristic-guided algorithms",
        rule: "Held when, for each of the three, the score interval with the heuristic lies above the one without; \
             weak when each mean is only higher.",
        rule_shown: RuleShown::AboveClaims,
        check: others::heuristic_helps_classical,
    },
    PaperClaim {
        text: "With 4 tilings at res2, the rocket keeps firing the main engine to hold itself in the air and gradually \
               touches down.",
        source: "Quantitative Analysis; tile-coding table",
        rule: "Held when T=4, res2's share of steps hovering on the main engine lies above every other tile-coding \
             row's, intervals separated; weak when only its mean is.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::four_tilings_hover,
    },
    PaperClaim {
        text: "Both epsilon 0.00 and epsilon 0.05 have a high probability of success.",
        source: "Quantitative Analysis; epsilon table",
        rule: "Held when the success intervals at epsilon 0.00 and at 0.05 both lie above the one at 0.01 (the \
             paper's 0.15 and 0.16 against 0.07 are what it calls high); weak when only the means are.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::epsilon_0_and_5_succeed,
    },
    PaperClaim {
        text: "Clipped DQN's training curve oscillates relatively little.",
        source: "NN-based methods; Figure 1",
        rule: "Held when Clipped DQN's per-seed spread of training returns about their moving mean lies below \
             DQN's and Double DQN's, intervals separated; weak when only its mean is lower.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::clipped_dqn_oscillates_less,
    },
    PaperClaim {
        text: "When y decreases to 0 the Q-value increases, and as x moves towards 0 it increases too.",
        source: "Visualization; Q-value figure",
        rule: "Held when at least 80% of the steps toward the pad raise Q along both axes; weak, at least 50%.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::q_rises_toward_pad,
    },
    PaperClaim {
        text: "Only Double DQN goes out of the goal state.",
        source: "Visualization; game visualization",
        rule: "Held when Double DQN's share of episodes that leave the pad after touching down on it lies above every \
             other deep agent's of Table 1, intervals separated; weak when only its mean is.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::only_double_dqn_leaves_the_pad,
    },
    PaperClaim {
        text: "DQN changes its orientation a lot, while heuristic DQN moves directly to the goal.",
        source: "Visualization; game visualization",
        rule: "Held when DQN's mean |angle| and mean |angular velocity| in flight both lie above heuristic DQN's, \
             intervals separated; weak when only the means do.",
        rule_shown: RuleShown::AfterEvidence,
        check: qualitative::dqn_rotates_more,
    },
    PaperClaim {
        text: "Heuristic DQN's Q-values over (x, y) are highest near the landing pad at [0, 0].",
        source: "Visualization; Q-value figure",
        rule: "Held needs the peak over the states a lander can reach (y >= 0: below it is under the ground, \
               where the network only extrapolates) within 0.25 of [0, 0]; weak, within 0.5.",
        rule_shown: RuleShown::AfterEvidence,
        check: q_peaks_at_pad,
    },
];

/// Every claim of the paper that its tables and figures can check.
pub(super) fn claims(r: &Reproduction) -> Vec<Claim> {
    CLAIMS
        .iter()
        .map(|c| {
            let (verdict, numbers) = (c.check)(r);
            let evidence = match c.rule_shown {
                RuleShown::AboveClaims => numbers,
                RuleShown::AfterEvidence => format!("{numbers} {}", c.rule),
            };
            claim(c.text, c.source, verdict, evidence)
        })
        .collect()
}

/// Experiment `id`'s held-out `metric`, aggregated across seeds.
fn metric(r: &Reproduction, id: &str, metric: Metric) -> Aggregate {
    r.outcome(id).metric(metric)
}

/// Experiment `id`'s held-out average score, aggregated across seeds.
fn score(r: &Reproduction, id: &str) -> Aggregate {
    metric(r, id, Metric::Score)
}

/// The scores of experiments `ids`, in order, leaving out `except`.
fn scores_except(r: &Reproduction, ids: &[&str], except: &str) -> Vec<Aggregate> {
    ids.iter()
        .filter(|id| **id != except)
        .map(|id| score(r, id))
        .collect()
}

/// Experiment `id`'s label in tables.
fn label(r: &Reproduction, id: &str) -> &'static str {
    r.outcome(id).experiment.label
}

/// Experiment `id`'s episodes to a 100-episode training mean of 200,
/// aggregated across seeds.
fn to_200(r: &Reproduction, id: &str) -> Aggregate {
    agg(&r.outcome(id).episodes_to_200())
}

/// The paper's six deep agents of Table 1 (the row of its own Double DQN
/// reading, `double-dqn-paper`, is one of them read another way, so it is
/// not counted twice).
fn deep_rows() -> &'static [&'static str] {
    &[
        "dqn",
        "dqn-heuristic",
        "double-dqn",
        "double-dqn-heuristic",
        "clipped-dqn",
        "clipped-dqn-heuristic",
    ]
}

/// Table 1's tile-coded agents: its first three rows.
fn tabular_rows() -> &'static [&'static str] {
    &TABLE_1[..3]
}

/// The deep agent with the lowest mean score, and its score.
fn worst_deep(r: &Reproduction) -> (&'static str, Aggregate) {
    deep_rows()
        .iter()
        .map(|id| (*id, score(r, id)))
        .min_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("six deep rows")
}

fn heuristic_dqn_is_best(r: &Reproduction) -> (Verdict, String) {
    let heuristic = score(r, "dqn-heuristic");
    let others = scores_except(r, &TABLE_1, "dqn-heuristic");
    let (best_id, best) = TABLE_1.iter().map(|id| (*id, score(r, id))).fold(
        ("", f64::NEG_INFINITY),
        |acc, (id, a)| {
            if a.mean > acc.1 {
                (id, a.mean)
            } else {
                acc
            }
        },
    );
    (
        above_all(&heuristic, &others),
        format!(
            "DQN+Heuristic scores {}; the best of Table 1 here is {} at {best:.2}.",
            show(&heuristic, 2),
            label(r, best_id)
        ),
    )
}

fn heuristic_improves_dqn(r: &Reproduction) -> (Verdict, String) {
    let (h, d) = (score(r, "dqn-heuristic"), score(r, "dqn"));
    let (hs, ds) = (
        metric(r, "dqn-heuristic", Metric::Success),
        metric(r, "dqn", Metric::Success),
    );
    (
        weakest(gain(&h, &d, 59.39 / 2.0), gain(&hs, &ds, 0.36 / 2.0)),
        format!(
            "Score {} against {} (difference {:+.2}; paper +59.39); success {} against {} (difference {:+.2}; paper +0.36).",
            show(&h, 2),
            show(&d, 2),
            h.mean - d.mean,
            show(&hs, 2),
            show(&ds, 2),
            hs.mean - ds.mean
        ),
    )
}

fn heuristic_agents_are_satisfactory(r: &Reproduction) -> (Verdict, String) {
    let rows = [
        "dqn-heuristic",
        "double-dqn-heuristic",
        "clipped-dqn-heuristic",
    ];
    let verdict = rows
        .iter()
        .map(|id| at_least(&score(r, id), 200.0))
        .fold(Verdict::Held, weakest);
    let scores: Vec<String> = rows
        .iter()
        .map(|id| format!("{} {}", label(r, id), show(&score(r, id), 2)))
        .collect();
    (verdict, format!("{}.", scores.join("; ")))
}

fn worst_deep_beats_classical(r: &Reproduction) -> (Verdict, String) {
    let tabular: Vec<(&str, Aggregate)> = tabular_rows()
        .iter()
        .map(|id| (*id, score(r, id)))
        .collect();
    let tabular_scores: Vec<Aggregate> = tabular.iter().map(|(_, a)| *a).collect();
    let every_pair = deep_rows()
        .iter()
        .map(|id| above_all(&score(r, id), &tabular_scores))
        .fold(Verdict::Held, weakest);
    let (worst_id, worst) = worst_deep(r);
    let (best_id, best) = tabular
        .iter()
        .max_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("three tabular rows");
    (
        every_pair,
        format!(
            "Worst deep agent: {} {}; best tile-coded agent: {} {}.",
            label(r, worst_id),
            show(&worst, 2),
            label(r, best_id),
            show(best, 2)
        ),
    )
}

fn double_dqn_is_lowest_deep(r: &Reproduction) -> (Verdict, String) {
    let double = score(r, "double-dqn");
    let others = scores_except(r, deep_rows(), "double-dqn");
    let (worst_id, worst) = worst_deep(r);
    (
        below_all(&double, &others),
        format!(
            "Double DQN {}; lowest deep agent here: {} {}. The paper's own Double DQN (its Algorithm 2, \
             not counted among the others): {}.",
            show(&double, 2),
            label(r, worst_id),
            show(&worst, 2),
            show(&score(r, "double-dqn-paper"), 2)
        ),
    )
}

fn heuristic_doubles_double_dqn(r: &Reproduction) -> (Verdict, String) {
    let (dh, dd) = (score(r, "double-dqn-heuristic"), score(r, "double-dqn"));
    (
        gain(&dh, &dd, (228.52 - 104.82) / 2.0),
        format!(
            "Double DQN+Heuristic {} against Double DQN {} (difference {:+.2}; paper +123.70).",
            show(&dh, 2),
            show(&dd, 2),
            dh.mean - dd.mean
        ),
    )
}

fn heuristic_dqn_saves_fuel(r: &Reproduction) -> (Verdict, String) {
    let clipped = metric(r, "clipped-dqn", Metric::Fuel);
    let heuristic = metric(r, "dqn-heuristic", Metric::Fuel);
    (
        above(&clipped, &heuristic),
        format!(
            "Fuel: DQN+Heuristic {}, Clipped DQN {}.",
            show(&heuristic, 1),
            show(&clipped, 1)
        ),
    )
}

fn q_learning_is_best_classical(r: &Reproduction) -> (Verdict, String) {
    let q = score(r, "table1-q-learning");
    let (sarsa, monte_carlo) = (score(r, "table1-sarsa"), score(r, "table1-monte-carlo"));
    (
        above_all(&q, &[sarsa, monte_carlo]),
        format!(
            "Q-learning {}, SARSA {}, Monte Carlo {}.",
            show(&q, 2),
            show(&sarsa, 2),
            show(&monte_carlo, 2)
        ),
    )
}

fn monte_carlo_is_worst(r: &Reproduction) -> (Verdict, String) {
    let mc = score(r, "table1-monte-carlo");
    let others = scores_except(r, &TABLE_1, "table1-monte-carlo");
    (
        below_all(&mc, &others),
        format!("Monte Carlo {}.", show(&mc, 2)),
    )
}

fn monte_carlo_does_nothing(r: &Reproduction) -> (Verdict, String) {
    let fuel = metric(r, "table1-monte-carlo", Metric::Fuel);
    (
        under(&fuel, 10.0),
        format!(
            "Monte Carlo fires an engine on {} steps per episode.",
            show(&fuel, 1)
        ),
    )
}

fn res2_is_best_with_two_tilings(r: &Reproduction) -> (Verdict, String) {
    let res1 = score(r, "tiles-t2-res1");
    let res2 = score(r, "tiles-t2-res2");
    let res3 = score(r, "tiles-t2-res3");
    (
        above_all(&res2, &[res1, res3]),
        format!(
            "res1 {}, res2 {}, res3 {}.",
            show(&res1, 2),
            show(&res2, 2),
            show(&res3, 2)
        ),
    )
}

fn four_tilings_succeed_most(r: &Reproduction) -> (Verdict, String) {
    let success = |id: &str| metric(r, id, Metric::Success);
    let (t2, t4, t8) = (
        success("tiles-t2-res2"),
        success("tiles-t4-res2"),
        success("tiles-t8-res2"),
    );
    (
        above_all(&t4, &[t2, t8]),
        format!(
            "Success with T=2 {}, T=4 {}, T=8 {}.",
            show(&t2, 2),
            show(&t4, 2),
            show(&t8, 2)
        ),
    )
}

fn smaller_epsilon_scores_better(r: &Reproduction) -> (Verdict, String) {
    let eps: Vec<Aggregate> = r
        .epsilon
        .iter()
        .map(|(_, evals)| across(evals.iter(), Metric::Score))
        .collect();
    (
        weakest(above(&eps[0], &eps[1]), above(&eps[1], &eps[2])),
        format!(
            "epsilon 0.00: {}; 0.01: {}; 0.05: {}.",
            show(&eps[0], 2),
            show(&eps[1], 2),
            show(&eps[2], 2)
        ),
    )
}

fn clipped_dqn_converges_fastest(r: &Reproduction) -> (Verdict, String) {
    let (clipped, dqn, double) = (
        to_200(r, "clipped-dqn"),
        to_200(r, "dqn"),
        to_200(r, "double-dqn"),
    );
    (
        above_all(&negate(&clipped), &[negate(&dqn), negate(&double)]),
        format!(
            "Episodes to a 100-episode mean of 200: Clipped DQN {}, DQN {}, Double DQN {}.",
            show(&clipped, 0),
            show(&dqn, 0),
            show(&double, 0)
        ),
    )
}

fn heuristic_learns_faster(r: &Reproduction) -> (Verdict, String) {
    let (verdicts, episodes): (Vec<Verdict>, Vec<String>) = [
        ("dqn", "DQN"),
        ("double-dqn", "Double DQN"),
        ("clipped-dqn", "Clipped DQN"),
    ]
    .iter()
    .map(|(id, name)| {
        let with = to_200(r, &format!("{id}-heuristic"));
        let without = to_200(r, id);
        (
            above(&negate(&with), &negate(&without)),
            format!(
                "{name} {} with, {} without",
                show(&with, 0),
                show(&without, 0)
            ),
        )
    })
    .unzip();
    (
        verdicts.into_iter().fold(Verdict::Held, weakest),
        format!("Episodes to 200: {}.", episodes.join("; ")),
    )
}

fn heuristic_survives_batch_1024(r: &Reproduction) -> (Verdict, String) {
    let (plain, guided) = (r.outcome(FIGURE_2[0]), r.outcome(FIGURE_2[1]));
    let verdict = if guided.solved() == guided.seeds() && plain.solved() == 0 {
        Verdict::Held
    } else if guided.solved() > plain.solved() {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    };
    (
        verdict,
        format!(
            "Seeds reaching a 100-episode mean of 200 within {} episodes: DQN {}/{}, heuristic DQN {}/{}; \
             last-100-episode training mean {} against {}.",
            plain.budget(),
            plain.solved(),
            plain.seeds(),
            guided.solved(),
            guided.seeds(),
            show(&final_mean(plain), 1),
            show(&final_mean(guided), 1)
        ),
    )
}

fn q_peaks_at_pad(r: &Reproduction) -> (Verdict, String) {
    let surface = r
        .q_surface
        .as_ref()
        .expect("checked with the paper's protocol");
    let (x, y, v) = q_peak(surface, 0.0);
    let (ax, ay, av) = q_peak(surface, f64::NEG_INFINITY);
    let distance = x.hypot(y);
    let verdict = if distance <= 0.25 {
        Verdict::Held
    } else if distance <= 0.5 {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    };
    (
        verdict,
        format!(
            "The highest Q over reachable states (training seed 0, all four actions, y >= 0) is {v:.2} at \
             x = {x:.1}, y = {y:.1}, {distance:.2} from [0, 0]; over the whole grid it is {av:.2} at x = {ax:.1}, \
             y = {ay:.1}."
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::CLAIMS;

    #[test]
    fn every_claim_says_when_it_held() {
        for c in &CLAIMS {
            assert!(
                c.rule.starts_with("Held ") && c.rule.ends_with('.'),
                "{}: {}",
                c.text,
                c.rule
            );
        }
    }
}
