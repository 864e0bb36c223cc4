//! The checks of the claims about the paper's experiments that no table of
//! it shows: batch size, learning rate, first-visit Monte Carlo and the
//! heuristic on the classical methods.

use lunarlab_eval::Aggregate;
use lunarlab_report::Verdict;

use super::verdicts::{above, above_all, show, weakest};
use super::{label, score};
use crate::model::Reproduction;

/// How far, in mean score, a learning rate may be from the rows' own
/// (5 x 10^-4) and still count as "about as well".
pub(super) const SAME_SCORE: f64 = 30.0;

pub(super) fn batch_64_is_best(r: &Reproduction) -> (Verdict, String) {
    let (b64, b128, b1024) = (
        score(r, "dqn"),
        score(r, "dqn-batch-128"),
        score(r, "fig2-dqn-b1024"),
    );
    (
        above_all(&b64, &[b128, b1024]),
        format!(
            "DQN's score at batch 64 {}, at 128 {}, at 1024 {} (Figure 2's run: its own cap of {} episodes).",
            show(&b64, 2),
            show(&b128, 2),
            show(&b1024, 2),
            r.outcome("fig2-dqn-b1024").budget()
        ),
    )
}

/// `other` close to `reference`: held when the means are within
/// [`SAME_SCORE`] and the intervals overlap, weak when only the means are
/// that close.
pub(super) fn about_the_same(other: &Aggregate, reference: &Aggregate) -> Verdict {
    let close = (other.mean - reference.mean).abs() <= SAME_SCORE;
    let overlap = other.mean_ci.0 <= reference.mean_ci.1 && reference.mean_ci.0 <= other.mean_ci.1;
    match (close, overlap && other.n >= 2 && reference.n >= 2) {
        (true, true) => Verdict::Held,
        (true, false) => Verdict::Weak,
        (false, _) => Verdict::NotHeld,
    }
}

pub(super) fn learning_rate_range_works(r: &Reproduction) -> (Verdict, String) {
    let (low, mid, high) = (
        score(r, "dqn-lr-1e-4"),
        score(r, "dqn"),
        score(r, "dqn-lr-1e-3"),
    );
    (
        weakest(about_the_same(&low, &mid), about_the_same(&high, &mid)),
        format!(
            "DQN's score at learning rate 10^-4 {}, 5 x 10^-4 (the rows') {}, 10^-3 {}.",
            show(&low, 2),
            show(&mid, 2),
            show(&high, 2)
        ),
    )
}

pub(super) fn first_visit_is_worse(r: &Reproduction) -> (Verdict, String) {
    let (every, first) = (score(r, "table1-monte-carlo"), score(r, "mc-first-visit"));
    (
        above(&every, &first),
        format!(
            "Every-visit Monte Carlo {}, first-visit {}.",
            show(&every, 2),
            show(&first, 2)
        ),
    )
}

pub(super) fn heuristic_helps_classical(r: &Reproduction) -> (Verdict, String) {
    let pairs = [
        ("table1-q-learning", "q-learning-heuristic"),
        ("table1-sarsa", "sarsa-heuristic"),
        ("table1-monte-carlo", "monte-carlo-heuristic"),
    ];
    let (verdicts, numbers): (Vec<Verdict>, Vec<String>) = pairs
        .iter()
        .map(|(plain, guided)| {
            let (p, g) = (score(r, plain), score(r, guided));
            (
                above(&g, &p),
                format!(
                    "{} {} against {}",
                    label(r, plain),
                    show(&g, 2),
                    show(&p, 2)
                ),
            )
        })
        .unzip();
    (
        verdicts.into_iter().fold(Verdict::Held, weakest),
        format!(
            "Score with the heuristic against without: {}.",
            numbers.join("; ")
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::{about_the_same, SAME_SCORE};
    use crate::claims::aggregate_of;
    use lunarlab_report::Verdict;

    #[test]
    fn about_the_same_needs_close_means_and_overlapping_intervals() {
        let reference = aggregate_of(200.0, 180.0, 220.0);
        let close = aggregate_of(200.0 - SAME_SCORE / 2.0, 170.0, 200.0);
        let close_but_apart = aggregate_of(200.0 + SAME_SCORE, 225.0, 235.0);
        let far = aggregate_of(200.0 - 2.0 * SAME_SCORE, 100.0, 210.0);
        assert_eq!(about_the_same(&close, &reference), Verdict::Held);
        assert_eq!(about_the_same(&close_but_apart, &reference), Verdict::Weak);
        assert_eq!(about_the_same(&far, &reference), Verdict::NotHeld);
    }
}
