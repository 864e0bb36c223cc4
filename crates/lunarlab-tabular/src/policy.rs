//! Epsilon-greedy action selection, exactly as the paper's equation, with a
//! documented tie rule; and the trained agent as an evaluation
//! [`Policy`].
//!
//! The paper's policy gives the greedy action `u*` probability
//! `1 - eps + eps / |U|` and every other action `eps / |U|`. We draw one
//! uniform number in `[0, 1)`; below `eps` the action is drawn uniformly
//! among all four (`integers(0, 4)`, so it may be `u*` itself), otherwise it
//! is `u*`. That is the paper's distribution exactly.
//!
//! `u*` is the argmax of the four values. Ties (most often: every value
//! still at its initial 0) go to the lowest action index by default, which
//! is action 0, "do nothing": the paper's explanation of its Monte Carlo
//! agent that never fires. [`TieBreak::Random`] draws uniformly among the
//! tied actions instead. Training logs count the steps with a tie so the
//! effect is visible.

use lunarlab_env::{Action, Observation, Policy, ACTIONS};
use lunarlab_rng::Generator;
use serde::{Deserialize, Serialize};

use crate::QFunction;

/// How argmax ties are broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TieBreak {
    /// The lowest tied action index (0 = noop wins every all-zero tie).
    #[default]
    Lowest,
    /// Uniformly among the tied actions, drawn from the agent's stream.
    Random,
}

/// The greedy action of `values` and whether the maximum was tied.
///
/// Values compare exactly (`==`): a tie is a true tie, as with zero
/// initialisation. With [`TieBreak::Random`] one draw from `rng` is made
/// when, and only when, there is a tie.
pub fn greedy(values: &[f64; ACTIONS], tie_break: TieBreak, rng: &mut Generator) -> (usize, bool) {
    let best = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut tied = [0usize; ACTIONS];
    let mut n = 0;
    for (u, v) in values.iter().enumerate() {
        if *v == best {
            tied[n] = u;
            n += 1;
        }
    }
    match (n, tie_break) {
        (0, _) => (0, false),
        (1, _) => (tied[0], false),
        (_, TieBreak::Lowest) => (tied[0], true),
        (_, TieBreak::Random) => (tied[rng.integers(0, n as i64) as usize], true),
    }
}

/// One epsilon-greedy draw: the action and whether the greedy choice among
/// `values` was a tie (counted whether or not the step explored).
pub fn epsilon_greedy(
    values: &[f64; ACTIONS],
    epsilon: f64,
    tie_break: TieBreak,
    rng: &mut Generator,
) -> (usize, bool) {
    let explore = rng.random() < epsilon;
    let (best, tied) = greedy(values, tie_break, rng);
    if explore {
        (rng.integers(0, ACTIONS as i64) as usize, tied)
    } else {
        (best, tied)
    }
}

/// A trained Q-function acting epsilon-greedily with its own random stream:
/// what the evaluation plays (the paper's epsilon table sets `epsilon`).
pub struct AgentPolicy<'a, Q: QFunction + ?Sized> {
    q: &'a Q,
    epsilon: f64,
    tie_break: TieBreak,
    rng: Generator,
    ties: u64,
}

impl<'a, Q: QFunction + ?Sized> AgentPolicy<'a, Q> {
    /// Acts on `q` with probability `epsilon` of a uniform action, drawing
    /// from a stream seeded with `seed`.
    pub fn new(q: &'a Q, epsilon: f64, tie_break: TieBreak, seed: u64) -> AgentPolicy<'a, Q> {
        AgentPolicy {
            q,
            epsilon,
            tie_break,
            rng: Generator::from_seed(seed),
            ties: 0,
        }
    }

    /// Steps so far whose greedy choice was a tie.
    pub fn ties(&self) -> u64 {
        self.ties
    }
}

impl<Q: QFunction + ?Sized> Policy for AgentPolicy<'_, Q> {
    fn act(&mut self, obs: &Observation) -> Action {
        let values = self.q.values(obs);
        let (action, tied) = epsilon_greedy(&values, self.epsilon, self.tie_break, &mut self.rng);
        self.ties += u64::from(tied);
        Action::Discrete(action as u8)
    }
}
