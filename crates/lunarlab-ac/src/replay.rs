//! The replay buffer of continuous transitions (a ring of columns), and the
//! minibatch an update reads.

use lunarlab_rng::Generator;

use crate::{ACTION_DIM, OBS_DIM};

/// One transition `(s, a, r, s', terminated)`. A time-limit truncation is
/// not a termination: its target still bootstraps from `s'` (SB3's
/// `handle_timeout_termination`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The observation acted on.
    pub obs: [f32; OBS_DIM],
    /// The action taken, in [-1, 1]^2.
    pub action: [f32; ACTION_DIM],
    /// The environment's reward.
    pub reward: f32,
    /// The next observation.
    pub next_obs: [f32; OBS_DIM],
    /// Whether the episode ended at `next_obs` (crash, landing, out of bounds).
    pub terminated: bool,
}

/// A ring buffer of transitions, one column per field, so a checkpoint
/// writes each as one tensor.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    len: usize,
    next: usize,
    pub(crate) obs: Vec<f32>,
    pub(crate) actions: Vec<f32>,
    pub(crate) rewards: Vec<f32>,
    pub(crate) next_obs: Vec<f32>,
    pub(crate) terminated: Vec<f32>,
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` transitions (memory is taken as it fills).
    pub fn new(capacity: usize) -> ReplayBuffer {
        ReplayBuffer {
            capacity,
            len: 0,
            next: 0,
            obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            next_obs: Vec::new(),
            terminated: Vec::new(),
        }
    }

    /// A buffer restored from its columns, `len` filled and `next` the slot
    /// written next; `None` if the columns do not fit.
    pub(crate) fn from_parts(
        capacity: usize,
        len: usize,
        next: usize,
        columns: [Vec<f32>; 5],
    ) -> Option<ReplayBuffer> {
        let [obs, actions, rewards, next_obs, terminated] = columns;
        let fits = len <= capacity
            && next < capacity.max(1)
            && (len == capacity || next == len)
            && obs.len() == len * OBS_DIM
            && next_obs.len() == len * OBS_DIM
            && actions.len() == len * ACTION_DIM
            && rewards.len() == len
            && terminated.len() == len;
        fits.then_some(ReplayBuffer {
            capacity,
            len,
            next,
            obs,
            actions,
            rewards,
            next_obs,
            terminated,
        })
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The slot written next.
    pub(crate) fn next_slot(&self) -> usize {
        self.next
    }

    /// Stores a transition, over the oldest one when full.
    pub fn push(&mut self, t: &Transition) {
        let terminated = if t.terminated { 1.0 } else { 0.0 };
        if self.len < self.capacity {
            self.obs.extend_from_slice(&t.obs);
            self.actions.extend_from_slice(&t.action);
            self.rewards.push(t.reward);
            self.next_obs.extend_from_slice(&t.next_obs);
            self.terminated.push(terminated);
            self.len += 1;
        } else {
            let i = self.next;
            self.obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(&t.obs);
            self.actions[i * ACTION_DIM..(i + 1) * ACTION_DIM].copy_from_slice(&t.action);
            self.rewards[i] = t.reward;
            self.next_obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(&t.next_obs);
            self.terminated[i] = terminated;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Copies `rows` uniformly drawn transitions into `batch` from row
    /// `start` on (one draw from `rng` per row).
    pub(crate) fn sample_into(
        &self,
        rng: &mut Generator,
        batch: &mut Batch,
        start: usize,
        rows: usize,
    ) {
        for row in start..start + rows {
            let i = rng.integers(0, self.len as i64) as usize;
            batch.copy_row(row, self, i);
        }
    }
}

/// A minibatch, row-major: the critic's input `[s, a]` (10 columns) as one
/// matrix, so the critics read it without a copy.
#[derive(Debug, Clone)]
pub struct Batch {
    size: usize,
    /// `[s, a]` rows.
    pub obs_actions: Vec<f32>,
    /// `s` rows (the actor's input).
    pub obs: Vec<f32>,
    /// `s'` rows.
    pub next_obs: Vec<f32>,
    /// Rewards (shaped, when the heuristic is on).
    pub rewards: Vec<f32>,
    /// 1 where `s'` ended the episode.
    pub terminated: Vec<f32>,
    /// Rows `0..demos` came from the demonstrations.
    pub demos: usize,
}

impl Batch {
    /// A batch of `size` rows.
    pub fn with_size(size: usize) -> Batch {
        Batch {
            size,
            obs_actions: vec![0.0; size * (OBS_DIM + ACTION_DIM)],
            obs: vec![0.0; size * OBS_DIM],
            next_obs: vec![0.0; size * OBS_DIM],
            rewards: vec![0.0; size],
            terminated: vec![0.0; size],
            demos: 0,
        }
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.size
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.size == 0
    }

    /// The action of row `row`.
    pub fn action(&self, row: usize) -> &[f32] {
        let w = OBS_DIM + ACTION_DIM;
        &self.obs_actions[row * w + OBS_DIM..(row + 1) * w]
    }

    fn copy_row(&mut self, row: usize, from: &ReplayBuffer, i: usize) {
        let w = OBS_DIM + ACTION_DIM;
        let obs = &from.obs[i * OBS_DIM..(i + 1) * OBS_DIM];
        self.obs_actions[row * w..row * w + OBS_DIM].copy_from_slice(obs);
        self.obs_actions[row * w + OBS_DIM..(row + 1) * w]
            .copy_from_slice(&from.actions[i * ACTION_DIM..(i + 1) * ACTION_DIM]);
        self.obs[row * OBS_DIM..(row + 1) * OBS_DIM].copy_from_slice(obs);
        self.next_obs[row * OBS_DIM..(row + 1) * OBS_DIM]
            .copy_from_slice(&from.next_obs[i * OBS_DIM..(i + 1) * OBS_DIM]);
        self.rewards[row] = from.rewards[i];
        self.terminated[row] = from.terminated[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn transition(k: f32) -> Transition {
        Transition {
            obs: [k; OBS_DIM],
            action: [k, -k],
            reward: k,
            next_obs: [k + 0.5; OBS_DIM],
            terminated: k > 2.0,
        }
    }

    #[test]
    fn ring_overwrites_the_oldest_and_batches_keep_columns_together() {
        let mut replay = ReplayBuffer::new(3);
        for k in 0..5 {
            replay.push(&transition(k as f32));
        }
        assert_eq!(replay.len(), 3);
        assert_eq!(replay.rewards, [3.0, 4.0, 2.0]);
        let mut batch = Batch::with_size(8);
        replay.sample_into(&mut Generator::from_seed(0), &mut batch, 0, 8);
        for row in 0..8 {
            let k = batch.rewards[row];
            assert_eq!(batch.action(row), [k, -k]);
            assert_eq!(batch.obs[row * OBS_DIM], k);
            assert_eq!(batch.next_obs[row * OBS_DIM], k + 0.5);
            assert_eq!(batch.terminated[row], f32::from(u8::from(k > 2.0)));
        }
    }
}
