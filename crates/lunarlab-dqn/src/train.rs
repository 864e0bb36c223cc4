//! [`Trainer`]: the training loop of the paper's Algorithms 1-3, one loop
//! for every target rule, read top to bottom in [`Trainer::train_episode`].

use lunarlab_env::{Action, Env};
use lunarlab_eval::{EpisodeLog, EpisodeSeeds, EpisodeStart, EpisodeTracker, MAX_RUN_SEED};
use lunarlab_rng::Generator;
use lunarlab_shaping::{HeuristicValue, Shaping, ShapingMode};

use crate::agent::DqnAgent;
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::{DqnConfig, DqnError};

/// A DQN training run: environment, agent, replay buffer and random streams.
///
/// It trains one episode at a time; how many, and when to stop, is the
/// caller's (`lunarlab-train`'s run loop).
pub struct Trainer<E> {
    pub(crate) config: DqnConfig,
    pub(crate) seed: u64,
    env: E,
    shaping: Shaping,
    pub(crate) agent: DqnAgent,
    pub(crate) replay: ReplayBuffer,
    pub(crate) rng: Generator,
    pub(crate) episode_seeds: EpisodeSeeds,
    batch: Batch,
    pub(crate) episodes_done: u64,
    pub(crate) env_steps: u64,
    pub(crate) updates: u64,
}

impl<E: Env> Trainer<E> {
    /// A fresh run of `config` with run seed `seed` (below
    /// `lunarlab_eval::MAX_RUN_SEED`), in `env`.
    ///
    /// The agent's stream (weight init, exploration, replay sampling) and
    /// the episode seeds come from `lunarlab_eval::EpisodeSeeds::for_run`,
    /// the rule every trainer shares.
    pub fn new(config: DqnConfig, seed: u64, env: E) -> Result<Trainer<E>, DqnError> {
        config.validate()?;
        if seed >= MAX_RUN_SEED {
            return Err(DqnError::Seed(seed));
        }
        let (mut rng, episode_seeds) = EpisodeSeeds::for_run(seed);
        let agent = DqnAgent::new(&config, &mut rng)?;
        Trainer::assemble(config, seed, agent, (rng, episode_seeds), env)
    }

    pub(crate) fn assemble(
        config: DqnConfig,
        seed: u64,
        agent: DqnAgent,
        (rng, episode_seeds): (Generator, EpisodeSeeds),
        env: E,
    ) -> Result<Trainer<E>, DqnError> {
        let mut shaping = Shaping::new(config.heuristic)?;
        if config.heuristic.mode == ShapingMode::Hurl {
            shaping = shaping.with_value(HeuristicValue::fit(config.env, config.gamma)?);
        }
        Ok(Trainer {
            shaping,
            replay: ReplayBuffer::new(config.replay_capacity),
            batch: Batch::with_size(config.batch_size),
            env,
            agent,
            rng,
            episode_seeds,
            seed,
            episodes_done: 0,
            env_steps: 0,
            updates: 0,
            config,
        })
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

    /// Plays one training episode, learning every `learn_every` steps.
    pub fn train_episode(&mut self) -> Result<EpisodeLog, DqnError> {
        let episode = self.episodes_done;
        let start = EpisodeStart {
            episode,
            seed: self.episode_seeds.next_seed(),
            epsilon: self.config.epsilon_at(episode),
            heuristic_weight: self.shaping.weight_at(episode),
            learning_rate: self.config.learning_rate,
        };
        let (epsilon, weight, gamma) = (start.epsilon, start.heuristic_weight, self.config.gamma);
        let (mut loss_sum, mut q_sum, mut n_updates) = (0.0f64, 0.0f64, 0u64);
        let mut shaped_return = 0.0;

        let mut obs = self.env.reset(Some(start.seed));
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
            shaped_return +=
                self.shaping
                    .shape(step.reward, &obs, &step.obs, step.terminated, gamma, weight);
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
        let mean = |sum: f64| (n_updates > 0).then(|| sum / n_updates as f64);
        Ok(EpisodeLog {
            loss: mean(loss_sum),
            mean_q: mean(q_sum),
            updates: Some(self.updates),
            ..EpisodeLog::new(start, &summary, shaped_return, self.env_steps)
        })
    }

    /// Samples a batch, shapes its rewards with the current heuristic
    /// weight (and, for HuRL, its discount), and takes one gradient step; a
    /// NaN or infinite loss is an error.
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
        let discount = self.shaping.discount(self.config.gamma, weight);
        let stats = self.agent.update(&self.batch, discount as f32);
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
}
