//! [`Sampler`]: where an update's batch comes from. It holds the replay
//! buffer, the controller's demonstrations (`[guide]`) and the replay
//! slots' priorities (`[prioritized]`); it stores each new transition in
//! its place, draws each batch, and feeds the batch's TD errors back into
//! the priorities.

use std::ops::Range;

use lunarlab_rng::Generator;

use crate::priority::Prioritized;
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::{DqnConfig, GuideConfig, PrioritizedConfig};

/// The replay buffer, the demonstrations and prioritized replay's state.
#[derive(Debug, Clone)]
pub(crate) struct Sampler {
    /// The agent's own transitions.
    pub(crate) replay: ReplayBuffer,
    /// The controller's demonstrations, never overwritten (`[guide]`).
    pub(crate) demos: Option<ReplayBuffer>,
    /// Priorities of `replay`'s slots (`[prioritized]`).
    pub(crate) prioritized: Option<Prioritized>,
    /// The demonstrations' share of a batch, on its schedule.
    guide: GuideConfig,
    /// Beta's schedule, under prioritized replay.
    schedule: PrioritizedConfig,
    /// The replay slot of each batch row (prioritized replay).
    slots: Vec<usize>,
    /// The last batch's rows drawn from the replay buffer.
    own_rows: Range<usize>,
}

impl Sampler {
    /// Empty buffers for `config`: the replay buffer, room for
    /// `guide.demo_episodes` full episodes of demonstrations, and a
    /// priority per replay slot under `[prioritized]`.
    pub(crate) fn new(config: &DqnConfig) -> Sampler {
        let guide = config.guide.clone();
        let demo_slots = guide.demo_episodes as usize * config.env.max_episode_steps as usize;
        let p = config.prioritized;
        Sampler {
            replay: ReplayBuffer::new(config.replay_capacity),
            demos: (demo_slots > 0).then(|| ReplayBuffer::new(demo_slots)),
            prioritized: p
                .enabled
                .then(|| Prioritized::new(config.replay_capacity, p.alpha, p.epsilon)),
            guide,
            schedule: p,
            slots: vec![0; config.batch_size],
            own_rows: 0..0,
        }
    }

    /// Transitions stored, demonstrations included.
    pub(crate) fn len(&self) -> usize {
        self.replay.len() + self.demos.as_ref().map_or(0, ReplayBuffer::len)
    }

    /// Stores a transition: a demonstration episode's into the
    /// demonstrations, any other's into the replay buffer (with its slot's
    /// priority when replay is prioritized).
    pub(crate) fn store(&mut self, transition: &Transition, demo_episode: bool) {
        match (&mut self.demos, demo_episode) {
            (Some(demos), true) => demos.push(transition),
            _ => {
                if let Some(p) = &mut self.prioritized {
                    p.on_push(self.replay.write_index());
                }
                self.replay.push(transition);
            }
        }
    }

    /// Fills `batch` after `env_steps` env steps and returns how many of
    /// its rows are demonstrations. Rows `[0, from_demos)` are drawn from
    /// the demonstrations (all of them while the replay buffer is empty,
    /// else a share `guide.demo_ratio_at(env_steps)`), the rest from the
    /// replay buffer, uniformly or by priority; the draws from `rng` are
    /// in that order.
    pub(crate) fn sample(
        &mut self,
        rng: &mut Generator,
        batch: &mut Batch,
        env_steps: u64,
    ) -> usize {
        let b = batch.len();
        let from_demos = match &self.demos {
            Some(demos) if !demos.is_empty() => {
                if self.replay.is_empty() {
                    b
                } else {
                    (self.guide.demo_ratio_at(env_steps) * b as f64).round() as usize
                }
            }
            _ => 0,
        };
        if let Some(demos) = self.demos.as_ref().filter(|_| from_demos > 0) {
            demos.sample_rows(rng, batch, 0..from_demos, true);
        }
        self.own_rows = from_demos..b;
        if from_demos < b {
            match &self.prioritized {
                Some(p) => p.sample_rows(
                    &self.replay,
                    rng,
                    batch,
                    from_demos..b,
                    self.schedule.beta_at(env_steps),
                    &mut self.slots,
                ),
                None => self.replay.sample_rows(rng, batch, from_demos..b, false),
            }
        }
        from_demos
    }

    /// Sets the priority of each replay row of the last batch from its TD
    /// error (`td_errors`, one per row), under prioritized replay.
    pub(crate) fn feedback(&mut self, td_errors: &[f32]) {
        if let Some(p) = &mut self.prioritized {
            for row in self.own_rows.clone() {
                p.update(self.slots[row], td_errors[row]);
            }
        }
    }
}
