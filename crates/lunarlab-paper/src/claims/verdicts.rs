//! How a claim's verdict is reached from aggregates across seeds: held when
//! the 95% intervals separate in the claimed direction, weak when only the
//! means point that way, not held otherwise.

use lunarlab_eval::Aggregate;
use lunarlab_report::Verdict;

/// `a` above `b`: held when the intervals do not overlap, weak when only
/// the means are ordered.
pub(super) fn above(a: &Aggregate, b: &Aggregate) -> Verdict {
    if a.n >= 2 && b.n >= 2 && a.mean_ci.0 > b.mean_ci.1 {
        Verdict::Held
    } else if a.mean > b.mean {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

/// `a` above `b` by at least `least`: held when the intervals separate and
/// the means differ by `least` or more, weak when `a`'s mean is higher.
pub(super) fn gain(a: &Aggregate, b: &Aggregate, least: f64) -> Verdict {
    match above(a, b) {
        Verdict::Held if a.mean - b.mean >= least => Verdict::Held,
        Verdict::NotHeld => Verdict::NotHeld,
        _ => Verdict::Weak,
    }
}

/// `best` above every one of `others`: the weakest of the comparisons.
pub(super) fn above_all(best: &Aggregate, others: &[Aggregate]) -> Verdict {
    others
        .iter()
        .map(|o| above(best, o))
        .fold(Verdict::Held, weakest)
}

/// Every one of `others` above `worst`: the weakest of the comparisons.
pub(super) fn below_all(worst: &Aggregate, others: &[Aggregate]) -> Verdict {
    others
        .iter()
        .map(|o| above(o, worst))
        .fold(Verdict::Held, weakest)
}

/// `a` at `bound` or more: held when its whole interval is, weak when only
/// its mean is.
pub(super) fn at_least(a: &Aggregate, bound: f64) -> Verdict {
    if a.n >= 2 && a.mean_ci.0 >= bound {
        Verdict::Held
    } else if a.mean >= bound {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

/// `a` under `bound`: held when its whole interval is, weak when only its
/// mean is.
pub(super) fn under(a: &Aggregate, bound: f64) -> Verdict {
    if a.n >= 2 && a.mean_ci.1 < bound {
        Verdict::Held
    } else if a.mean < bound {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    }
}

/// The verdict of two conditions that must both hold.
pub(super) fn weakest(a: Verdict, b: Verdict) -> Verdict {
    match (a, b) {
        (Verdict::NotHeld, _) | (_, Verdict::NotHeld) => Verdict::NotHeld,
        (Verdict::Weak, _) | (_, Verdict::Weak) => Verdict::Weak,
        _ => Verdict::Held,
    }
}

/// The mean with its interval, as the evidence quotes it (no interval from
/// a single value).
pub(super) fn show(a: &Aggregate, decimals: usize) -> String {
    if a.n >= 2 {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            a.mean,
            a.mean_ci.0,
            a.mean_ci.1,
            d = decimals
        )
    } else {
        format!("{:.d$}", a.mean, d = decimals)
    }
}

/// An aggregate of the negated values, so "fewer episodes" reads as "above".
pub(crate) fn negate(a: &Aggregate) -> Aggregate {
    Aggregate {
        n: a.n,
        mean: -a.mean,
        iqm: -a.iqm,
        mean_ci: (-a.mean_ci.1, -a.mean_ci.0),
        iqm_ci: (-a.iqm_ci.1, -a.iqm_ci.0),
    }
}

/// A made-up aggregate of 5 seeds (mean and interval only), for the verdict
/// tests.
#[cfg(test)]
pub(crate) fn aggregate_of(mean: f64, lo: f64, hi: f64) -> Aggregate {
    Aggregate {
        n: 5,
        mean,
        iqm: mean,
        mean_ci: (lo, hi),
        iqm_ci: (lo, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::{
        above, above_all, aggregate_of, at_least, below_all, gain, negate, under, weakest, Verdict,
    };
    use Verdict::{Held, NotHeld, Weak};

    /// Made-up aggregates: `high` and `low` apart, `close` overlapping both
    /// with its mean between them.
    fn made_up() -> [lunarlab_eval::Aggregate; 3] {
        [
            aggregate_of(250.0, 240.0, 260.0),
            aggregate_of(200.0, 190.0, 210.0),
            aggregate_of(245.0, 200.0, 255.0),
        ]
    }

    #[test]
    fn above_holds_on_separated_intervals_is_weak_on_means_and_fails_otherwise() {
        let [high, low, close] = made_up();
        assert_eq!(above(&high, &low), Held);
        assert_eq!(above(&high, &close), Weak);
        assert_eq!(above(&low, &high), NotHeld);
        assert_eq!(above(&negate(&low), &negate(&high)), Held);
    }

    #[test]
    fn gain_holds_only_when_separated_by_at_least_the_gain() {
        let [high, low, close] = made_up();
        assert_eq!(gain(&high, &low, 50.0), Held);
        assert_eq!(gain(&high, &low, 60.0), Weak);
        assert_eq!(gain(&high, &close, 1.0), Weak);
        assert_eq!(gain(&low, &high, 0.0), NotHeld);
    }

    #[test]
    fn above_all_and_below_all_are_their_weakest_comparison() {
        let [high, low, close] = made_up();
        assert_eq!(above_all(&high, &[low]), Held);
        assert_eq!(above_all(&high, &[low, close]), Weak);
        assert_eq!(above_all(&close, &[low, high]), NotHeld);
        assert_eq!(below_all(&low, &[high]), Held);
        assert_eq!(below_all(&close, &[high]), Weak);
        assert_eq!(below_all(&close, &[high, low]), NotHeld);
    }

    #[test]
    fn bounds_hold_on_the_whole_interval_and_are_weak_on_the_mean() {
        let [high, _, close] = made_up();
        assert_eq!(at_least(&high, 240.0), Held);
        assert_eq!(at_least(&close, 240.0), Weak);
        assert_eq!(at_least(&close, 250.0), NotHeld);
        assert_eq!(under(&high, 261.0), Held);
        assert_eq!(under(&close, 250.0), Weak);
        assert_eq!(under(&high, 250.0), NotHeld);
    }

    #[test]
    fn one_seed_is_never_held() {
        let one = lunarlab_eval::Aggregate {
            n: 1,
            ..aggregate_of(250.0, 250.0, 250.0)
        };
        let [_, low, _] = made_up();
        assert_eq!(above(&one, &low), Weak);
        assert_eq!(at_least(&one, 200.0), Weak);
        assert_eq!(under(&one, 300.0), Weak);
    }

    #[test]
    fn weakest_is_not_held_then_weak_then_held() {
        assert_eq!(weakest(Held, Held), Held);
        assert_eq!(weakest(Held, Weak), Weak);
        assert_eq!(weakest(Weak, Held), Weak);
        assert_eq!(weakest(Weak, NotHeld), NotHeld);
        assert_eq!(weakest(NotHeld, Held), NotHeld);
    }
}
