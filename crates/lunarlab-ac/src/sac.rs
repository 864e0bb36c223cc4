//! SAC's update (Haarnoja et al. 2018, with learned entropy), in
//! Stable-Baselines3's order: the actor's sample at `s`, the entropy
//! coefficient's step, the critics' step toward the soft target, the
//! actor's step through the just-updated critics, the targets' soft update.

use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::agent::{AcAgent, Step, UpdateStats};
use crate::critics::{Through, CRITIC_IN};
use crate::math::{exp, normals};
use crate::policy::{behaviour_cloning, squashed_backward, squashed_sample};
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
        let s = &mut self.scratch;

        // 1. a ~ pi(.|s), reparameterised, and log pi(a|s).
        let out = self.actor.forward_on(&batch.obs, b, &mut s.ws_obs, pool);
        normals(rng, &mut s.eps[..b * ACTION_DIM]);
        for r in 0..b {
            let row = &mut s.pi_input[r * CRITIC_IN..(r + 1) * CRITIC_IN];
            row[..OBS_DIM].copy_from_slice(&batch.obs[r * OBS_DIM..(r + 1) * OBS_DIM]);
            let eps = &s.eps[r * ACTION_DIM..(r + 1) * ACTION_DIM];
            s.log_probs[r] =
                squashed_sample(&out[r * OUTS..(r + 1) * OUTS], eps, &mut row[OBS_DIM..]);
        }

        // 2. The entropy coefficient: alpha is taken before its step.
        let alpha = exp(self.log_alpha);
        if self.learn_alpha {
            let mean_log_prob =
                s.log_probs[..b].iter().map(|&l| f64::from(l)).sum::<f64>() / b as f64;
            let grad = -(mean_log_prob + f64::from(self.target_entropy)) as f32;
            let mut log_alpha = [self.log_alpha];
            self.alpha_adam.step(&mut log_alpha, &[grad]);
            self.log_alpha = log_alpha[0];
        }

        // 3. The soft target: y = r + gamma (1 - d) (min_j Q'_j(s', a') - alpha log pi(a'|s')).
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
            s.y[r] = batch.rewards[r] + step.gamma * (1.0 - batch.terminated[r]) * soft;
        }

        // 4. The critics: 1/2 sum_j mean (Q_j(s, a) - y)^2.
        let (critic_loss, mean_q) = self.critics.train(&batch.obs_actions, &s.y[..b], 0.5, pool);

        // 5. The actor: mean(alpha log pi(a|s) - min_j Q_j(s, a)), through
        // the updated critics, plus the fading behaviour cloning.
        let weight = -1.0 / b as f32;
        let q_pi = self.critics.action_gradient(
            &s.pi_input,
            b,
            weight,
            Through::Min,
            &mut s.d_action,
            pool,
        );
        let mut actor_loss = 0.0f64;
        for (&log_prob, &q) in s.log_probs[..b].iter().zip(q_pi) {
            actor_loss += f64::from(alpha * log_prob - q) / b as f64;
        }
        let mean_abs_q = q_pi.iter().map(|q| f64::from(q.abs())).sum::<f64>() / b as f64;
        let q_pi_demos: Vec<f32> = q_pi[..batch.demos].to_vec();
        for r in 0..b {
            squashed_backward(
                &out[r * OUTS..(r + 1) * OUTS],
                &s.eps[r * ACTION_DIM..(r + 1) * ACTION_DIM],
                &s.d_action[r * ACTION_DIM..(r + 1) * ACTION_DIM],
                alpha / b as f32,
                &mut s.d_out[r * OUTS..(r + 1) * OUTS],
            );
        }
        if step.bc_weight > 0.0 && batch.demos > 0 {
            let d = batch.demos;
            let keep = &mut s.keep[..d];
            keep.fill(true);
            if step.q_filter {
                self.critics.online_min(
                    &batch.obs_actions[..d * CRITIC_IN],
                    d,
                    &mut s.demo_q,
                    pool,
                );
                for (k, (&teacher, &own)) in keep.iter_mut().zip(s.demo_q.iter().zip(&q_pi_demos)) {
                    *k = teacher > own;
                }
            }
            let teacher: Vec<f32> = (0..d).flat_map(|r| batch.action(r).to_vec()).collect();
            let w = step.bc_weight * mean_abs_q as f32;
            actor_loss += f64::from(behaviour_cloning(
                out,
                OUTS,
                &teacher,
                keep,
                w,
                &mut s.d_out,
            ));
        }
        self.actor
            .backward_on(&s.d_out[..b * OUTS], &mut s.ws_obs, &mut s.grads, pool);
        self.actor_adam
            .step_on(self.actor.params_mut(), &s.grads, pool);

        // 6. The critics' targets.
        self.critics.soft_update(step.tau, pool);
        UpdateStats {
            critic_loss,
            actor_loss: Some(actor_loss as f32),
            mean_q,
        }
    }
}
