//! A small stochastic chain with a known optimal Q, behind the same
//! `lunarlab_env::Env` trait as Lunar Lander, for tests of the algorithms;
//! and [`train`], the tests' training loop.

#![allow(dead_code)]

use lunarlab_env::{Action, Env, EnvError, Observation, Step, ACTIONS};
use lunarlab_episode::EpisodeLog;
use lunarlab_rng::Generator;
use lunarlab_tabular::TabularLearner;

/// Positions 0..=GOAL on a line; GOAL is terminal.
pub const GOAL: usize = 5;
/// Probability that a move fails and the walker stays put.
pub const SLIP: f64 = 0.2;
/// Reward of every step that does not reach the goal.
pub const STEP_REWARD: f64 = -0.1;
/// Reward of the step that reaches the goal.
pub const GOAL_REWARD: f64 = 1.0;
/// Episodes are truncated after this many steps.
pub const MAX_STEPS: u32 = 100;

/// Where action `action` takes the walker from `position` when it does not
/// slip: 0 stays, 1 goes left, 2 right, 3 jumps two to the right.
pub fn intended(position: usize, action: usize) -> usize {
    match action {
        0 => position,
        1 => position.saturating_sub(1),
        2 => (position + 1).min(GOAL),
        _ => (position + 2).min(GOAL),
    }
}

/// The chain: starts at a uniformly drawn non-goal position; the position is
/// the observation's first component, the rest are 0.
pub struct Chain {
    rng: Generator,
    position: usize,
    steps: u32,
}

impl Chain {
    pub fn new() -> Chain {
        Chain {
            rng: Generator::from_seed(0),
            position: 0,
            steps: 0,
        }
    }
}

pub fn observation(position: usize) -> Observation {
    [position as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
}

impl Env for Chain {
    /// Seeds the chain's stream with `seed`, or (`None`) continues it.
    fn reset(&mut self, seed: Option<u64>) -> Observation {
        if let Some(seed) = seed {
            self.rng = Generator::from_seed(seed);
        }
        self.position = self.rng.integers(0, GOAL as i64) as usize;
        self.steps = 0;
        observation(self.position)
    }

    fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        let action = match action {
            Action::Discrete(a) if usize::from(a) < ACTIONS => usize::from(a),
            Action::Discrete(a) => return Err(EnvError::DiscreteActionOutOfRange(i64::from(a))),
            Action::Continuous(_) => {
                return Err(EnvError::WrongActionKind {
                    expected: "discrete",
                    got: "continuous",
                })
            }
        };
        if self.rng.random() >= SLIP {
            self.position = intended(self.position, action);
        }
        self.steps += 1;
        let terminated = self.position == GOAL;
        Ok(Step {
            obs: observation(self.position),
            reward: if terminated { GOAL_REWARD } else { STEP_REWARD },
            terminated,
            truncated: !terminated && self.steps >= MAX_STEPS,
            termination: None,
            main_power: 0.0,
            side_power: 0.0,
        })
    }
}

/// The fixed point of `Q(s, a) = E[r + gamma * V(s')]` with `V(s') =
/// (1 - eps) * max Q(s', .) + eps * mean Q(s', .)` (`V = 0` at the goal):
/// the optimal Q for `eps = 0` (what Q-learning learns), the optimal
/// epsilon-greedy policy's Q otherwise (what SARSA and Monte Carlo control
/// learn with a fixed epsilon). Solved by value iteration to 1e-12.
pub fn known_q(gamma: f64, epsilon: f64) -> [[f64; ACTIONS]; GOAL] {
    known_q_with(gamma, epsilon, |_, next| {
        if next == GOAL {
            GOAL_REWARD
        } else {
            STEP_REWARD
        }
    })
}

/// [`known_q`] for a chain whose reward for a move from `s` to `s'` is
/// `reward(s, s')` (a shaped chain).
pub fn known_q_with(
    gamma: f64,
    epsilon: f64,
    reward: impl Fn(usize, usize) -> f64,
) -> [[f64; ACTIONS]; GOAL] {
    let mut q = [[0.0; ACTIONS]; GOAL];
    loop {
        let value = |q: &[[f64; ACTIONS]; GOAL], s: usize| -> f64 {
            if s == GOAL {
                return 0.0;
            }
            let max = q[s].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mean = q[s].iter().sum::<f64>() / ACTIONS as f64;
            (1.0 - epsilon) * max + epsilon * mean
        };
        let mut next = [[0.0; ACTIONS]; GOAL];
        let mut change: f64 = 0.0;
        for s in 0..GOAL {
            for a in 0..ACTIONS {
                let moved = intended(s, a);
                next[s][a] = (1.0 - SLIP) * (reward(s, moved) + gamma * value(&q, moved))
                    + SLIP * (reward(s, s) + gamma * value(&q, s));
                change = change.max((next[s][a] - q[s][a]).abs());
            }
        }
        q = next;
        if change < 1e-12 {
            return q;
        }
    }
}

/// Trains until `trainer.episodes_done()` reaches `episodes` or the
/// configuration's budget (`config.episodes`), whichever comes first, and
/// returns the log rows of the episodes it played.
pub fn train<E: Env>(trainer: &mut TabularLearner<E>, episodes: u64) -> Vec<EpisodeLog> {
    let target = episodes.min(trainer.config().episodes);
    let mut rows = Vec::new();
    while trainer.episodes_done() < target {
        rows.push(trainer.train_episode().unwrap());
    }
    rows
}

/// Trains to the configuration's budget: [`train`] without a count.
pub fn train_all<E: Env>(trainer: &mut TabularLearner<E>) -> Vec<EpisodeLog> {
    train(trainer, u64::MAX)
}
