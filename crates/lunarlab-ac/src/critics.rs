//! [`TwinCritics`]: the two Q networks `Q_j(s, a)` both algorithms learn,
//! their soft-updated targets and optimisers. Their input is the row
//! `[s, a]`; an actor learns through them by [`TwinCritics::action_gradient`],
//! the critics' gradient with respect to the action.

use lunarlab_nn::{soft_update_on, Adam, Mlp, Workspace};
use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::{AcError, ACTION_DIM, OBS_DIM};

/// Width of a critic's input row, `[s, a]`.
pub(crate) const CRITIC_IN: usize = OBS_DIM + ACTION_DIM;

/// Which critic an actor's gradient flows through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Through {
    /// The smaller of the two, row by row (SAC; ties go to the first).
    Min,
    /// The first (TD3's actor loss).
    First,
}

/// The two critics, their targets, their optimisers and workspaces.
#[derive(Debug, Clone)]
pub struct TwinCritics {
    pub(crate) online: [Mlp; 2],
    pub(crate) target: [Mlp; 2],
    pub(crate) adam: [Adam; 2],
    grads: Vec<f32>,
    ws_train: [Workspace; 2],
    ws_target: Workspace,
    ws_actor: [Workspace; 2],
    /// Per-row values of the last pass, by critic.
    values: [Vec<f32>; 2],
    d_out: Vec<f32>,
    d_in: [Vec<f32>; 2],
}

impl TwinCritics {
    /// Two critics of layer sizes `sizes` initialised from `rng` (the
    /// first, then the second), targets equal to them, for batches up to
    /// `batch` rows.
    pub(crate) fn new(
        sizes: &[usize],
        batch: usize,
        lr: f32,
        rng: &mut Generator,
    ) -> Result<TwinCritics, AcError> {
        let online = [Mlp::new(sizes, rng)?, Mlp::new(sizes, rng)?];
        Ok(TwinCritics::assemble(online.clone(), online, batch, lr))
    }

    /// Critics restored from their parts (a checkpoint).
    pub(crate) fn assemble(
        online: [Mlp; 2],
        target: [Mlp; 2],
        batch: usize,
        lr: f32,
    ) -> TwinCritics {
        let sizes = online[0].sizes().to_vec();
        let n = online[0].params().len();
        let ws = || Workspace::new(&sizes, batch);
        TwinCritics {
            adam: [Adam::new(n, lr), Adam::new(n, lr)],
            grads: vec![0.0; n],
            ws_train: [ws(), ws()],
            ws_target: ws(),
            ws_actor: [ws(), ws()],
            values: [vec![0.0; batch], vec![0.0; batch]],
            d_out: vec![0.0; batch],
            d_in: [vec![0.0; batch * CRITIC_IN], vec![0.0; batch * CRITIC_IN]],
            online,
            target,
        }
    }

    /// Sets both optimisers' step size.
    pub(crate) fn set_learning_rate(&mut self, lr: f32) {
        self.adam.iter_mut().for_each(|a| a.lr = lr);
    }

    /// `min_j Q'_j` of the targets on `rows` rows of `[s', a']`, into `out`.
    pub(crate) fn target_min(
        &mut self,
        input: &[f32],
        rows: usize,
        out: &mut [f32],
        pool: Option<&SpinPool>,
    ) {
        let q0 = self.target[0].forward_on(input, rows, &mut self.ws_target, pool);
        out[..rows].copy_from_slice(&q0[..rows]);
        let q1 = self.target[1].forward_on(input, rows, &mut self.ws_target, pool);
        for (o, &q) in out[..rows].iter_mut().zip(q1) {
            *o = o.min(q);
        }
    }

    /// `min_j Q_j` of the online critics on `rows` rows of `[s, a]`, into
    /// `out` (the Q-filter's value of the teacher's action).
    pub(crate) fn online_min(
        &mut self,
        input: &[f32],
        rows: usize,
        out: &mut [f32],
        pool: Option<&SpinPool>,
    ) {
        let q0 = self.online[0].forward_on(input, rows, &mut self.ws_target, pool);
        out[..rows].copy_from_slice(&q0[..rows]);
        let q1 = self.online[1].forward_on(input, rows, &mut self.ws_target, pool);
        for (o, &q) in out[..rows].iter_mut().zip(q1) {
            *o = o.min(q);
        }
    }

    /// One step of each critic toward `y` on `rows` rows of `[s, a]`: the
    /// loss `scale * sum_j mean_b (Q_j - y)^2` (SAC's scale is 1/2, TD3's 1).
    /// Returns the loss and the mean of `Q_1(s, a)` before the step.
    pub(crate) fn train(
        &mut self,
        input: &[f32],
        y: &[f32],
        scale: f32,
        pool: Option<&SpinPool>,
    ) -> (f32, f32) {
        let rows = y.len();
        let mut loss = 0.0f64;
        let mut mean_q = 0.0f64;
        for j in 0..2 {
            let q = self.online[j].forward_on(input, rows, &mut self.ws_train[j], pool);
            let d = 2.0 * scale / rows as f32;
            for ((g, &q), &y) in self.d_out[..rows].iter_mut().zip(q).zip(y) {
                let err = q - y;
                *g = d * err;
                loss += f64::from(scale) * f64::from(err * err) / rows as f64;
            }
            if j == 0 {
                mean_q = q.iter().map(|&v| f64::from(v)).sum::<f64>() / rows as f64;
            }
            let net = &self.online[j];
            net.backward_on(
                &self.d_out[..rows],
                &mut self.ws_train[j],
                &mut self.grads,
                pool,
            );
            self.adam[j].step_on(self.online[j].params_mut(), &self.grads, pool);
        }
        (loss as f32, mean_q as f32)
    }

    /// The critics' values at `rows` rows of `[s, a]` (the actor's actions)
    /// and the gradient of `sum_b weight * Q(s_b, a_b)` with respect to each
    /// row's action, through the critic `through` picks: `d_action` gets
    /// `rows x 2` values and the returned slice each row's value of that
    /// critic.
    pub(crate) fn action_gradient(
        &mut self,
        input: &[f32],
        rows: usize,
        weight: f32,
        through: Through,
        d_action: &mut [f32],
        pool: Option<&SpinPool>,
    ) -> &[f32] {
        let critics = match through {
            Through::Min => 2,
            Through::First => 1,
        };
        for j in 0..critics {
            let q = self.online[j].forward_on(input, rows, &mut self.ws_actor[j], pool);
            self.values[j][..rows].copy_from_slice(&q[..rows]);
        }
        if through == Through::Min {
            let (first, second) = self.values.split_at_mut(1);
            for (a, &b) in first[0][..rows].iter_mut().zip(&second[0][..rows]) {
                *a = a.min(b);
            }
        }
        d_action[..rows * ACTION_DIM].fill(0.0);
        for j in 0..critics {
            // Row b's gradient flows through critic j where it is the min.
            for b in 0..rows {
                let picked = match through {
                    Through::First => true,
                    Through::Min => {
                        let (q0, q1) = (self.ws_actor[0].output()[b], self.ws_actor[1].output()[b]);
                        (j == 0) == (q0 <= q1)
                    }
                };
                self.d_out[b] = if picked { weight } else { 0.0 };
            }
            let net = &self.online[j];
            let d_in = &mut self.d_in[j][..rows * CRITIC_IN];
            net.backward_input_on(&self.d_out[..rows], &mut self.ws_actor[j], d_in, pool);
            for (d, row) in d_action
                .chunks_exact_mut(ACTION_DIM)
                .zip(d_in.chunks_exact(CRITIC_IN))
            {
                d[0] += row[OBS_DIM];
                d[1] += row[OBS_DIM + 1];
            }
        }
        &self.values[0][..rows]
    }

    /// `theta'_j <- tau theta_j + (1 - tau) theta'_j` for both critics.
    pub(crate) fn soft_update(&mut self, tau: f32, pool: Option<&SpinPool>) {
        for j in 0..2 {
            soft_update_on(
                self.target[j].params_mut(),
                self.online[j].params(),
                tau,
                pool,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The actor learns through `d/da Q(s, a)`: the critics' gradient with
    /// respect to the action, against central differences of their values.
    #[test]
    fn action_gradient_matches_finite_differences() {
        let mut rng = Generator::from_seed(5);
        let rows = 6;
        let mut critics = TwinCritics::new(&[CRITIC_IN, 16, 12, 1], rows, 1e-3, &mut rng).unwrap();
        let input: Vec<f32> = (0..rows * CRITIC_IN)
            .map(|_| rng.uniform(-1.0, 1.0) as f32)
            .collect();
        for through in [Through::Min, Through::First] {
            let mut d_action = vec![0.0; rows * ACTION_DIM];
            critics.action_gradient(&input, rows, 1.0, through, &mut d_action, None);
            let value = |critics: &mut TwinCritics, input: &[f32], row: usize| -> f64 {
                let mut ws = Workspace::new(critics.online[0].sizes(), rows);
                let q0 = critics.online[0].forward(input, rows, &mut ws)[row];
                let q1 = critics.online[1].forward(input, rows, &mut ws)[row];
                f64::from(match through {
                    Through::Min => q0.min(q1),
                    Through::First => q0,
                })
            };
            for row in 0..rows {
                for i in 0..ACTION_DIM {
                    let h = 1e-3f32;
                    let k = row * CRITIC_IN + OBS_DIM + i;
                    let (mut plus, mut minus) = (input.clone(), input.clone());
                    plus[k] += h;
                    minus[k] -= h;
                    let numeric = (value(&mut critics, &plus, row)
                        - value(&mut critics, &minus, row))
                        / (2.0 * f64::from(h));
                    let analytic = f64::from(d_action[row * ACTION_DIM + i]);
                    assert!(
                        (numeric - analytic).abs() < 2e-3 * (1.0 + numeric.abs()),
                        "{through:?} row {row} action {i}: {numeric} vs {analytic}"
                    );
                }
            }
        }
    }
}
