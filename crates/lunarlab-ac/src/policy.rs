//! What both actors share: the squashing of an action into [-1, 1], SAC's
//! tanh-Gaussian sample and its log-probability (with the change of
//! variables' correction), the behaviour-cloning term and the Q-filter, and
//! the greedy action a trained actor takes.

use lunarlab_nn::{Mlp, Workspace};

use crate::math::{exp, ln, tanh, HALF_LN_TAU};
use crate::ACTION_DIM;

/// SAC's bounds on the log standard deviation (SB3's hard clamp).
pub(crate) const LOG_STD_MIN: f32 = -20.0;
/// See [`LOG_STD_MIN`].
pub(crate) const LOG_STD_MAX: f32 = 2.0;
/// Added inside the log of the tanh correction, as SB3 does, so that a
/// saturated action keeps a finite log-probability.
pub(crate) const SQUASH_EPS: f32 = 1e-6;

/// One SAC sample: `u = mean + std * eps`, `a = tanh(u)`, and
/// `log pi(a|s) = sum_i [log N(u_i; mean_i, std_i) - log(1 - a_i^2 + 1e-6)]`.
/// `out` is the actor's row `[mean_0, mean_1, log_std_0, log_std_1]`.
pub(crate) fn squashed_sample(out: &[f32], eps: &[f32], action: &mut [f32]) -> f32 {
    let mut log_prob = 0.0f32;
    for i in 0..ACTION_DIM {
        let log_std = out[ACTION_DIM + i].clamp(LOG_STD_MIN, LOG_STD_MAX);
        let u = out[i] + exp(log_std) * eps[i];
        let a = tanh(u);
        action[i] = a;
        log_prob += -0.5 * eps[i] * eps[i] - log_std - HALF_LN_TAU - ln(1.0 - a * a + SQUASH_EPS);
    }
    log_prob
}

/// The gradient of `d_action . a + alpha_weight * log pi(a|s)` with respect to
/// the actor's row `out`, for the sample [`squashed_sample`] drew with
/// `eps` (the reparameterisation: `eps` is held fixed). Written into
/// `d_out` (4 values).
pub(crate) fn squashed_backward(
    out: &[f32],
    eps: &[f32],
    d_action: &[f32],
    alpha_weight: f32,
    d_out: &mut [f32],
) {
    for i in 0..ACTION_DIM {
        let raw = out[ACTION_DIM + i];
        let log_std = raw.clamp(LOG_STD_MIN, LOG_STD_MAX);
        let std = exp(log_std);
        let a = tanh(out[i] + std * eps[i]);
        let slope = 1.0 - a * a;
        // d/du of -log(1 - tanh(u)^2 + 1e-6).
        let d_correction = 2.0 * a * slope / (slope + SQUASH_EPS);
        let du = d_action[i] * slope + alpha_weight * d_correction;
        d_out[i] = du;
        // log N(u; mean, std) = -eps^2 / 2 - log_std - c: its own -1, and
        // u's dependence on log_std through std * eps; 0 outside the clamp.
        let inside = (LOG_STD_MIN..=LOG_STD_MAX).contains(&raw);
        d_out[ACTION_DIM + i] = if inside {
            du * std * eps[i] - alpha_weight
        } else {
            0.0
        };
    }
}

/// The behaviour-cloning term over the batch's demonstration rows
/// (`actions` holds the teacher's, row-major): with `weight` (already
/// scaled by the critic, as TD3+BC does) its loss is
/// `weight * mean_rows sum_i (tanh(out_i) - a_i)^2` on the rows `keep`
/// allows, `out_i` being each row's first two columns (the action before
/// its tanh). Adds the gradient into `d_out` (rows of `stride`) and
/// returns the loss.
pub(crate) fn behaviour_cloning(
    out: &[f32],
    stride: usize,
    actions: &[f32],
    keep: &[bool],
    weight: f32,
    d_out: &mut [f32],
) -> f32 {
    let rows = keep.len();
    if rows == 0 || weight == 0.0 {
        return 0.0;
    }
    let scale = weight / rows as f32;
    let mut loss = 0.0f32;
    for (row, &kept) in keep.iter().enumerate() {
        if !kept {
            continue;
        }
        for i in 0..ACTION_DIM {
            let a = tanh(out[row * stride + i]);
            let err = a - actions[row * ACTION_DIM + i];
            loss += scale * err * err;
            d_out[row * stride + i] += scale * 2.0 * err * (1.0 - a * a);
        }
    }
    loss
}

/// The greedy action of a trained actor at each of `rows` observations:
/// `tanh` of its first two outputs (SAC's mean; TD3's action).
pub fn greedy_actions(
    actor: &Mlp,
    obs: &[f32],
    rows: usize,
    ws: &mut Workspace,
    actions: &mut [f32],
) {
    let out = actor.forward(obs, rows, ws);
    let stride = actor.outputs();
    for row in 0..rows {
        for i in 0..ACTION_DIM {
            actions[row * ACTION_DIM + i] = tanh(out[row * stride + i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `d_action . a + w * log pi` as a function of the actor's row, for
    /// finite differences.
    fn objective(out: &[f32], eps: &[f32], d_action: &[f32], w: f32) -> f64 {
        let mut a = [0.0; 2];
        let log_prob = squashed_sample(out, eps, &mut a);
        f64::from(d_action[0] * a[0] + d_action[1] * a[1] + w * log_prob)
    }

    #[test]
    fn squashed_gradient_matches_finite_differences() {
        let eps = [0.7f32, -1.3];
        let d_action = [0.4f32, -0.9];
        for out in [
            [0.3f32, -0.2, -0.5, 0.1],
            [1.2, -0.8, -1.5, 0.4],
            [0.0, 0.5, 0.5, -25.0],
            [-4.0, 0.5, 2.5, 0.0],
        ] {
            let mut grad = [0.0; 4];
            squashed_backward(&out, &eps, &d_action, 0.2, &mut grad);
            for k in 0..4 {
                let h = 1e-3f32;
                let (mut plus, mut minus) = (out, out);
                plus[k] += h;
                minus[k] -= h;
                let numeric = (objective(&plus, &eps, &d_action, 0.2)
                    - objective(&minus, &eps, &d_action, 0.2))
                    / (2.0 * f64::from(h));
                let err = (numeric - f64::from(grad[k])).abs();
                assert!(
                    err < 2e-3 * (1.0 + numeric.abs()),
                    "out {out:?} k {k}: {numeric} vs {}",
                    grad[k]
                );
            }
        }
    }

    #[test]
    fn log_prob_is_the_change_of_variables() {
        // One dimension's density of a = tanh(u), u ~ N(m, s), at a:
        // N(u; m, s) / (1 - a^2); with SB3's 1e-6 it is a hair lower.
        let out = [0.2f32, 0.0, -0.7, 0.0];
        let eps = [0.5f32, 0.0];
        let mut a = [0.0; 2];
        let log_prob = squashed_sample(&out, &eps, &mut a);
        let s = (-0.7f64).exp();
        let u = 0.2 + s * 0.5;
        let density = |e: f64, ls: f64| -0.5 * e * e - ls - 0.5 * std::f64::consts::TAU.ln();
        let want = density(0.5, -0.7) - (1.0 - u.tanh().powi(2)).ln() + density(0.0, 0.0);
        assert!(
            (f64::from(log_prob) - want).abs() < 1e-4,
            "{log_prob} vs {want}"
        );
    }

    #[test]
    fn cloning_gradient_matches_finite_differences() {
        let out = [0.3f32, -0.4, 0.9, 0.1, -1.1, 0.5];
        let actions = [0.5f32, -0.5, 0.0, 0.2];
        let keep = [true, true];
        let loss = |o: &[f32]| {
            let mut scratch = [0.0; 6];
            f64::from(behaviour_cloning(o, 3, &actions, &keep, 0.7, &mut scratch))
        };
        let mut grad = [0.0; 6];
        behaviour_cloning(&out, 3, &actions, &keep, 0.7, &mut grad);
        for k in 0..6 {
            let h = 1e-3f32;
            let (mut plus, mut minus) = (out, out);
            plus[k] += h;
            minus[k] -= h;
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * f64::from(h));
            assert!(
                (numeric - f64::from(grad[k])).abs() < 1e-3,
                "k {k}: {numeric} vs {}",
                grad[k]
            );
        }
        assert_eq!(grad[2], 0.0, "the third column is not an action");
    }
}
