//! The losses of an update, on the batch's `Q(x, .; theta)` (`b x 4`, row
//! major) and its targets: the TD loss every update takes, and DQfD's
//! large margin on demonstration rows. Each adds its gradient to `d_q`
//! (dLoss/dQ) and its terms, row by row, to the loss's running sum.

use lunarlab_env::ACTIONS;

use crate::replay::Batch;
use crate::target::argmax;

/// DQfD's large-margin loss on a batch's demonstration rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LargeMargin {
    /// The margin `m` added to every action but the demonstrator's.
    pub margin: f32,
    /// The loss's weight `lambda`.
    pub weight: f32,
}

/// The weighted TD loss `sum_i w_i (Q(x_i, a_i) - y_i)^2` and
/// `sum_i Q(x_i, a_i)`, as `(loss, sum_q)`; writes each row's TD error
/// `Q(x_i, a_i) - y_i` to `td_errors` and sets `d_q` to the gradient of
/// the loss's mean, `2 w_i (Q(x_i, a_i) - y_i) / b` at `a_i`, 0 elsewhere.
pub(crate) fn td_loss(
    q: &[f32],
    targets: &[f32],
    batch: &Batch,
    td_errors: &mut [f32],
    d_q: &mut [f32],
) -> (f64, f64) {
    let b = batch.len();
    d_q.fill(0.0);
    let (mut loss, mut sum_q) = (0.0f64, 0.0f64);
    for i in 0..b {
        let k = i * ACTIONS + batch.actions[i] as usize;
        let diff = q[k] - targets[i];
        let w = batch.weights[i];
        td_errors[i] = diff;
        loss += f64::from(w) * f64::from(diff) * f64::from(diff);
        sum_q += f64::from(q[k]);
        d_q[k] = 2.0 * diff * w / b as f32;
    }
    (loss, sum_q)
}

/// `loss` plus DQfD's large margin
/// `lambda * [max_a (Q(x_i, a) + m [a != a_i]) - Q(x_i, a_i)]` of each
/// demonstration row, in row order; adds its gradient, `lambda / b` at the
/// margined argmax and `-lambda / b` at `a_i` when they differ, to `d_q`.
/// A weight that is not positive adds nothing.
pub(crate) fn large_margin_loss(
    q: &[f32],
    batch: &Batch,
    LargeMargin { margin, weight }: LargeMargin,
    d_q: &mut [f32],
    mut loss: f64,
) -> f64 {
    let b = batch.len();
    if weight > 0.0 {
        for i in (0..b).filter(|&i| batch.demo[i]) {
            let row = &q[i * ACTIONS..(i + 1) * ACTIONS];
            let expert = batch.actions[i] as usize;
            let margined: [f32; ACTIONS] =
                std::array::from_fn(|a| row[a] + if a == expert { 0.0 } else { margin });
            let best = argmax(&margined);
            loss += f64::from(weight) * f64::from(margined[best] - row[expert]);
            if best != expert {
                d_q[i * ACTIONS + best] += weight / b as f32;
                d_q[i * ACTIONS + expert] -= weight / b as f32;
            }
        }
    }
    loss
}
