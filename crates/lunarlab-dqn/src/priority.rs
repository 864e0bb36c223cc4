//! Proportional prioritized replay (Schaul et al., ICLR 2016): a sum tree
//! over the replay buffer's slots, stratified sampling, importance weights.
//!
//! Slot `i` is drawn with probability `P(i) = p_i / sum_j p_j`, where
//! `p_i = (|delta_i| + epsilon)^alpha` after the slot's last update and
//! `max_j p_j` of all priorities seen so far when it is new (so each new
//! transition is replayed at least once soon). The TD loss of a drawn row
//! is weighted by `w_i = (N P(i))^-beta / max_batch w`, with `beta`
//! annealed to 1 over training, which removes the bias of non-uniform
//! sampling by the end.
//!
//! Every inner node is recomputed as `left + right` from its children, never
//! updated by adding a difference, so the tree is a pure function of its
//! leaves: a checkpoint stores the leaves and a resumed run rebuilds the
//! same tree, bit for bit.

use lunarlab_rng::Generator;

use crate::replay::{Batch, ReplayBuffer};

/// Priorities of the replay buffer's slots, in a sum tree.
#[derive(Debug, Clone, PartialEq)]
pub struct SumTree {
    /// Leaves start at `leaves`; node `n`'s children are `2n` and `2n + 1`;
    /// node 1 is the root (node 0 is unused).
    nodes: Vec<f64>,
    leaves: usize,
    capacity: usize,
}

impl SumTree {
    /// A tree of `capacity` slots, all of priority 0.
    pub fn new(capacity: usize) -> SumTree {
        let leaves = capacity.next_power_of_two().max(1);
        SumTree {
            nodes: vec![0.0; 2 * leaves],
            leaves,
            capacity,
        }
    }

    /// Slots.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The sum of every priority.
    pub fn total(&self) -> f64 {
        self.nodes[1]
    }

    /// Slot `i`'s priority.
    pub fn get(&self, i: usize) -> f64 {
        self.nodes[self.leaves + i]
    }

    /// Every slot's priority, in slot order (what a checkpoint stores).
    pub fn priorities(&self) -> &[f64] {
        &self.nodes[self.leaves..self.leaves + self.capacity]
    }

    /// Sets slot `i`'s priority and recomputes its ancestors.
    pub fn set(&mut self, i: usize, priority: f64) {
        assert!(i < self.capacity, "slot {i} of {}", self.capacity);
        let mut n = self.leaves + i;
        self.nodes[n] = priority;
        while n > 1 {
            n /= 2;
            self.nodes[n] = self.nodes[2 * n] + self.nodes[2 * n + 1];
        }
    }

    /// A tree holding these priorities, built as [`SumTree::set`] would
    /// leave it.
    pub fn from_priorities(priorities: &[f64]) -> SumTree {
        let mut tree = SumTree::new(priorities.len());
        let leaves = tree.leaves;
        tree.nodes[leaves..leaves + priorities.len()].copy_from_slice(priorities);
        for n in (1..leaves).rev() {
            tree.nodes[n] = tree.nodes[2 * n] + tree.nodes[2 * n + 1];
        }
        tree
    }

    /// The slot whose priority interval holds `mass` (in `[0, total)`):
    /// the first slot whose running sum of priorities exceeds it, capped at
    /// the last slot with a positive priority (for `mass` rounding up to the total).
    pub fn find(&self, mass: f64) -> usize {
        let mut n = 1;
        let mut mass = mass;
        while n < self.leaves {
            let left = self.nodes[2 * n];
            if mass < left || self.nodes[2 * n + 1] <= 0.0 {
                n *= 2;
            } else {
                mass -= left;
                n = 2 * n + 1;
            }
        }
        (n - self.leaves).min(self.capacity - 1)
    }
}

/// Prioritized sampling over a [`ReplayBuffer`]: its [`SumTree`], the
/// exponents, and the largest priority so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Prioritized {
    pub(crate) tree: SumTree,
    /// `max_j p_j` so far (already raised to alpha), given to new slots.
    pub(crate) max_priority: f64,
    alpha: f64,
    epsilon: f64,
}

impl Prioritized {
    /// Priorities for a buffer of `capacity` slots, with exponent `alpha`
    /// and `epsilon` added to every `|delta|`.
    pub fn new(capacity: usize, alpha: f64, epsilon: f64) -> Prioritized {
        Prioritized {
            tree: SumTree::new(capacity),
            max_priority: 1.0,
            alpha,
            epsilon,
        }
    }

    /// The sum tree.
    pub fn tree(&self) -> &SumTree {
        &self.tree
    }

    /// Gives slot `i` (just written) the largest priority so far.
    pub fn on_push(&mut self, i: usize) {
        self.tree.set(i, self.max_priority);
    }

    /// Sets slot `i`'s priority from its new TD error.
    pub fn update(&mut self, i: usize, td_error: f32) {
        let p = (f64::from(td_error.abs()) + self.epsilon).powf(self.alpha);
        self.max_priority = self.max_priority.max(p);
        self.tree.set(i, p);
    }

    /// Fills rows `rows` of `batch` from `replay`, stratified: the total
    /// mass is cut into one segment per row and each row drawn uniformly in
    /// its segment (one `rng.random` draw each). Writes each row's slot to
    /// `slots` and its importance weight `(N P(i))^-beta`, divided by the
    /// largest in these rows, to `batch.weights`.
    pub fn sample_rows(
        &self,
        replay: &ReplayBuffer,
        rng: &mut Generator,
        batch: &mut Batch,
        rows: std::ops::Range<usize>,
        beta: f64,
        slots: &mut [usize],
    ) {
        assert!(!replay.is_empty(), "sampling from an empty replay buffer");
        let total = self.tree.total();
        let count = rows.len();
        let segment = total / count as f64;
        let n = replay.len() as f64;
        let mut largest = 0.0f64;
        for (j, k) in rows.clone().enumerate() {
            let mass = (j as f64 + rng.random()) * segment;
            let i = self.tree.find(mass).min(replay.len() - 1);
            replay.copy_row(i, batch, k);
            batch.demo[k] = false;
            slots[k] = i;
            let p = self.tree.get(i) / total;
            let w = (n * p).powf(-beta);
            largest = largest.max(w);
            batch.weights[k] = w as f32;
        }
        for k in rows {
            batch.weights[k] = (f64::from(batch.weights[k]) / largest) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Transition;

    #[test]
    fn sums_and_finds_by_hand() {
        let mut tree = SumTree::new(5);
        for (i, p) in [1.0, 2.0, 0.0, 4.0, 3.0].into_iter().enumerate() {
            tree.set(i, p);
        }
        assert_eq!(tree.total(), 10.0);
        // Running sums 1, 3, 3, 7, 10.
        assert_eq!(tree.find(0.0), 0);
        assert_eq!(tree.find(0.99), 0);
        assert_eq!(tree.find(1.0), 1);
        assert_eq!(tree.find(2.99), 1);
        assert_eq!(tree.find(3.0), 3, "slot 2 has priority 0");
        assert_eq!(tree.find(6.5), 3);
        assert_eq!(tree.find(7.0), 4);
        assert_eq!(tree.find(10.0), 4, "the total itself stays in range");
        tree.set(3, 0.5);
        assert_eq!(tree.total(), 6.5);
    }

    #[test]
    fn rebuilt_from_leaves_is_the_same_tree() {
        let mut tree = SumTree::new(37);
        let mut rng = Generator::from_seed(5);
        for _ in 0..500 {
            let i = rng.integers(0, 37) as usize;
            tree.set(i, rng.random() * 3.0);
        }
        assert_eq!(SumTree::from_priorities(tree.priorities()), tree);
    }

    fn buffer(n: usize) -> ReplayBuffer {
        let mut buf = ReplayBuffer::new(n);
        for k in 0..n {
            buf.push(&Transition {
                obs: [k as f32; 8],
                action: 0,
                reward: 0.0,
                next_obs: [0.0; 8],
                terminated: false,
                steps: 1,
            });
        }
        buf
    }

    #[test]
    fn samples_in_proportion_to_priority() {
        // Priorities 1, 2, 3, 4 (alpha 1, epsilon 0): frequencies 0.1 to 0.4.
        let replay = buffer(4);
        let mut per = Prioritized::new(4, 1.0, 0.0);
        for i in 0..4 {
            per.update(i, (i + 1) as f32);
        }
        let mut rng = Generator::from_seed(3);
        let mut batch = Batch::with_size(64);
        let mut slots = vec![0; 64];
        let mut counts = [0usize; 4];
        for _ in 0..500 {
            per.sample_rows(&replay, &mut rng, &mut batch, 0..64, 0.5, &mut slots);
            for k in 0..64 {
                assert_eq!(batch.obs(k)[0] as usize, slots[k], "row and slot agree");
                counts[slots[k]] += 1;
            }
        }
        let total = 500.0 * 64.0;
        for (i, &c) in counts.iter().enumerate() {
            let want = (i + 1) as f64 / 10.0;
            let got = c as f64 / total;
            // Stratified draws: far below the binomial sd (0.0027 at 0.4).
            assert!((got - want).abs() < 0.005, "slot {i}: {got} against {want}");
        }
    }

    #[test]
    fn importance_weights_by_hand() {
        // P = 0.1, 0.2, 0.3, 0.4 with N = 4 and beta = 1: w = 1 / (4 P),
        // divided by the largest among the rows drawn.
        let replay = buffer(4);
        let mut per = Prioritized::new(4, 1.0, 0.0);
        for i in 0..4 {
            per.update(i, (i + 1) as f32);
        }
        let mut rng = Generator::from_seed(8);
        let mut batch = Batch::with_size(4);
        let mut slots = vec![0; 4];
        for _ in 0..20 {
            per.sample_rows(&replay, &mut rng, &mut batch, 0..4, 1.0, &mut slots);
            let raw: Vec<f64> = slots
                .iter()
                .map(|&i| 1.0 / (4.0 * (i + 1) as f64 / 10.0))
                .collect();
            let largest = raw.iter().cloned().fold(0.0, f64::max);
            for (k, &w) in raw.iter().enumerate() {
                let want = (w / largest) as f32;
                assert!((batch.weights[k] - want).abs() < 1e-6, "{slots:?}");
            }
        }
    }

    #[test]
    fn new_slots_get_the_largest_priority_and_alpha_applies() {
        let mut per = Prioritized::new(3, 0.5, 0.0);
        per.update(0, 16.0);
        assert_eq!(per.tree.get(0), 4.0);
        per.on_push(1);
        assert_eq!(per.tree.get(1), 4.0);
        per.update(0, 1.0);
        assert_eq!(per.tree.get(0), 1.0);
        assert_eq!(per.max_priority, 4.0, "the largest so far, kept");
    }
}
