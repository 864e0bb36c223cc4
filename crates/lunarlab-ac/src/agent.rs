//! [`AcAgent`]: the networks of a SAC or TD3 agent, their optimisers, and
//! the buffers an update writes into (allocated once); how it acts.
//! The updates themselves are `sac.rs` and `td3.rs`.

use std::sync::Arc;

use lunarlab_env::Observation;
use lunarlab_nn::{Adam, FlushDenormals, Mlp, Workspace};
use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::critics::{TwinCritics, CRITIC_IN};
use crate::math::{normals, tanh};
use crate::policy::{behaviour_cloning, greedy_actions, squashed_sample};
use crate::{AcConfig, AcError, Algorithm, Td3Config, ACTION_DIM};

/// From this many rows an update splits its rows across the pool's
/// threads (below it, waking them costs more than it saves).
const PARALLEL_FROM_BATCH: usize = 128;

/// What one update reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateStats {
    /// The critics' loss.
    pub critic_loss: f32,
    /// The actor's loss, when the actor was updated (TD3 skips it between
    /// delayed updates).
    pub actor_loss: Option<f32>,
    /// Mean `Q_1(s, a)` over the batch.
    pub mean_q: f32,
}

/// What an update needs besides the batch.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    pub gamma: f32,
    pub tau: f32,
    /// The behaviour-cloning weight now (0: off).
    pub bc_weight: f32,
    pub q_filter: bool,
}

/// The buffers an update writes, sized for one batch.
#[derive(Debug, Clone)]
pub(crate) struct Scratch {
    pub ws_obs: Workspace,
    pub ws_next: Workspace,
    pub ws_act: Workspace,
    pub eps: Vec<f32>,
    pub eps_next: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub log_probs_next: Vec<f32>,
    /// `[s', a']` rows.
    pub next_input: Vec<f32>,
    /// `[s, pi(s)]` rows.
    pub pi_input: Vec<f32>,
    pub y: Vec<f32>,
    pub target_q: Vec<f32>,
    pub demo_q: Vec<f32>,
    pub d_action: Vec<f32>,
    /// The actor's outputs at `s`, and the critics' value of its action.
    pub actor_out: Vec<f32>,
    pub q_pi: Vec<f32>,
    pub d_out: Vec<f32>,
    pub grads: Vec<f32>,
    pub keep: Vec<bool>,
}

impl Scratch {
    fn new(actor: &Mlp, batch: usize) -> Scratch {
        let outs = actor.outputs();
        Scratch {
            ws_obs: Workspace::new(actor.sizes(), batch),
            ws_next: Workspace::new(actor.sizes(), batch),
            ws_act: Workspace::new(actor.sizes(), 1),
            eps: vec![0.0; batch * ACTION_DIM],
            eps_next: vec![0.0; batch * ACTION_DIM],
            log_probs: vec![0.0; batch],
            log_probs_next: vec![0.0; batch],
            next_input: vec![0.0; batch * CRITIC_IN],
            pi_input: vec![0.0; batch * CRITIC_IN],
            y: vec![0.0; batch],
            target_q: vec![0.0; batch],
            demo_q: vec![0.0; batch],
            d_action: vec![0.0; batch * ACTION_DIM],
            actor_out: vec![0.0; batch * outs],
            q_pi: vec![0.0; batch],
            d_out: vec![0.0; batch * outs],
            grads: vec![0.0; actor.params().len()],
            keep: vec![false; batch],
        }
    }
}

/// A SAC or TD3 agent: actor (and TD3's target actor), twin critics with
/// targets, Adam for each, and SAC's entropy coefficient.
#[derive(Debug)]
pub struct AcAgent {
    pub(crate) algorithm: Algorithm,
    pub(crate) actor: Mlp,
    /// TD3's target actor.
    pub(crate) actor_target: Option<Mlp>,
    pub(crate) actor_adam: Adam,
    pub(crate) critics: TwinCritics,
    /// SAC's `log alpha`.
    pub(crate) log_alpha: f32,
    pub(crate) alpha_adam: Adam,
    /// Updates taken (TD3's delay counts them).
    pub(crate) updates: u64,
    /// Whether SAC learns its entropy coefficient, and toward what.
    pub(crate) learn_alpha: bool,
    pub(crate) target_entropy: f32,
    pub(crate) td3: Td3Config,
    pub(crate) scratch: Scratch,
    flush_denormals: bool,
    pool: Option<Arc<SpinPool>>,
}

impl AcAgent {
    /// Fresh networks for `config`: the actor's weights drawn from `rng`
    /// first, then each critic's.
    pub fn new(config: &AcConfig, rng: &mut Generator) -> Result<AcAgent, AcError> {
        let actor = Mlp::new(&config.actor_sizes(), rng)?;
        let lr = config.learning_rate as f32;
        let critics = TwinCritics::new(&config.critic_sizes(), config.batch_size, lr, rng)?;
        let log_alpha = crate::math::ln(config.sac.alpha_init as f32);
        Ok(AcAgent::assemble(config, actor, critics, log_alpha))
    }

    /// An agent of these networks (fresh optimisers, the target actor a
    /// copy of the actor).
    pub(crate) fn assemble(
        config: &AcConfig,
        actor: Mlp,
        critics: TwinCritics,
        log_alpha: f32,
    ) -> AcAgent {
        let lr = config.learning_rate as f32;
        AcAgent {
            algorithm: config.algorithm,
            actor_target: (config.algorithm == Algorithm::Td3).then(|| actor.clone()),
            actor_adam: Adam::new(actor.params().len(), lr),
            scratch: Scratch::new(&actor, config.batch_size),
            actor,
            critics,
            log_alpha,
            alpha_adam: Adam::new(1, lr),
            updates: 0,
            learn_alpha: config.sac.learn_alpha,
            target_entropy: config.sac.target_entropy as f32,
            td3: config.td3,
            flush_denormals: config.flush_denormals,
            pool: None,
        }
    }

    /// The actor.
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// Replaces the actor's weights (a saved policy); errors on a shape mismatch.
    pub fn set_actor(&mut self, actor: &Mlp) -> Result<(), AcError> {
        Ok(self.actor.copy_from(actor)?)
    }

    /// SAC's entropy coefficient now.
    pub fn alpha(&self) -> f32 {
        crate::math::exp(self.log_alpha)
    }

    /// Uses `threads` threads for updates of 128 rows or more (the same bits).
    pub fn set_threads(&mut self, threads: usize) {
        let current = self.pool.as_ref().map_or(1, |p| p.shares());
        if threads.max(1) != current {
            self.pool = (threads > 1).then(|| Arc::new(SpinPool::new("lunarlab-ac", threads - 1)));
        }
    }

    /// Sets every optimiser's step size.
    pub(crate) fn set_learning_rate(&mut self, lr: f32) {
        self.actor_adam.lr = lr;
        self.alpha_adam.lr = lr;
        self.critics.set_learning_rate(lr);
    }

    /// One update on `batch` (its first `batch.demos` rows the teacher's).
    pub(crate) fn update(
        &mut self,
        batch: &crate::Batch,
        step: Step,
        rng: &mut Generator,
    ) -> UpdateStats {
        let _ftz = FlushDenormals::new(self.flush_denormals);
        let pool = self.pool.clone();
        let pool = pool
            .as_deref()
            .filter(|_| batch.len() >= PARALLEL_FROM_BATCH);
        self.updates += 1;
        match self.algorithm {
            Algorithm::Sac => self.sac_update(batch, step, rng, pool),
            Algorithm::Td3 => self.td3_update(batch, step, rng, pool),
        }
    }

    /// Adds the behaviour-cloning term over the batch's demonstration rows
    /// to the actor's gradient (`scratch.d_out`, on `scratch.actor_out`),
    /// with the Q-filter when asked: a row is cloned only where the critics
    /// value the teacher's action above the actor's (`scratch.q_pi`).
    /// Returns the term's loss.
    pub(crate) fn clone_teacher(
        &mut self,
        batch: &crate::Batch,
        step: Step,
        pool: Option<&SpinPool>,
    ) -> f32 {
        let d = batch.demos;
        if step.bc_weight == 0.0 || d == 0 {
            return 0.0;
        }
        let (b, stride) = (batch.len(), self.actor.outputs());
        let s = &mut self.scratch;
        let keep = &mut s.keep[..d];
        keep.fill(true);
        if step.q_filter {
            let teacher_input = &batch.obs_actions[..d * CRITIC_IN];
            self.critics
                .online_min(teacher_input, d, &mut s.demo_q, pool);
            for (k, (&teacher, &own)) in keep.iter_mut().zip(s.demo_q.iter().zip(&s.q_pi)) {
                *k = teacher > own;
            }
        }
        let teacher: Vec<f32> = (0..d).flat_map(|r| batch.action(r).to_vec()).collect();
        // TD3+BC's scale: the critic's mean magnitude over the batch.
        let mean_abs_q = s.q_pi[..b].iter().map(|q| f64::from(q.abs())).sum::<f64>() / b as f64;
        let weight = step.bc_weight * mean_abs_q as f32;
        behaviour_cloning(&s.actor_out, stride, &teacher, keep, weight, &mut s.d_out)
    }

    /// Whether the critics value `candidate` above `own` at `obs` (each
    /// action's value the smaller of the two critics').
    pub fn prefers(
        &mut self,
        obs: &Observation,
        candidate: &[f32; ACTION_DIM],
        own: &[f32; ACTION_DIM],
    ) -> bool {
        let _ftz = FlushDenormals::new(self.flush_denormals);
        let mut input = [0.0f32; 2 * CRITIC_IN];
        for (row, action) in input.chunks_exact_mut(CRITIC_IN).zip([candidate, own]) {
            row[..obs.len()].copy_from_slice(obs);
            row[obs.len()..].copy_from_slice(action);
        }
        let mut values = [0.0f32; 2];
        self.critics.online_min(&input, 2, &mut values, None);
        values[0] > values[1]
    }

    /// The action the agent takes at `obs`: greedily, or while training
    /// (SAC: a sample of its policy; TD3: its action plus Gaussian noise of
    /// `noise`, clipped to [-1, 1]).
    pub fn act(
        &mut self,
        obs: &Observation,
        explore: Option<(&mut Generator, f64)>,
    ) -> [f32; ACTION_DIM] {
        let _ftz = FlushDenormals::new(self.flush_denormals);
        let mut action = [0.0f32; ACTION_DIM];
        let Some((rng, noise)) = explore else {
            greedy_actions(&self.actor, obs, 1, &mut self.scratch.ws_act, &mut action);
            return action;
        };
        let out = self.actor.forward(obs, 1, &mut self.scratch.ws_act);
        let mut eps = [0.0f32; ACTION_DIM];
        normals(rng, &mut eps);
        match self.algorithm {
            Algorithm::Sac => {
                squashed_sample(out, &eps, &mut action);
            }
            Algorithm::Td3 => {
                for i in 0..ACTION_DIM {
                    action[i] = (tanh(out[i]) + noise as f32 * eps[i]).clamp(-1.0, 1.0);
                }
            }
        }
        action
    }
}
