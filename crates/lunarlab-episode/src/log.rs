//! What every training loop shares: the seeds of its episodes, the row it
//! logs per episode, and the trailing mean of its returns.

use lunarlab_env::seeds::MAX_RUN_SEED;
use std::collections::VecDeque;

use lunarlab_rng::{Generator, Pcg64State, SeedSequence};
use serde::{Deserialize, Serialize};

use crate::EpisodeSummary;

/// The environment seeds of a run's training episodes: one draw of numpy's
/// `integers(0, 2^32)` per episode from child 1 of `SeedSequence(run_seed)`
/// (child 0 is the agent's own stream: initialisation, exploration,
/// replay sampling). Every trainer uses this one rule, so a run seed names
/// the same episodes whatever the agent, and they stay below the held-out
/// seeds (2^40 on). The stream's state goes into checkpoints, so a resumed
/// run plays exactly the episodes an uninterrupted one plays.
#[derive(Debug, Clone)]
pub struct EpisodeSeeds {
    rng: Generator,
}

impl EpisodeSeeds {
    /// The agent's stream and the episode seeds of run `run_seed`.
    ///
    /// # Panics
    /// If `run_seed` is not below [`MAX_RUN_SEED`]; callers check it first
    /// with an error that names where the seed came from.
    pub fn for_run(run_seed: u64) -> (Generator, EpisodeSeeds) {
        assert!(run_seed < MAX_RUN_SEED, "run seed {run_seed} >= 2^32");
        let mut children = SeedSequence::new(run_seed).spawn(2).into_iter();
        let mut next = || Generator::from_seed_sequence(&children.next().expect("two children"));
        let agent = next();
        let seeds = EpisodeSeeds { rng: next() };
        (agent, seeds)
    }

    /// The seed of the next training episode.
    pub fn next_seed(&mut self) -> u64 {
        self.rng.integers(0, 1 << 32) as u64
    }

    /// The stream's state, for a checkpoint.
    pub fn state(&self) -> Pcg64State {
        self.rng.state()
    }

    /// The stream from a checkpoint's state.
    pub fn from_state(state: Pcg64State) -> EpisodeSeeds {
        EpisodeSeeds {
            rng: Generator::from_state(state),
        }
    }
}

/// One training episode, the row of every training log (`episodes.csv`,
/// `episodes.jsonl`). Columns only one family has are `None` for the other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    /// Episode index, from 0.
    pub episode: u64,
    /// The environment seed the episode was reset with.
    pub seed: u64,
    /// The environment's return, unshaped.
    pub score: f64,
    /// The return with the heuristic's term at this episode's weight
    /// (equal to `score` when the heuristic is off; a DQN agent's replayed
    /// transitions are shaped again with later weights).
    pub shaped_return: f64,
    /// Steps.
    pub length: u32,
    /// Steps that fired an engine (the paper's fuel).
    pub fuel: u32,
    /// Reward of the last step.
    pub terminal_reward: f64,
    /// Exploration rate of the episode.
    pub epsilon: f64,
    /// Heuristic weight alpha_t of the episode (0 when off).
    pub heuristic_weight: f64,
    /// Learning rate of the episode (tabular alpha_t; DQN's Adam step size).
    pub learning_rate: f64,
    /// Environment steps so far, this episode included.
    pub env_steps: u64,
    /// DQN: mean loss of the episode's updates (`None` if none ran).
    pub loss: Option<f64>,
    /// DQN: mean `Q(x, a)` over the episode's update batches.
    pub mean_q: Option<f64>,
    /// DQN: gradient steps so far, this episode included.
    pub updates: Option<u64>,
    /// Tabular: steps whose greedy choice was a tie, broken by the tie rule.
    pub greedy_ties: Option<u32>,
    /// Tabular: tiles holding a value after the episode.
    pub tiles: Option<u64>,
}

/// What a trainer decides before an episode starts: its index and seed and
/// the schedules' values for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStart {
    /// Episode index, from 0.
    pub episode: u64,
    /// The environment seed it is reset with.
    pub seed: u64,
    /// Exploration rate.
    pub epsilon: f64,
    /// Heuristic weight alpha_t.
    pub heuristic_weight: f64,
    /// Learning rate.
    pub learning_rate: f64,
}

impl EpisodeLog {
    /// The columns every trainer fills: how the episode started, what it
    /// amounted to, the return learned from and the steps so far. The
    /// family-only columns are `None`, for the trainer to fill.
    pub fn new(
        start: EpisodeStart,
        summary: &EpisodeSummary,
        shaped_return: f64,
        env_steps: u64,
    ) -> EpisodeLog {
        EpisodeLog {
            episode: start.episode,
            seed: start.seed,
            score: summary.score,
            shaped_return,
            length: summary.length,
            fuel: summary.fuel,
            terminal_reward: summary.terminal_reward,
            epsilon: start.epsilon,
            heuristic_weight: start.heuristic_weight,
            learning_rate: start.learning_rate,
            env_steps,
            loss: None,
            mean_q: None,
            updates: None,
            greedy_ties: None,
            tiles: None,
        }
    }
}

/// The mean of the last `window` values pushed (of all of them while fewer
/// have come), summed front to back so the same values give the same bits.
#[derive(Debug, Clone)]
pub struct TrailingMean {
    window: usize,
    values: VecDeque<f64>,
}

impl TrailingMean {
    /// An empty mean over `window` values (at least 1).
    pub fn new(window: usize) -> TrailingMean {
        TrailingMean {
            window: window.max(1),
            values: VecDeque::with_capacity(window.max(1)),
        }
    }

    /// Adds a value, dropping the oldest once the window is full.
    pub fn push(&mut self, value: f64) {
        if self.values.len() == self.window {
            self.values.pop_front();
        }
        self.values.push_back(value);
    }

    /// The mean now (NaN before the first value).
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len() as f64
    }

    /// Whether `window` values have come.
    pub fn is_full(&self) -> bool {
        self.values.len() == self.window
    }

    /// Whether the window is full and its mean at least `threshold`.
    pub fn reached(&self, threshold: f64) -> bool {
        self.is_full() && self.mean() >= threshold
    }
}

/// Episodes (a count, from 1) and environment steps at the first episode
/// whose trailing `window`-episode mean of `log`'s scores reached
/// `threshold`.
pub fn first_reached(log: &[EpisodeLog], window: usize, threshold: f64) -> Option<(u64, u64)> {
    let mut mean = TrailingMean::new(window);
    log.iter().enumerate().find_map(|(i, row)| {
        mean.push(row.score);
        mean.reached(threshold)
            .then_some((i as u64 + 1, row.env_steps))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_trailing_mean_needs_a_full_window() {
        let mut mean = TrailingMean::new(3);
        for v in [1.0, 2.0] {
            mean.push(v);
        }
        assert!(!mean.is_full() && mean.mean() == 1.5 && !mean.reached(0.0));
        mean.push(6.0);
        mean.push(7.0);
        assert_eq!(mean.mean(), 5.0);
        assert!(mean.reached(5.0) && !mean.reached(5.1));
    }

    #[test]
    fn episode_seeds_resume_from_their_state() {
        let (_, mut seeds) = EpisodeSeeds::for_run(3);
        let first: Vec<u64> = (0..3).map(|_| seeds.next_seed()).collect();
        let mut resumed = EpisodeSeeds::from_state(seeds.state());
        let (_, mut again) = EpisodeSeeds::for_run(3);
        let replay: Vec<u64> = (0..3).map(|_| again.next_seed()).collect();
        assert_eq!(first, replay);
        assert_eq!(resumed.next_seed(), again.next_seed());
        assert!(first.iter().all(|&s| s < 1 << 32));
    }
}

/// The means of an episode's updates' loss and mean Q, for its log row
/// (the deep agents' `loss` and `mean_q`, both `None` without updates).
#[derive(Debug, Default, Clone, Copy)]
pub struct UpdateMeans {
    loss: f64,
    q: f64,
    count: u64,
}

impl UpdateMeans {
    /// Counts one update's loss and mean Q.
    pub fn add(&mut self, loss: f32, mean_q: f32) {
        self.loss += f64::from(loss);
        self.q += f64::from(mean_q);
        self.count += 1;
    }

    /// The mean loss, if any update ran.
    pub fn loss(&self) -> Option<f64> {
        (self.count > 0).then(|| self.loss / self.count as f64)
    }

    /// The mean of the updates' mean Q, if any ran.
    pub fn mean_q(&self) -> Option<f64> {
        (self.count > 0).then(|| self.q / self.count as f64)
    }
}
