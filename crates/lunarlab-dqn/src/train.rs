//! [`Trainer`]: the training loop of the paper's Algorithms 1-3, one loop
//! for every target rule, read top to bottom in [`Trainer::run_episode`].

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use lunarlab_env::{Action, LunarLander, LunarLanderConfig};
use lunarlab_eval::{EpisodeTracker, EVAL_SEED_BASE};
use lunarlab_rng::{Generator, SeedSequence};
use lunarlab_shaping::Shaping;
use serde::{Deserialize, Serialize};

use crate::agent::DqnAgent;
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::{DqnConfig, DqnError};

/// Run seeds must be below this (2^20), so every training episode seed,
/// `run_seed * 2^20 + episode`, stays below 2^40 = [`EVAL_SEED_BASE`].
pub const MAX_RUN_SEED: u64 = 1 << 20;

/// The environment seed of training episode `episode` of run `run_seed`:
/// `run_seed * 2^20 + episode`, always below [`EVAL_SEED_BASE`], so training
/// never plays an evaluation episode.
///
/// Each episode is reseeded (rather than seeding once and continuing the
/// stream) because `LunarLander` does not expose its random state, and a
/// resumed run must replay exactly the episodes an uninterrupted one plays.
pub fn train_env_seed(run_seed: u64, episode: u64) -> u64 {
    debug_assert!(run_seed < MAX_RUN_SEED && episode < (1 << 20));
    let seed = run_seed * (1 << 20) + episode;
    debug_assert!(seed < EVAL_SEED_BASE);
    seed
}

/// One line of the training log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    /// Episode index, 0-based.
    pub episode: u64,
    /// Return: sum of the environment's (unshaped) rewards.
    pub score: f64,
    /// Steps in the episode.
    pub length: u32,
    /// Steps that fired an engine.
    pub fuel: u32,
    /// Reward of the last step.
    pub terminal_reward: f64,
    /// Exploration rate used.
    pub epsilon: f64,
    /// Heuristic weight alpha_t used (0 when off).
    pub heuristic_weight: f64,
    /// Mean loss of the episode's updates (`None` if none ran).
    pub loss: Option<f64>,
    /// Mean `Q(x, a)` over the episode's update batches.
    pub mean_q: Option<f64>,
    /// Updates so far, this episode included.
    pub updates: u64,
    /// Environment steps so far, this episode included.
    pub env_steps: u64,
    /// Mean score of the last `solve_window` episodes (fewer at the start).
    pub mean_score_window: f64,
    /// Wall-clock environment steps per second in this episode (training
    /// included); the only field that differs between identical runs.
    pub steps_per_second: f64,
}

impl EpisodeLog {
    /// The CSV header matching [`EpisodeLog::csv_row`].
    pub const CSV_HEADER: &'static str = "episode,score,length,fuel,terminal_reward,epsilon,heuristic_weight,loss,mean_q,updates,env_steps,mean_score_window,steps_per_second";

    /// The log line as CSV (empty fields for a missing loss or mean Q).
    pub fn csv_row(&self) -> String {
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.1}",
            self.episode,
            self.score,
            self.length,
            self.fuel,
            self.terminal_reward,
            self.epsilon,
            self.heuristic_weight,
            opt(self.loss),
            opt(self.mean_q),
            self.updates,
            self.env_steps,
            self.mean_score_window,
            self.steps_per_second
        )
    }
}

/// When the training mean first reached the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Solved {
    /// Episodes completed at that point.
    pub episodes: u64,
    /// Environment steps taken at that point.
    pub env_steps: u64,
}

/// Where and how often [`Trainer::train`] writes checkpoints.
#[derive(Debug, Clone)]
pub struct CheckpointPlan<'a> {
    /// The checkpoint file (replaced atomically each time).
    pub path: &'a Path,
    /// Write one every this many episodes (and at the end).
    pub every: u64,
}

/// A DQN training run: environment, agent, replay buffer and random stream.
pub struct Trainer {
    pub(crate) config: DqnConfig,
    pub(crate) seed: u64,
    env: LunarLander,
    shaping: Shaping,
    pub(crate) agent: DqnAgent,
    pub(crate) replay: ReplayBuffer,
    pub(crate) rng: Generator,
    batch: Batch,
    pub(crate) episodes_done: u64,
    pub(crate) env_steps: u64,
    pub(crate) updates: u64,
    pub(crate) log: Vec<EpisodeLog>,
    pub(crate) solved: Option<Solved>,
    window: VecDeque<f64>,
}

impl Trainer {
    /// A fresh run of `config` with run seed `seed` (< [`MAX_RUN_SEED`]).
    ///
    /// The agent's stream (weight init, exploration, replay sampling) is
    /// numpy's `Generator(PCG64(SeedSequence(seed, spawn_key=(1,))))`;
    /// environment episodes are seeded by [`train_env_seed`].
    pub fn new(config: DqnConfig, seed: u64) -> Result<Trainer, DqnError> {
        config.validate()?;
        if seed >= MAX_RUN_SEED {
            return Err(DqnError::Seed(seed));
        }
        let mut rng =
            Generator::from_seed_sequence(&SeedSequence::new(seed).with_spawn_key(vec![1]));
        let agent = DqnAgent::new(&config, &mut rng)?;
        Trainer::assemble(config, seed, agent, rng)
    }

    pub(crate) fn assemble(
        config: DqnConfig,
        seed: u64,
        agent: DqnAgent,
        rng: Generator,
    ) -> Result<Trainer, DqnError> {
        let env = LunarLander::new(LunarLanderConfig {
            max_episode_steps: config.max_episode_steps,
            ..LunarLanderConfig::default()
        })?;
        Ok(Trainer {
            shaping: Shaping::new(config.heuristic)?,
            replay: ReplayBuffer::new(config.replay_capacity),
            batch: Batch::with_size(config.batch_size),
            env,
            agent,
            rng,
            seed,
            episodes_done: 0,
            env_steps: 0,
            updates: 0,
            log: Vec::new(),
            solved: None,
            window: VecDeque::with_capacity(config.solve_window),
            config,
        })
    }

    /// Rebuilds the running mean's window from the log (after a resume).
    pub(crate) fn rebuild_window(&mut self) {
        let w = self.config.solve_window;
        let start = self.log.len().saturating_sub(w);
        self.window = self.log[start..].iter().map(|l| l.score).collect();
    }

    /// The configuration.
    pub fn config(&self) -> &DqnConfig {
        &self.config
    }

    /// The run seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The agent (networks and optimiser).
    pub fn agent(&self) -> &DqnAgent {
        &self.agent
    }

    /// Mutable access to the agent.
    pub fn agent_mut(&mut self) -> &mut DqnAgent {
        &mut self.agent
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// Episodes completed.
    pub fn episodes_done(&self) -> u64 {
        self.episodes_done
    }

    /// Environment steps taken.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// The log, one line per completed episode.
    pub fn log(&self) -> &[EpisodeLog] {
        &self.log
    }

    /// When the training mean first reached the threshold, if it has.
    pub fn solved(&self) -> Option<Solved> {
        self.solved
    }

    /// Whether [`Trainer::train`] would stop now.
    pub fn finished(&self) -> bool {
        self.episodes_done >= self.config.max_episodes
            || (self.config.stop_when_solved && self.solved.is_some())
    }

    /// Plays one training episode, learning every `learn_every` steps.
    pub fn run_episode(&mut self) -> Result<EpisodeLog, DqnError> {
        let started = Instant::now();
        let episode = self.episodes_done;
        let epsilon = self.config.epsilon_at(episode);
        let weight = self.shaping.weight_at(episode);
        let (mut loss_sum, mut q_sum, mut n_updates) = (0.0f64, 0.0f64, 0u64);

        let mut obs = self.env.reset(Some(train_env_seed(self.seed, episode)));
        let mut tracker = EpisodeTracker::new();
        loop {
            // Epsilon-greedy: one uniform draw, and a second for a random action.
            let action = if self.rng.random() < epsilon {
                self.rng.integers(0, 4) as u8
            } else {
                self.agent.greedy_action(&obs)
            };
            let step = self.env.step(Action::Discrete(action))?;
            tracker.record(&step);
            self.replay.push(&Transition {
                obs,
                action,
                reward: step.reward as f32,
                next_obs: step.obs,
                terminated: step.terminated,
            });
            self.env_steps += 1;

            if self.env_steps.is_multiple_of(self.config.learn_every)
                && self.replay.len() >= self.config.batch_size
            {
                let stats = self.learn(weight)?;
                loss_sum += f64::from(stats.loss);
                q_sum += f64::from(stats.mean_q);
                n_updates += 1;
            }
            if step.done() {
                break;
            }
            obs = step.obs;
        }

        let summary = tracker.finish();
        self.episodes_done += 1;
        if self.window.len() == self.config.solve_window {
            self.window.pop_front();
        }
        self.window.push_back(summary.score);
        let mean_score_window = self.window.iter().sum::<f64>() / self.window.len() as f64;
        if self.solved.is_none()
            && self.window.len() == self.config.solve_window
            && mean_score_window >= self.config.solve_threshold
        {
            self.solved = Some(Solved {
                episodes: self.episodes_done,
                env_steps: self.env_steps,
            });
        }
        let mean = |sum: f64| (n_updates > 0).then(|| sum / n_updates as f64);
        let line = EpisodeLog {
            episode,
            score: summary.score,
            length: summary.length,
            fuel: summary.fuel,
            terminal_reward: summary.terminal_reward,
            epsilon,
            heuristic_weight: weight,
            loss: mean(loss_sum),
            mean_q: mean(q_sum),
            updates: self.updates,
            env_steps: self.env_steps,
            mean_score_window,
            steps_per_second: f64::from(summary.length) / started.elapsed().as_secs_f64().max(1e-9),
        };
        self.log.push(line);
        Ok(line)
    }

    /// Samples a batch, shapes its rewards with the current heuristic
    /// weight, and takes one gradient step; a NaN or infinite loss is an error.
    fn learn(&mut self, weight: f64) -> Result<crate::UpdateStats, DqnError> {
        self.replay.sample(&mut self.rng, &mut self.batch);
        if self.shaping.is_on() {
            let gamma = self.config.gamma;
            for i in 0..self.batch.len() {
                let shaped = self.shaping.shape(
                    f64::from(self.batch.rewards[i]),
                    &self.batch.obs(i),
                    &self.batch.next_obs(i),
                    self.batch.terminated[i] != 0.0,
                    gamma,
                    weight,
                );
                self.batch.rewards[i] = shaped as f32;
            }
        }
        let stats = self.agent.update(&self.batch);
        if !stats.loss.is_finite() {
            return Err(DqnError::NonFiniteLoss {
                loss: stats.loss,
                update: self.updates,
                episode: self.episodes_done,
                env_step: self.env_steps,
            });
        }
        self.updates += 1;
        Ok(stats)
    }

    /// Trains until solved (if `stop_when_solved`) or `max_episodes`,
    /// calling `on_episode` after each episode and writing checkpoints per
    /// `checkpoints`. On error the last checkpoint written stays as it was.
    pub fn train(
        &mut self,
        checkpoints: Option<&CheckpointPlan>,
        on_episode: &mut dyn FnMut(&EpisodeLog),
    ) -> Result<(), DqnError> {
        while !self.finished() {
            let line = self.run_episode()?;
            on_episode(&line);
            if let Some(plan) = checkpoints {
                if self.episodes_done.is_multiple_of(plan.every.max(1)) || self.finished() {
                    self.save_checkpoint(plan.path)?;
                }
            }
        }
        Ok(())
    }
}
