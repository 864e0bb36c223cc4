//! SAC's update (Haarnoja et al. 2018, with learned entropy), in
//! Stable-Baselines3's order: the actor's sample at `s`, the entropy
//! coefficient's step, the critics' step toward the soft target, the
//! actor's step through the just-updated critics, the targets' soft update.

use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::agent::{AcAgent, Step, UpdateStats};
use crate::critics::{Through, CRITIC_IN};
use crate::math::{exp, normals};
use crate::policy::{squashed_backward, squashed_sample};
use crate::{Batch, ACTION_DIM, OBS_DIM};

/// The actor's outputs per row: two means, two log standard deviations.
const OUTS: usize = 2 * ACTION_DIM;

impl AcAgent {
    pub(crate) fn sac_update(
        &mut self,
        batch: &Batch,
        step: Step,
        rng: &mut Generator,
        pool: Option<&SpinPool>,
    ) -> UpdateStats {
        let b = batch.len();
        // 1. a ~ pi(.|s), reparameterised, and log pi(a|s).
        self.sample_at_obs(batch, rng, pool);
        // 2. The entropy coefficient: alpha is taken before its step.
        let alpha = exp(self.log_alpha);
        if self.learn_alpha {
            self.entropy_step(b);
        }
        // 3. The soft target: y = r + gamma (1 - d) (min_j Q'_j(s', a') - alpha log pi(a'|s')).
        self.soft_target(batch, alpha, step.gamma, rng, pool);
        // 4. The critics: 1/2 sum_j mean (Q_j(s, a) - y)^2.
        let y = &self.scratch.y[..b];
        let (critic_loss, mean_q) = self.critics.train(&batch.obs_actions, y, 0.5, pool);
        // 5. The actor: mean(alpha log pi(a|s) - min_j Q_j(s, a)), through
        // the updated critics, plus the fading behaviour cloning.
        let actor_loss = self.sac_actor_step(batch, alpha, step, pool);
        // 6. The critics' targets.
        self.critics.soft_update(step.tau, pool);
        UpdateStats {
            critic_loss,
            actor_loss: Some(actor_loss),
            mean_q,
        }
    }

    /// The actor's outputs at the batch's `s` (kept for its backward pass),
    /// a reparameterised sample `a` in each row of `[s, a]`, and `log pi(a|s)`.
    fn sample_at_obs(&mut self, batch: &Batch, rng: &mut Generator, pool: Option<&SpinPool>) {
        let b = batch.len();
        let s = &mut self.scratch;
        let out = self.actor.forward_on(&batch.obs, b, &mut s.ws_obs, pool);
        s.actor_out[..b * OUTS].copy_from_slice(out);
        normals(rng, &mut s.eps[..b * ACTION_DIM]);
        for r in 0..b {
            let row = &mut s.pi_input[r * CRITIC_IN..(r + 1) * CRITIC_IN];
            row[..OBS_DIM].copy_from_slice(&batch.obs[r * OBS_DIM..(r + 1) * OBS_DIM]);
            let eps = &s.eps[r * ACTION_DIM..(r + 1) * ACTION_DIM];
            let out = &s.actor_out[r * OUTS..(r + 1) * OUTS];
            s.log_probs[r] = squashed_sample(out, eps, &mut row[OBS_DIM..]);
        }
    }

    /// One step of `log alpha` on `-mean(log alpha (log pi + target entropy))`.
    fn entropy_step(&mut self, b: usize) {
        let log_probs = &self.scratch.log_probs[..b];
        let mean_log_prob = log_probs.iter().map(|&l| f64::from(l)).sum::<f64>() / b as f64;
        let grad = -(mean_log_prob + f64::from(self.target_entropy)) as f32;
        let mut log_alpha = [self.log_alpha];
        self.alpha_adam.step(&mut log_alpha, &[grad]);
        self.log_alpha = log_alpha[0];
    }

    /// The soft TD target of every row into `scratch.y`, from a fresh
    /// sample `a' ~ pi(.|s')` and the critics' targets.
    fn soft_target(
        &mut self,
        batch: &Batch,
        alpha: f32,
        gamma: f32,
        rng: &mut Generator,
        pool: Option<&SpinPool>,
    ) {
        let b = batch.len();
        let s = &mut self.scratch;
        let out_next = self
            .actor
            .forward_on(&batch.next_obs, b, &mut s.ws_next, pool);
        normals(rng, &mut s.eps_next[..b * ACTION_DIM]);
        for r in 0..b {
            let row = &mut s.next_input[r * CRITIC_IN..(r + 1) * CRITIC_IN];
            row[..OBS_DIM].copy_from_slice(&batch.next_obs[r * OBS_DIM..(r + 1) * OBS_DIM]);
            let eps = &s.eps_next[r * ACTION_DIM..(r + 1) * ACTION_DIM];
            let out = &out_next[r * OUTS..(r + 1) * OUTS];
            s.log_probs_next[r] = squashed_sample(out, eps, &mut row[OBS_DIM..]);
        }
        self.critics
            .target_min(&s.next_input, b, &mut s.target_q, pool);
        for r in 0..b {
            let soft = s.target_q[r] - alpha * s.log_probs_next[r];
            s.y[r] = batch.rewards[r] + gamma * (1.0 - batch.terminated[r]) * soft;
        }
    }

    /// The actor's step on `mean(alpha log pi(a|s) - min_j Q_j(s, a))` and
    /// the cloning term; returns the loss.
    fn sac_actor_step(
        &mut self,
        batch: &Batch,
        alpha: f32,
        step: Step,
        pool: Option<&SpinPool>,
    ) -> f32 {
        let b = batch.len();
        let s = &mut self.scratch;
        let weight = -1.0 / b as f32;
        let q = self.critics.action_gradient(
            &s.pi_input,
            b,
            weight,
            Through::Min,
            &mut s.d_action,
            pool,
        );
        s.q_pi[..b].copy_from_slice(q);
        let mut loss = 0.0f64;
        for r in 0..b {
            loss += f64::from(alpha * s.log_probs[r] - s.q_pi[r]) / b as f64;
            squashed_backward(
                &s.actor_out[r * OUTS..(r + 1) * OUTS],
                &s.eps[r * ACTION_DIM..(r + 1) * ACTION_DIM],
                &s.d_action[r * ACTION_DIM..(r + 1) * ACTION_DIM],
                alpha / b as f32,
                &mut s.d_out[r * OUTS..(r + 1) * OUTS],
            );
        }
        loss += f64::from(self.clone_teacher(batch, step, pool));
        let s = &mut self.scratch;
        self.actor
            .backward_on(&s.d_out[..b * OUTS], &mut s.ws_obs, &mut s.grads, pool);
        self.actor_adam
            .step_on(self.actor.params_mut(), &s.grads, pool);
        loss as f32
    }
}
