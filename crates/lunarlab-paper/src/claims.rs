//! Each of the paper's claims that its tables and figures can check, with a
//! verdict computed from our numbers.

use super::tables::final_mean;
use super::*;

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

pub(super) fn weakest(a: Verdict, b: Verdict) -> Verdict {
    match (a, b) {
        (Verdict::NotHeld, _) | (_, Verdict::NotHeld) => Verdict::NotHeld,
        (Verdict::Weak, _) | (_, Verdict::Weak) => Verdict::Weak,
        _ => Verdict::Held,
    }
}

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

pub(super) fn claim(claim: &str, source: &str, verdict: Verdict, evidence: String) -> Claim {
    Claim {
        claim: claim.into(),
        source: source.into(),
        verdict,
        evidence,
    }
}

/// Where the Q-surface is highest (over actions and the grid).
pub(super) fn q_peak(surface: &QSurface) -> (f64, f64, f64) {
    let mut best = (0.0, 0.0, f64::NEG_INFINITY);
    for grid in &surface.q {
        for (iy, row) in grid.iter().enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                if v > best.2 {
                    best = (surface.xs[ix], surface.ys[iy], v);
                }
            }
        }
    }
    best
}

/// Every claim of the paper that its tables and figures can check.
pub(super) fn claims(r: &Reproduction) -> Vec<Claim> {
    let m = |id: &str, metric| r.outcome(id).metric(metric);
    let score = |id: &str| m(id, Metric::Score);
    let label = |id: &str| r.outcome(id).experiment.label;
    let mut out = Vec::new();

    let others: Vec<Aggregate> = TABLE_1
        .iter()
        .filter(|id| **id != "dqn-heuristic")
        .map(|id| score(id))
        .collect();
    let (best_id, best) =
        TABLE_1
            .iter()
            .map(|id| (*id, score(id)))
            .fold(("", f64::NEG_INFINITY), |acc, (id, a)| {
                if a.mean > acc.1 {
                    (id, a.mean)
                } else {
                    acc
                }
            });
    out.push(claim(
        "Heuristic DQN has the best performance of all the algorithms (258.23 average score).",
        "Quantitative Analysis; Table 1",
        above_all(&score("dqn-heuristic"), &others),
        format!(
            "DQN+Heuristic scores {}; the best of Table 1 here is {} at {best:.2}.",
            show(&score("dqn-heuristic"), 2),
            label(best_id)
        ),
    ));

    let (h, d) = (score("dqn-heuristic"), score("dqn"));
    let (hs, ds) = (
        m("dqn-heuristic", Metric::Success),
        m("dqn", Metric::Success),
    );
    out.push(claim(
        "The heuristic improves DQN by near 60 average score and 30% more success.",
        "Quantitative Analysis",
        weakest(
            gain(&h, &d, 59.39 / 2.0),
            gain(&hs, &ds, 0.36 / 2.0),
        ),
        format!(
            "Score {} against {} (difference {:+.2}; paper +59.39); success {} against {} (difference {:+.2}; paper +0.36). \
             Held needs separated intervals and at least half the paper's gain in both.",
            show(&h, 2),
            show(&d, 2),
            h.mean - d.mean,
            show(&hs, 2),
            show(&ds, 2),
            hs.mean - ds.mean
        ),
    ));

    let heuristic_rows = [
        "dqn-heuristic",
        "double-dqn-heuristic",
        "clipped-dqn-heuristic",
    ];
    let satisfactory = heuristic_rows
        .iter()
        .map(|id| {
            let a = score(id);
            if a.n >= 2 && a.mean_ci.0 >= 200.0 {
                Verdict::Held
            } else if a.mean >= 200.0 {
                Verdict::Weak
            } else {
                Verdict::NotHeld
            }
        })
        .fold(Verdict::Held, weakest);
    out.push(claim(
        "All three heuristic-guided algorithms achieve satisfactory results (read here as an average score of at least 200).",
        "Quantitative Analysis",
        satisfactory,
        format!(
            "{}. Held needs every lower interval bound at 200 or more; weak, every mean.",
            heuristic_rows
                .iter()
                .map(|id| format!("{} {}", label(id), show(&score(id), 2)))
                .collect::<Vec<_>>()
                .join("; ")
        ),
    ));

    let deep: Vec<(&str, Aggregate)> = TABLE_1[3..].iter().map(|id| (*id, score(id))).collect();
    let tabular: Vec<(&str, Aggregate)> = TABLE_1[..3].iter().map(|id| (*id, score(id))).collect();
    let worst_deep = deep
        .iter()
        .min_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("six deep rows");
    let best_tabular = tabular
        .iter()
        .max_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .expect("three tabular rows");
    let every_pair = deep
        .iter()
        .flat_map(|(_, d)| tabular.iter().map(move |(_, t)| above(d, t)))
        .fold(Verdict::Held, weakest);
    out.push(claim(
        "Even the worst NN-based method outperforms all the classical methods.",
        "Quantitative Analysis",
        every_pair,
        format!(
            "Worst deep agent: {} {}; best tile-coded agent: {} {}.",
            label(worst_deep.0),
            show(&worst_deep.1, 2),
            label(best_tabular.0),
            show(&best_tabular.1, 2)
        ),
    ));

    let others: Vec<Aggregate> = deep
        .iter()
        .filter(|(id, _)| *id != "double-dqn")
        .map(|(_, a)| *a)
        .collect();
    let lowest = others
        .iter()
        .map(|o| above(o, &score("double-dqn")))
        .fold(Verdict::Held, weakest);
    out.push(claim(
        "Among the NN-based methods, Double DQN has the lowest average score (104.82).",
        "Quantitative Analysis",
        lowest,
        format!(
            "Double DQN {}; lowest deep agent here: {} {}.",
            show(&score("double-dqn"), 2),
            label(worst_deep.0),
            show(&worst_deep.1, 2)
        ),
    ));

    let (dh, dd) = (score("double-dqn-heuristic"), score("double-dqn"));
    out.push(claim(
        "The heuristic about doubles Double DQN's average score (228.52 against 104.82).",
        "Quantitative Analysis",
        gain(&dh, &dd, (228.52 - 104.82) / 2.0),
        format!(
            "Double DQN+Heuristic {} against Double DQN {} (difference {:+.2}; paper +123.70). \
             Held needs separated intervals and at least half the paper's gain.",
            show(&dh, 2),
            show(&dd, 2),
            dh.mean - dd.mean
        ),
    ));

    let (cf, hf) = (
        m("clipped-dqn", Metric::Fuel),
        m("dqn-heuristic", Metric::Fuel),
    );
    out.push(claim(
        "Heuristic DQN uses less fuel than Clipped DQN (201.34 against 206.09).",
        "Quantitative Analysis",
        above(&cf, &hf),
        format!(
            "Fuel: DQN+Heuristic {}, Clipped DQN {}.",
            show(&hf, 1),
            show(&cf, 1)
        ),
    ));

    let q = score("table1-q-learning");
    let rest: Vec<Aggregate> = TABLE_1[1..3].iter().map(|id| score(id)).collect();
    out.push(claim(
        "Among the classical algorithms, Q-learning achieves the best result.",
        "Quantitative Analysis",
        above_all(&q, &rest),
        format!(
            "Q-learning {}, SARSA {}, Monte Carlo {}.",
            show(&q, 2),
            show(&rest[0], 2),
            show(&rest[1], 2)
        ),
    ));

    let mc = score("table1-monte-carlo");
    let not_mc: Vec<Aggregate> = TABLE_1
        .iter()
        .filter(|id| **id != "table1-monte-carlo")
        .map(|id| score(id))
        .collect();
    out.push(claim(
        "The Monte Carlo algorithm performs the worst.",
        "Quantitative Analysis",
        not_mc
            .iter()
            .map(|o| above(o, &mc))
            .fold(Verdict::Held, weakest),
        format!("Monte Carlo {}.", show(&mc, 2)),
    ));

    let mc_fuel = m("table1-monte-carlo", Metric::Fuel);
    out.push(claim(
        "Monte Carlo decides to do nothing (average fuel 0.72): zero-valued Q dominates and action 0 is noop.",
        "Quantitative Analysis",
        if mc_fuel.n >= 2 && mc_fuel.mean_ci.1 < 10.0 {
            Verdict::Held
        } else if mc_fuel.mean < 10.0 {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "Monte Carlo fires an engine on {} steps per episode. Held needs the upper interval bound below 10 steps; weak, the mean.",
            show(&mc_fuel, 1)
        ),
    ));

    let t2: Vec<Aggregate> = ["tiles-t2-res1", "tiles-t2-res3"]
        .iter()
        .map(|id| score(id))
        .collect();
    out.push(claim(
        "With 2 tilings, the second resolution (res2) achieves the highest average score.",
        "Quantitative Analysis; tile-coding table",
        above_all(&score("tiles-t2-res2"), &t2),
        format!(
            "res1 {}, res2 {}, res3 {}.",
            show(&t2[0], 2),
            show(&score("tiles-t2-res2"), 2),
            show(&t2[1], 2)
        ),
    ));

    let success = |id: &str| m(id, Metric::Success);
    let res2: Vec<Aggregate> = ["tiles-t2-res2", "tiles-t8-res2"]
        .iter()
        .map(|id| success(id))
        .collect();
    out.push(claim(
        "With res2, 4 tilings give the highest probability of success.",
        "Quantitative Analysis; tile-coding table",
        above_all(&success("tiles-t4-res2"), &res2),
        format!(
            "Success with T=2 {}, T=4 {}, T=8 {}.",
            show(&res2[0], 2),
            show(&success("tiles-t4-res2"), 2),
            show(&res2[1], 2)
        ),
    ));

    let eps: Vec<Aggregate> = r
        .epsilon
        .iter()
        .map(|(_, evals)| across(evals.iter(), Metric::Score))
        .collect();
    out.push(claim(
        "The smaller the evaluation epsilon, the better the average score.",
        "Quantitative Analysis; epsilon table",
        weakest(above(&eps[0], &eps[1]), above(&eps[1], &eps[2])),
        format!(
            "epsilon 0.00: {}; 0.01: {}; 0.05: {}.",
            show(&eps[0], 2),
            show(&eps[1], 2),
            show(&eps[2], 2)
        ),
    ));

    let to_200 = |id: &str| agg(&r.outcome(id).episodes_to_200());
    let clipped = to_200("clipped-dqn");
    out.push(claim(
        "Clipped DQN converges slightly faster than DQN and Double DQN.",
        "NN-based methods; Figure 1",
        above_all(
            &negate(&clipped),
            &[negate(&to_200("dqn")), negate(&to_200("double-dqn"))],
        ),
        format!(
            "Episodes to a 100-episode mean of 200: Clipped DQN {}, DQN {}, Double DQN {}.",
            show(&clipped, 0),
            show(&to_200("dqn"), 0),
            show(&to_200("double-dqn"), 0)
        ),
    ));

    let faster: Vec<(String, Verdict)> = [
        ("dqn", "DQN"),
        ("double-dqn", "Double DQN"),
        ("clipped-dqn", "Clipped DQN"),
    ]
    .iter()
    .map(|(rule, name)| {
        let (with, without) = (to_200(&format!("{rule}-heuristic")), to_200(rule));
        (
            format!(
                "{name} {} with, {} without",
                show(&with, 0),
                show(&without, 0)
            ),
            above(&negate(&with), &negate(&without)),
        )
    })
    .collect();
    out.push(claim(
        "The heuristic guides the agent early in training, so it learns faster (fewer episodes to solve).",
        "Abstract; NN-based methods",
        faster.iter().map(|f| f.1).fold(Verdict::Held, weakest),
        format!(
            "Episodes to 200: {}.",
            faster.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join("; ")
        ),
    ));

    let (plain, guided) = (r.outcome(FIGURE_2[0]), r.outcome(FIGURE_2[1]));
    out.push(claim(
        "At batch 1024, DQN diverges while heuristic DQN still converges and solves the problem.",
        "NN-based methods; Figure 2",
        if guided.solved() == guided.seeds() && plain.solved() == 0 {
            Verdict::Held
        } else if guided.solved() > plain.solved() {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "Seeds reaching a 100-episode mean of 200 within {} episodes: DQN {}/{}, heuristic DQN {}/{}; last-100-episode training mean {} against {}. \
             Held needs every heuristic seed and no plain seed to get there; weak, more heuristic seeds than plain ones.",
            plain.budget,
            plain.solved(),
            plain.seeds(),
            guided.solved(),
            guided.seeds(),
            show(&final_mean(plain), 1),
            show(&final_mean(guided), 1)
        ),
    ));

    let (x, y, v) = q_peak(&r.q_surface);
    let distance = x.hypot(y);
    out.push(claim(
        "Heuristic DQN's Q-values over (x, y) are highest near the landing pad at [0, 0].",
        "Visualization; Q-value figure",
        if distance <= 0.25 {
            Verdict::Held
        } else if distance <= 0.5 {
            Verdict::Weak
        } else {
            Verdict::NotHeld
        },
        format!(
            "The highest Q on the grid (training seed 0, all four actions) is {v:.2} at x = {x:.1}, y = {y:.1}, {distance:.2} from [0, 0]. \
             Held needs it within 0.25 of [0, 0]; weak, within 0.5."
        ),
    ));
    out
}

/// An aggregate of the negated values, so "fewer episodes" reads as "above".
pub(super) fn negate(a: &Aggregate) -> Aggregate {
    Aggregate {
        n: a.n,
        mean: -a.mean,
        iqm: -a.iqm,
        mean_ci: (-a.mean_ci.1, -a.mean_ci.0),
        iqm_ci: (-a.iqm_ci.1, -a.iqm_ci.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn aggregate_of(mean: f64, lo: f64, hi: f64) -> Aggregate {
        Aggregate {
            n: 5,
            mean,
            iqm: mean,
            mean_ci: (lo, hi),
            iqm_ci: (lo, hi),
        }
    }

    #[test]
    fn verdicts_need_separated_intervals_to_hold() {
        let high = aggregate_of(250.0, 240.0, 260.0);
        let low = aggregate_of(200.0, 190.0, 210.0);
        let close = aggregate_of(245.0, 200.0, 255.0);
        assert_eq!(above(&high, &low), Verdict::Held);
        assert_eq!(above(&high, &close), Verdict::Weak);
        assert_eq!(above(&low, &high), Verdict::NotHeld);
        assert_eq!(above_all(&high, &[low, close]), Verdict::Weak);
        assert_eq!(above(&negate(&low), &negate(&high)), Verdict::Held);
    }
}
