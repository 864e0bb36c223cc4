//! The heuristic sweep in lunarlab's part of the report: each group's
//! winner by mean validation score (validation episodes only), the sweep's
//! table, and where the swept rows' constants came from when the sweep was
//! not trained.

use lunarlab_report::Table;
use lunarlab_train::best_check;

use super::{area, has, step_budget, steps_to_200};
use crate::model::{agg, Reproduction};
use crate::plan::{experiment_by_id, Experiment, Stage, EXPERIMENTS};
use crate::sweep::{Chosen, SweepChoice};
use crate::tables::{columns, mean_cell, text};

/// The vanishing-bias configurations of the sweep that can win it (the
/// paper-literal one and plain DQN are its references).
fn sweep_vanishing() -> Vec<&'static Experiment> {
    EXPERIMENTS
        .iter()
        .filter(|e| e.id.starts_with("sweep-literal") || e.id.starts_with("sweep-inequality"))
        .collect()
}

/// The HuRL configurations of the sweep.
fn sweep_hurl() -> Vec<&'static Experiment> {
    EXPERIMENTS
        .iter()
        .filter(|e| e.id.starts_with("sweep-hurl"))
        .collect()
}

/// A sweep configuration's mean validation score during training, per seed.
fn sweep_areas(r: &Reproduction, id: &str) -> Vec<f64> {
    area(r.outcome(id))
}

/// The winner of a group of sweep configurations: the highest mean area
/// under the validation curve (validation episodes only, never the test
/// ones).
fn winner(r: &Reproduction, group: &[&'static Experiment]) -> Option<&'static Experiment> {
    group
        .iter()
        .filter(|e| has(r, e.id))
        .map(|e| {
            let a = sweep_areas(r, e.id);
            (*e, a.iter().sum::<f64>() / a.len() as f64)
        })
        .fold(
            None,
            |best: Option<(&Experiment, f64)>, (e, v)| match best {
                Some((_, b)) if b >= v => best,
                _ => Some((e, v)),
            },
        )
        .map(|(e, _)| e)
}

/// The sweep's choice in this reproduction, if it trained the sweep: each
/// group's winner with its mean validation score, and where it ran.
pub(crate) fn sweep_choice(r: &Reproduction) -> Option<SweepChoice> {
    let chosen: Vec<Chosen> = [
        ("vanishing-bias", sweep_vanishing()),
        ("HuRL", sweep_hurl()),
    ]
    .into_iter()
    .filter_map(|(group, members)| {
        let w = winner(r, &members)?;
        let a = sweep_areas(r, w.id);
        Some(Chosen {
            group: group.to_string(),
            experiment: w.id.to_string(),
            mean_validation_score: a.iter().sum::<f64>() / a.len() as f64,
        })
    })
    .collect();
    let first = r.outcome(&chosen.first()?.experiment);
    Some(SweepChoice {
        preset: r.preset.clone(),
        seeds: first.results.iter().map(|s| s.seed).collect(),
        env_steps: step_budget(first),
        built_by: r.built_by.clone(),
        chosen,
    })
}

/// Where the swept rows' constants came from when this reproduction did not
/// train the sweep: the recorded choice, with its provenance.
pub(super) fn provenance(r: &Reproduction) -> Option<String> {
    let rows: Vec<&str> = EXPERIMENTS
        .iter()
        .filter(|e| {
            e.stage == Stage::LunarlabDeep
                && crate::sweep::GROUPS.iter().any(|(_, p)| *p == e.preset)
                && has(r, e.id)
        })
        .map(|e| e.id)
        .collect();
    if rows.is_empty()
        || EXPERIMENTS
            .iter()
            .any(|e| e.stage == Stage::Sweep && has(r, e.id))
    {
        return None;
    }
    provenance_of(&r.sweep_record()?, &rows, &r.preset)
}

/// The provenance paragraph of `choice` for the swept `rows` of a
/// reproduction of `preset`.
fn provenance_of(choice: &SweepChoice, rows: &[&str], preset: &str) -> Option<String> {
    let seeds = match (choice.seeds.first(), choice.seeds.last()) {
        (Some(a), Some(b)) => format!("seeds {a} to {b}"),
        _ => "no seeds".into(),
    };
    let chosen: Vec<String> = choice
        .chosen
        .iter()
        .map(|c| {
            let e = experiment_by_id(&c.experiment);
            format!(
                "{}: \"{}\" ({}), mean validation score {:.1}",
                c.group,
                e.label,
                crate::sweep::constants(&c.experiment).unwrap_or_default(),
                c.mean_validation_score
            )
        })
        .collect();
    Some(format!(
        "The swept rows ({}) use the constants the heuristic sweep chose, which this reproduction did not train: \
         lunarlab reproduce --preset {} (configs/reproduce/{}.toml), {seeds}, {} env steps a run, judged on validation \
         episodes only, recorded in {} by {}. {}. Checked before training: each row's [heuristic] equals its \
         group's winner's. To train the sweep too: lunarlab reproduce --preset {} --sweep.",
        rows.join(", "),
        choice.preset,
        choice.preset,
        choice.env_steps,
        crate::sweep::RECORDED_PATH,
        choice.built_by,
        chosen.join("; "),
        preset,
    ))
}

/// Whether a row trains with the constants of a sweep configuration.
fn uses_constants_of(r: &Reproduction, row: &str, sweep: &Experiment) -> bool {
    let (row, sweep) = (r.outcome(row), r.outcome(sweep.id));
    row.config().agent.heuristic() == sweep.config().agent.heuristic()
}

/// The sweep's table, if this reproduction trained the sweep: every
/// configuration's validation scores, the winners marked, and notes that
/// check the swept rows against them.
pub(super) fn sweep_table(r: &Reproduction) -> Option<Table> {
    let winners = [winner(r, &sweep_vanishing()), winner(r, &sweep_hurl())];
    let ids: Vec<&Experiment> = EXPERIMENTS
        .iter()
        .filter(|e| e.stage == Stage::Sweep && has(r, e.id))
        .collect();
    let first = ids.first()?;
    let o = r.outcome(first.id);
    let rows = ids
        .iter()
        .map(|e| {
            let o = r.outcome(e.id);
            let best: Vec<f64> = o
                .validation
                .iter()
                .filter_map(|c| best_check(c).map(|b| b.score))
                .collect();
            let chosen = winners.iter().any(|w| w.is_some_and(|w| w.id == e.id));
            vec![
                text(format!(
                    "{}{}",
                    e.label,
                    if chosen { " (chosen)" } else { "" }
                )),
                mean_cell(&agg(&area(o)), None, 1),
                mean_cell(&agg(&best), None, 1),
                mean_cell(&agg(&steps_to_200(o)), None, 0),
            ]
        })
        .collect();
    Some(Table {
        caption: "Heuristic sweep, judged on validation episodes only".into(),
        basis: format!(
            "DQN under lunarlab's protocol with a budget of {} env steps, {} training seed(s) ({} to {}), apart from the rows' seeds. \
             Mean validation score: the area under the greedy validation curve divided by the budget. Steps to 200: \
             env steps until a validation check scores 200 (the budget if none did). Means across seeds with 95% \
             bootstrap intervals; no test episode enters the choice.",
            step_budget(o),
            o.seeds(),
            o.results.first().map_or(0, |s| s.seed),
            o.results.last().map_or(0, |s| s.seed),
        ),
        columns: columns(
            "Configuration",
            &["Mean validation score", "Best validation score", "Env steps to validation 200"],
        ),
        rows,
        notes: sweep_notes(r, winners),
    })
}

/// The sweep table's notes: whether the swept rows use the winners'
/// constants, whether this run chose as the recorded choice did, and what
/// the swept constants mean.
fn sweep_notes(r: &Reproduction, [vanishing, hurl]: [Option<&Experiment>; 2]) -> Vec<String> {
    let mut notes = Vec::new();
    for (what, row, w) in [
        ("vanishing-bias", "lunarlab-dqn-heuristic-tuned", vanishing),
        ("HuRL", "lunarlab-dqn-hurl", hurl),
    ] {
        if let (Some(w), true) = (w, has(r, row)) {
            let same = uses_constants_of(r, row, w);
            notes.push(format!(
                "The {what} rows use the constants of \"{}\", the sweep's best by mean validation score: {}.",
                w.label,
                if same {
                    "checked, the row's [heuristic] equals the winner's"
                } else {
                    "NOT the case in this run: the preset's constants differ from the winner's (update configs/dqn/ from this table)"
                }
            ));
        }
    }
    if let (Some(ran), Some(recorded)) = (sweep_choice(r), r.sweep_record()) {
        let winners = |c: &SweepChoice| {
            c.chosen
                .iter()
                .map(|w| w.experiment.clone())
                .collect::<Vec<_>>()
        };
        notes.push(if winners(&ran) == winners(&recorded) {
            format!(
                "The same choice as the one recorded in {} (which the full preset's swept rows use); this run's is in {} beside this page.",
                crate::sweep::RECORDED_PATH,
                crate::sweep::CHOSEN_FILE
            )
        } else {
            format!(
                "NOT the choice recorded in {} ({}), which the full preset's swept rows use: this run's is in {} beside this page.",
                crate::sweep::RECORDED_PATH,
                winners(&recorded).join(", "),
                crate::sweep::CHOSEN_FILE
            )
        });
    }
    notes.push(
        "Normalised alpha0: the penalty per step at spawn (alpha_t = alpha0 / h(spawn) * p^(t/10)); the paper's \
         alpha0 = 100 with k2 = 0.1 is about 20 reward units a step there. The swept variants leave terminal \
         transitions unbiased. k1 << k2 is the paper's inequality (k1 = 0.1, k2 = 1); literal is its printed \
         k1 = 1, k2 = 0.1."
            .into(),
    );
    notes
}

#[cfg(test)]
mod tests {
    use super::{provenance_of, SweepChoice};

    #[test]
    fn the_swept_rows_state_where_their_constants_came_from() {
        let choice = SweepChoice::recorded().unwrap();
        let text = provenance_of(&choice, &["lunarlab-dqn-heuristic-tuned"], "full").unwrap();
        for part in [
            "lunarlab-dqn-heuristic-tuned",
            "lunarlab reproduce --preset sweep (configs/reproduce/sweep.toml)",
            "seeds 100 to 102, 300000 env steps",
            "recorded in configs/reproduce/chosen/sweep.toml by lunarlab 0.1.0, commit e346886a4d7b",
            "vanishing-bias: \"literal k, alpha0 0.3, p 0.97\"",
            "alpha0 = 0.3",
            "decay = 0.97",
            "mean validation score 8.0",
            "HuRL: \"HuRL, lambda0 0.98\"",
            "mean validation score -30.8",
            "lunarlab reproduce --preset full --sweep",
        ] {
            assert!(text.contains(part), "{part:?} not in {text}");
        }
    }
}
