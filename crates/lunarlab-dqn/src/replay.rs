//! Experience replay: a fixed-capacity ring of raw transitions, each
//! holding one step's reward or an n-step return (`steps` rewards summed,
//! the bootstrap discounted by `gamma^steps`).
//!
//! Rewards are stored as the environment gave them, unshaped: the heuristic
//! is applied when a batch is sampled, with the weight of that moment, so
//! its bias fades from old transitions too (the paper applies `h` "in the
//! step of calculating target q-value").

use lunarlab_env::Observation;
use lunarlab_rng::Generator;

/// One transition `(x, a, r, x', terminated)`, or an n-step one
/// `(x_t, a_t, sum_k gamma^k r_{t+k}, x_{t+steps}, terminated)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The state the action was taken in.
    pub obs: Observation,
    /// The discrete action taken (0..=3).
    pub action: u8,
    /// The environment's reward, unshaped (for `steps > 1`, the discounted
    /// sum of `steps` rewards).
    pub reward: f32,
    /// The state reached (`steps` steps after `obs`).
    pub next_obs: Observation,
    /// `next_obs` is terminal (crash, out of bounds, rest). A time-limit
    /// truncation is not terminal and is stored as `false`.
    pub terminated: bool,
    /// Rewards summed in `reward` (1 for a one-step transition); the
    /// target bootstraps from `next_obs` with `gamma^steps`.
    pub steps: u8,
}

/// A ring buffer of transitions, stored column by column.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    len: usize,
    /// Where the next transition is written.
    next: usize,
    pub(crate) obs: Vec<f32>,
    pub(crate) next_obs: Vec<f32>,
    pub(crate) actions: Vec<u8>,
    pub(crate) rewards: Vec<f32>,
    pub(crate) terminated: Vec<u8>,
    pub(crate) steps: Vec<u8>,
}

/// A sampled batch, gathered into contiguous rows for the network.
#[derive(Debug, Clone)]
pub struct Batch {
    /// `size x 8` observations.
    pub obs: Vec<f32>,
    /// `size x 8` next observations.
    pub next_obs: Vec<f32>,
    /// Actions.
    pub actions: Vec<u8>,
    /// Unshaped rewards.
    pub rewards: Vec<f32>,
    /// 1.0 where the next state is terminal, else 0.0.
    pub terminated: Vec<f32>,
    /// Rewards summed in each row's reward (the bootstrap's power of gamma).
    pub steps: Vec<u8>,
    /// Importance-sampling weight of each row's TD loss (1 unless replay
    /// is prioritized).
    pub weights: Vec<f32>,
    /// Whether each row is a demonstration (the large-margin loss applies).
    pub demo: Vec<bool>,
}

impl Batch {
    /// Buffers for `size` transitions.
    pub fn with_size(size: usize) -> Batch {
        Batch {
            obs: vec![0.0; size * 8],
            next_obs: vec![0.0; size * 8],
            actions: vec![0; size],
            rewards: vec![0.0; size],
            terminated: vec![0.0; size],
            steps: vec![1; size],
            weights: vec![1.0; size],
            demo: vec![false; size],
        }
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the batch holds no transition.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Observation `i`.
    pub fn obs(&self, i: usize) -> Observation {
        row(&self.obs, i)
    }

    /// Next observation `i`.
    pub fn next_obs(&self, i: usize) -> Observation {
        row(&self.next_obs, i)
    }
}

fn row(data: &[f32], i: usize) -> Observation {
    data[i * 8..i * 8 + 8].try_into().expect("8 columns")
}

impl ReplayBuffer {
    /// An empty buffer holding at most `capacity` transitions.
    pub fn new(capacity: usize) -> ReplayBuffer {
        assert!(capacity > 0, "replay capacity must be positive");
        ReplayBuffer {
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * 8],
            next_obs: vec![0.0; capacity * 8],
            actions: vec![0; capacity],
            rewards: vec![0.0; capacity],
            terminated: vec![0; capacity],
            steps: vec![1; capacity],
        }
    }

    /// Maximum number of transitions kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Transitions held now.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing has been stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Index the next [`ReplayBuffer::push`] writes to.
    pub fn write_index(&self) -> usize {
        self.next
    }

    /// Stores a transition, overwriting the oldest once full.
    pub fn push(&mut self, t: &Transition) {
        let i = self.next;
        self.obs[i * 8..i * 8 + 8].copy_from_slice(&t.obs);
        self.next_obs[i * 8..i * 8 + 8].copy_from_slice(&t.next_obs);
        self.actions[i] = t.action;
        self.rewards[i] = t.reward;
        self.terminated[i] = u8::from(t.terminated);
        self.steps[i] = t.steps;
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// The transition at slot `i` (0 ≤ i < len).
    pub fn get(&self, i: usize) -> Transition {
        assert!(i < self.len, "slot {i} of {} filled", self.len);
        Transition {
            obs: row(&self.obs, i),
            action: self.actions[i],
            reward: self.rewards[i],
            next_obs: row(&self.next_obs, i),
            terminated: self.terminated[i] != 0,
            steps: self.steps[i],
        }
    }

    /// Fills `batch` with `batch.len()` transitions drawn uniformly, with
    /// replacement, from the filled slots (one `rng.integers` draw each).
    pub fn sample(&self, rng: &mut Generator, batch: &mut Batch) {
        self.sample_rows(rng, batch, 0..batch.len(), false);
    }

    /// Fills rows `rows` of `batch` uniformly, as [`ReplayBuffer::sample`]
    /// does, marking them as demonstrations or not; their weights are 1.
    pub fn sample_rows(
        &self,
        rng: &mut Generator,
        batch: &mut Batch,
        rows: std::ops::Range<usize>,
        demo: bool,
    ) {
        assert!(!self.is_empty(), "sampling from an empty replay buffer");
        for k in rows {
            let i = rng.integers(0, self.len as i64) as usize;
            self.copy_row(i, batch, k);
            batch.weights[k] = 1.0;
            batch.demo[k] = demo;
        }
    }

    /// Copies slot `i` into row `k` of `batch`.
    pub(crate) fn copy_row(&self, i: usize, batch: &mut Batch, k: usize) {
        batch.obs[k * 8..k * 8 + 8].copy_from_slice(&self.obs[i * 8..i * 8 + 8]);
        batch.next_obs[k * 8..k * 8 + 8].copy_from_slice(&self.next_obs[i * 8..i * 8 + 8]);
        batch.actions[k] = self.actions[i];
        batch.rewards[k] = self.rewards[i];
        batch.terminated[k] = f32::from(self.terminated[i]);
        batch.steps[k] = self.steps[i];
    }

    /// Rebuilds a buffer from its parts (used by checkpoints); `None` if the
    /// parts are inconsistent.
    pub(crate) fn from_parts(
        capacity: usize,
        len: usize,
        next: usize,
        parts: ReplayParts,
    ) -> Option<ReplayBuffer> {
        let ok = capacity > 0
            && len <= capacity
            && next < capacity
            && (len == capacity || next == len)
            && parts.obs.len() == capacity * 8
            && parts.next_obs.len() == capacity * 8
            && parts.actions.len() == capacity
            && parts.rewards.len() == capacity
            && parts.terminated.len() == capacity
            && parts.steps.len() == capacity;
        ok.then_some(ReplayBuffer {
            capacity,
            len,
            next,
            obs: parts.obs,
            next_obs: parts.next_obs,
            actions: parts.actions,
            rewards: parts.rewards,
            terminated: parts.terminated,
            steps: parts.steps,
        })
    }
}

/// The columns of a [`ReplayBuffer`], as stored in a checkpoint.
pub(crate) struct ReplayParts {
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub actions: Vec<u8>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<u8>,
    pub steps: Vec<u8>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn transition(k: u32) -> Transition {
        let v = k as f32;
        Transition {
            obs: [v; 8],
            action: (k % 4) as u8,
            reward: -v,
            next_obs: [v + 0.5; 8],
            terminated: k.is_multiple_of(3),
            steps: 1,
        }
    }

    #[test]
    fn wraps_around_overwriting_the_oldest() {
        let mut buf = ReplayBuffer::new(3);
        for k in 0..5 {
            buf.push(&transition(k));
        }
        assert_eq!(buf.len(), 3);
        assert_eq!(buf.write_index(), 2);
        // Slots: 0 <- t3, 1 <- t4, 2 <- t2.
        assert_eq!(buf.get(0), transition(3));
        assert_eq!(buf.get(1), transition(4));
        assert_eq!(buf.get(2), transition(2));
    }

    #[test]
    fn samples_only_filled_slots_uniformly() {
        let mut buf = ReplayBuffer::new(10);
        for k in 0..4 {
            buf.push(&transition(k));
        }
        let mut rng = Generator::from_seed(1);
        let mut batch = Batch::with_size(4000);
        buf.sample(&mut rng, &mut batch);
        let mut counts = [0usize; 4];
        for i in 0..batch.len() {
            let k = batch.obs(i)[0] as usize;
            assert!(k < 4, "sampled an empty slot");
            counts[k] += 1;
            // Columns stay together.
            assert_eq!(batch.next_obs(i)[3], k as f32 + 0.5);
            assert_eq!(batch.rewards[i], -(k as f32));
            assert_eq!(batch.actions[i], (k % 4) as u8);
            assert_eq!(
                batch.terminated[i],
                if k.is_multiple_of(3) { 1.0 } else { 0.0 }
            );
        }
        for c in counts {
            assert!((850..1150).contains(&c), "counts {counts:?}");
        }
    }

    #[test]
    fn same_seed_same_sample() {
        let mut buf = ReplayBuffer::new(50);
        for k in 0..50 {
            buf.push(&transition(k));
        }
        let (mut a, mut b) = (Batch::with_size(64), Batch::with_size(64));
        buf.sample(&mut Generator::from_seed(7), &mut a);
        buf.sample(&mut Generator::from_seed(7), &mut b);
        assert_eq!(a.obs, b.obs);
    }
}
