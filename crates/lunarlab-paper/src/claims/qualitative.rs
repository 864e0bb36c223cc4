//! The checks of the paper's qualitative claims (what it saw in its GIFs,
//! curves and Q surfaces), each made a measure with a rule: how the agents
//! fly on the held-out episodes ([`lunarlab_eval::Flight`]), how much their
//! training curves oscillate, and which way the Q surface slopes.

use lunarlab_eval::{Aggregate, Flight, STILL_SPEED};
use lunarlab_plot::QSurface;
use lunarlab_report::Verdict;

use super::verdicts::{above, above_all, below_all, show, weakest};
use super::{label, metric};
use crate::groups::TILES;
use crate::model::{across, agg, Metric, Reproduction};

/// Episodes on each side of a training return in the moving mean that the
/// oscillation is measured around.
pub(super) const OSCILLATION_HALF_WINDOW: usize = 10;

/// Share of steps toward the pad that must raise Q for "held" (and for
/// "weak", [`WEAK_SHARE`]).
pub(super) const HELD_SHARE: f64 = 0.8;
/// See [`HELD_SHARE`].
pub(super) const WEAK_SHARE: f64 = 0.5;

/// A flight measure of experiment `id`, across seeds.
fn flown(r: &Reproduction, id: &str, of: impl Fn(&Flight) -> f64) -> Aggregate {
    r.behaviour(id).measure(of)
}

pub(super) fn four_tilings_hover(r: &Reproduction) -> (Verdict, String) {
    let hovering = |id: &str| flown(r, id, Flight::hovering_share);
    let t4 = hovering("tiles-t4-res2");
    let others: Vec<Aggregate> = TILES
        .iter()
        .filter(|id| **id != "tiles-t4-res2")
        .map(|id| hovering(id))
        .collect();
    let shares: Vec<String> = TILES
        .iter()
        .map(|id| format!("{} {}", label(r, id), show(&hovering(id), 3)))
        .collect();
    (
        above_all(&t4, &others),
        format!(
            "Share of steps hovering on the main engine (airborne, |vx| and |vy| under {STILL_SPEED}, main engine \
             firing): {}; fuel {} steps per episode at T=4, res2.",
            shares.join(", "),
            show(&metric(r, "tiles-t4-res2", Metric::Fuel), 1)
        ),
    )
}

pub(super) fn epsilon_0_and_5_succeed(r: &Reproduction) -> (Verdict, String) {
    let success: Vec<Aggregate> = r
        .epsilon
        .iter()
        .map(|(_, evals)| across(evals.iter(), Metric::Success))
        .collect();
    (
        weakest(
            above(&success[0], &success[1]),
            above(&success[2], &success[1]),
        ),
        format!(
            "Success at epsilon 0.00: {}; 0.01: {}; 0.05: {}.",
            show(&success[0], 2),
            show(&success[1], 2),
            show(&success[2], 2)
        ),
    )
}

/// How much a training curve oscillates: the standard deviation of each
/// return's difference from the mean of the returns within
/// [`OSCILLATION_HALF_WINDOW`] episodes of it (0 for no episodes).
pub(crate) fn oscillation(scores: &[f64]) -> f64 {
    let n = scores.len();
    if n == 0 {
        return 0.0;
    }
    let residuals: Vec<f64> = (0..n)
        .map(|i| {
            let window = &scores[i.saturating_sub(OSCILLATION_HALF_WINDOW)
                ..(i + OSCILLATION_HALF_WINDOW + 1).min(n)];
            scores[i] - window.iter().sum::<f64>() / window.len() as f64
        })
        .collect();
    let mean = residuals.iter().sum::<f64>() / n as f64;
    (residuals.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n as f64).sqrt()
}

pub(super) fn clipped_dqn_oscillates_less(r: &Reproduction) -> (Verdict, String) {
    let of = |id: &str| {
        let per_seed: Vec<f64> = r
            .outcome(id)
            .scores()
            .iter()
            .map(|s| oscillation(s))
            .collect();
        agg(&per_seed)
    };
    let (clipped, dqn, double) = (of("clipped-dqn"), of("dqn"), of("double-dqn"));
    (
        below_all(&clipped, &[dqn, double]),
        format!(
            "Spread of training returns about their {}-episode moving mean: Clipped DQN {}, DQN {}, Double DQN {}.",
            2 * OSCILLATION_HALF_WINDOW + 1,
            show(&clipped, 1),
            show(&dqn, 1),
            show(&double, 1)
        ),
    )
}

/// Over the reachable half of the surface (`y >= 0`) of the best action's
/// Q: the share of grid steps toward `y = 0` (down a column) that raise it,
/// and the share of steps toward `x = 0` (along a row) that raise it.
pub(crate) fn rises_toward_pad(surface: &QSurface) -> (f64, f64) {
    let best = |ix: usize, iy: usize| {
        surface
            .q
            .iter()
            .map(|grid| grid[iy][ix])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let reachable: Vec<usize> = (0..surface.ys.len())
        .filter(|&iy| surface.ys[iy] >= 0.0)
        .collect();
    let (mut down, mut down_raise, mut inward, mut inward_raise) = (0, 0, 0, 0);
    for &iy in &reachable {
        for ix in 0..surface.xs.len() {
            // One step toward y = 0, staying in the reachable half.
            if iy > 0 && surface.ys[iy - 1] >= 0.0 {
                down += 1;
                down_raise += usize::from(best(ix, iy - 1) > best(ix, iy));
            }
            // One step toward x = 0.
            let x = surface.xs[ix];
            let toward = match x {
                x if x > 1e-9 && ix > 0 => Some(ix - 1),
                x if x < -1e-9 && ix + 1 < surface.xs.len() => Some(ix + 1),
                _ => None,
            };
            if let Some(jx) = toward {
                inward += 1;
                inward_raise += usize::from(best(jx, iy) > best(ix, iy));
            }
        }
    }
    let share = |raise: usize, all: usize| raise as f64 / all.max(1) as f64;
    (share(down_raise, down), share(inward_raise, inward))
}

pub(super) fn q_rises_toward_pad(r: &Reproduction) -> (Verdict, String) {
    let surface = r
        .q_surface
        .as_ref()
        .expect("checked with the paper's protocol");
    let (down, inward) = rises_toward_pad(surface);
    let least = down.min(inward);
    let verdict = if least >= HELD_SHARE {
        Verdict::Held
    } else if least >= WEAK_SHARE {
        Verdict::Weak
    } else {
        Verdict::NotHeld
    };
    (
        verdict,
        format!(
            "On heuristic DQN's Q surface (training seed 0, the best action's Q, y >= 0), {:.0}% of the grid steps \
             toward y = 0 and {:.0}% of those toward x = 0 raise Q.",
            100.0 * down,
            100.0 * inward
        ),
    )
}

pub(super) fn only_double_dqn_leaves_the_pad(r: &Reproduction) -> (Verdict, String) {
    let left = |id: &str| flown(r, id, |f| f64::from(u8::from(f.left_pad())));
    let others = [
        "dqn",
        "dqn-heuristic",
        "double-dqn-heuristic",
        "clipped-dqn",
        "clipped-dqn-heuristic",
    ];
    let double = left("double-dqn");
    let shares: Vec<String> = others
        .iter()
        .map(|id| format!("{} {}", label(r, id), show(&left(id), 3)))
        .collect();
    (
        above_all(&double, &others.map(left)),
        format!(
            "Share of episodes that touch down on the pad (both legs down, |x| <= {}) and end beside it: Double DQN {}; \
             {}; the paper's own Double DQN (its Algorithm 2, not counted among the others) {}.",
            lunarlab_eval::PAD_HALF_WIDTH,
            show(&double, 3),
            shares.join(", "),
            show(&left("double-dqn-paper"), 3)
        ),
    )
}

pub(super) fn dqn_rotates_more(r: &Reproduction) -> (Verdict, String) {
    let angle = |id: &str| flown(r, id, Flight::mean_abs_angle);
    let spin = |id: &str| flown(r, id, Flight::mean_abs_angular_velocity);
    let (a, ah) = (angle("dqn"), angle("dqn-heuristic"));
    let (s, sh) = (spin("dqn"), spin("dqn-heuristic"));
    (
        weakest(above(&a, &ah), above(&s, &sh)),
        format!(
            "Mean |angle| in flight (radians): DQN {}, DQN+Heuristic {}; mean |angular velocity|: DQN {}, \
             DQN+Heuristic {}.",
            show(&a, 3),
            show(&ah, 3),
            show(&s, 3),
            show(&sh, 3)
        ),
    )
}

#[cfg(test)]
mod tests {
    use lunarlab_plot::QSurface;

    use super::{oscillation, rises_toward_pad, OSCILLATION_HALF_WINDOW};

    #[test]
    fn a_smooth_curve_does_not_oscillate_and_a_zigzag_does() {
        let ramp: Vec<f64> = (0..200).map(f64::from).collect();
        let zigzag: Vec<f64> = (0..200)
            .map(|i| f64::from(i) + if i % 2 == 0 { 50.0 } else { -50.0 })
            .collect();
        let smooth = oscillation(&ramp);
        // Only the ends of a ramp, where the window is cut, move off it.
        assert!(smooth < 2.0, "{smooth}");
        let rough = oscillation(&zigzag);
        assert!(rough > 45.0, "{rough}");
        assert_eq!(oscillation(&[]), 0.0);
        assert_eq!(oscillation(&[3.0; 2 * OSCILLATION_HALF_WINDOW]), 0.0);
    }

    fn surface(value: impl Fn(f64, f64) -> f64) -> QSurface {
        let grid: Vec<f64> = (-10..=10).map(|i| f64::from(i) / 10.0).collect();
        let q = grid
            .iter()
            .map(|&y| grid.iter().map(|&x| value(x, y)).collect())
            .collect();
        QSurface {
            xs: grid.clone(),
            ys: grid,
            q: vec![q],
            action_names: vec!["a".into()],
        }
    }

    #[test]
    fn a_surface_peaked_at_the_pad_rises_toward_it_and_a_tilted_one_does_not() {
        let peaked = surface(|x, y| -(x * x + y * y));
        assert_eq!(rises_toward_pad(&peaked), (1.0, 1.0));
        let (down, inward) = rises_toward_pad(&surface(|x, y| x + y));
        assert_eq!(down, 0.0);
        assert!((inward - 0.5).abs() < 1e-12, "{inward}");
    }
}
