//! TD3's update (Fujimoto et al. 2018), in Stable-Baselines3's order: the
//! critics' step toward the clipped double-Q target of the smoothed target
//! policy; every `policy_delay` updates, the actor's step through the first
//! critic and the soft update of every target.

use lunarlab_nn::soft_update_on;
use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::agent::{AcAgent, Step, UpdateStats};
use crate::critics::{Through, CRITIC_IN};
use crate::math::{normals, tanh};
use crate::{Batch, ACTION_DIM, OBS_DIM};

impl AcAgent {
    pub(crate) fn td3_update(
        &mut self,
        batch: &Batch,
        step: Step,
        rng: &mut Generator,
        pool: Option<&SpinPool>,
    ) -> UpdateStats {
        let b = batch.len();
        // 1. y = r + gamma (1 - d) min_j Q'_j(s', clip(pi'(s') + clip(noise))).
        self.smoothed_target(batch, step.gamma, rng, pool);
        // 2. The critics: sum_j mean (Q_j(s, a) - y)^2.
        let y = &self.scratch.y[..b];
        let (critic_loss, mean_q) = self.critics.train(&batch.obs_actions, y, 1.0, pool);
        if !self.updates.is_multiple_of(self.td3.policy_delay) {
            return UpdateStats {
                critic_loss,
                actor_loss: None,
                mean_q,
            };
        }
        // 3. The actor: -mean Q_1(s, pi(s)), plus the fading behaviour cloning.
        let actor_loss = self.td3_actor_step(batch, step, pool);
        // 4. Every target, softly.
        self.critics.soft_update(step.tau, pool);
        let target_actor = self.actor_target.as_mut().expect("TD3 has a target actor");
        soft_update_on(
            target_actor.params_mut(),
            self.actor.params(),
            step.tau,
            pool,
        );
        UpdateStats {
            critic_loss,
            actor_loss: Some(actor_loss),
            mean_q,
        }
    }

    /// The clipped double-Q target of every row into `scratch.y`, from the
    /// target actor's action at `s'` plus clipped Gaussian noise.
    fn smoothed_target(
        &mut self,
        batch: &Batch,
        gamma: f32,
        rng: &mut Generator,
        pool: Option<&SpinPool>,
    ) {
        let b = batch.len();
        let s = &mut self.scratch;
        let target_actor = self.actor_target.as_ref().expect("TD3 has a target actor");
        let out_next = target_actor.forward_on(&batch.next_obs, b, &mut s.ws_next, pool);
        normals(rng, &mut s.eps_next[..b * ACTION_DIM]);
        let (sigma, clip) = (
            self.td3.target_noise as f32,
            self.td3.target_noise_clip as f32,
        );
        for r in 0..b {
            let row = &mut s.next_input[r * CRITIC_IN..(r + 1) * CRITIC_IN];
            row[..OBS_DIM].copy_from_slice(&batch.next_obs[r * OBS_DIM..(r + 1) * OBS_DIM]);
            for i in 0..ACTION_DIM {
                let noise = (sigma * s.eps_next[r * ACTION_DIM + i]).clamp(-clip, clip);
                row[OBS_DIM + i] = (tanh(out_next[r * ACTION_DIM + i]) + noise).clamp(-1.0, 1.0);
            }
        }
        self.critics
            .target_min(&s.next_input, b, &mut s.target_q, pool);
        for r in 0..b {
            s.y[r] = batch.rewards[r] + gamma * (1.0 - batch.terminated[r]) * s.target_q[r];
        }
    }

    /// The actor's step on `-mean Q_1(s, tanh(actor(s)))` and the cloning
    /// term; returns the loss.
    fn td3_actor_step(&mut self, batch: &Batch, step: Step, pool: Option<&SpinPool>) -> f32 {
        let b = batch.len();
        let s = &mut self.scratch;
        let out = self.actor.forward_on(&batch.obs, b, &mut s.ws_obs, pool);
        s.actor_out[..b * ACTION_DIM].copy_from_slice(out);
        for r in 0..b {
            let row = &mut s.pi_input[r * CRITIC_IN..(r + 1) * CRITIC_IN];
            row[..OBS_DIM].copy_from_slice(&batch.obs[r * OBS_DIM..(r + 1) * OBS_DIM]);
            for i in 0..ACTION_DIM {
                row[OBS_DIM + i] = tanh(s.actor_out[r * ACTION_DIM + i]);
            }
        }
        let weight = -1.0 / b as f32;
        let q = self.critics.action_gradient(
            &s.pi_input,
            b,
            weight,
            Through::First,
            &mut s.d_action,
            pool,
        );
        s.q_pi[..b].copy_from_slice(q);
        let mut loss = -s.q_pi[..b].iter().map(|&q| f64::from(q)).sum::<f64>() / b as f64;
        for (k, d) in s.d_out[..b * ACTION_DIM].iter_mut().enumerate() {
            let a = s.pi_input[(k / ACTION_DIM) * CRITIC_IN + OBS_DIM + k % ACTION_DIM];
            *d = s.d_action[k] * (1.0 - a * a);
        }
        loss += f64::from(self.clone_teacher(batch, step, pool));
        let s = &mut self.scratch;
        self.actor.backward_on(
            &s.d_out[..b * ACTION_DIM],
            &mut s.ws_obs,
            &mut s.grads,
            pool,
        );
        self.actor_adam
            .step_on(self.actor.params_mut(), &s.grads, pool);
        loss as f32
    }
}
