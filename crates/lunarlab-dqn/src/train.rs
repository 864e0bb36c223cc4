//! [`DqnLearner`]: the training loop of the paper's Algorithms 1-3, one loop
//! for every target rule, read top to bottom in [`DqnLearner::train_episode`];
//! each update (`DqnLearner::learn`) samples a batch, shapes it, takes a
//! gradient step and feeds the TD errors back. lunarlab's options each have
//! a file of their own: n-step returns (`nstep.rs`), the batch's sources
//! (`sampler.rs`: replay, demonstrations, prioritized replay), the losses
//! (`losses.rs`: TD and large margin) and the landing controller as a guide
//! (`guide.rs`: its schedules, guided exploration, jump-start).

use std::sync::Arc;

use lunarlab_demos::Demonstration;
use lunarlab_env::seeds::MAX_RUN_SEED;
use lunarlab_env::{Action, Env, Observation, Step};
use lunarlab_episode::{EpisodeLog, EpisodeSeeds, EpisodeStart, EpisodeTracker, UpdateMeans};
use lunarlab_rng::Generator;
use lunarlab_shaping::{HeuristicValue, Shaping, ShapingMode};

use crate::agent::DqnAgent;
use crate::guide::controller;
use crate::nstep::NStep;
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::sampler::Sampler;
use crate::{DqnConfig, DqnError, UpdateStats};

/// A DQN training run: environment, agent, replay (with its sampler) and
/// random streams.
///
/// It trains one episode at a time; how many, and when to stop, is the
/// caller's (`lunarlab-train`'s run loop).
pub struct DqnLearner<E> {
    pub(crate) config: DqnConfig,
    pub(crate) seed: u64,
    env: E,
    shaping: Shaping,
    pub(crate) agent: DqnAgent,
    /// The replay buffer, the demonstrations and the priorities.
    pub(crate) sampler: Sampler,
    /// Passed stages of the jump-start curriculum.
    pub(crate) jumpstart_stage: u32,
    nstep: NStep,
    emitted: Vec<Transition>,
    pub(crate) rng: Generator,
    pub(crate) episode_seeds: EpisodeSeeds,
    batch: Batch,
    pub(crate) episodes_done: u64,
    pub(crate) env_steps: u64,
    pub(crate) updates: u64,
    /// The recorded demonstrations (`guide.demos`), once handed over.
    demonstrations: Option<Arc<[Demonstration]>>,
}

impl<E: Env> DqnLearner<E> {
    /// A fresh run of `config` with run seed `seed` (below
    /// `MAX_RUN_SEED`), in `env`.
    ///
    /// The agent's stream (weight init, exploration, replay sampling) and
    /// the episode seeds come from `lunarlab_episode::EpisodeSeeds::for_run`,
    /// the rule every trainer shares.
    pub fn new(config: DqnConfig, seed: u64, env: E) -> Result<DqnLearner<E>, DqnError> {
        config.validate()?;
        if seed >= MAX_RUN_SEED {
            return Err(DqnError::Seed(seed));
        }
        let (mut rng, episode_seeds) = EpisodeSeeds::for_run(seed);
        let agent = DqnAgent::new(&config, &mut rng)?;
        DqnLearner::assemble(config, seed, agent, (rng, episode_seeds), env)
    }

    pub(crate) fn assemble(
        config: DqnConfig,
        seed: u64,
        agent: DqnAgent,
        (rng, episode_seeds): (Generator, EpisodeSeeds),
        env: E,
    ) -> Result<DqnLearner<E>, DqnError> {
        let mut shaping = Shaping::new(config.heuristic)?;
        if config.heuristic.mode == ShapingMode::Hurl {
            shaping = shaping.with_value(HeuristicValue::fit(config.env, config.gamma)?);
        }
        Ok(DqnLearner {
            shaping,
            sampler: Sampler::new(&config),
            jumpstart_stage: 0,
            nstep: NStep::new(config.n_step, config.gamma),
            emitted: Vec::with_capacity(usize::from(config.n_step)),
            batch: Batch::with_size(config.batch_size),
            env,
            agent,
            rng,
            episode_seeds,
            seed,
            episodes_done: 0,
            env_steps: 0,
            updates: 0,
            demonstrations: None,
            config,
        })
    }

    /// Hands over the episodes of `guide.demos`, loaded by the caller
    /// (`lunarlab_demos::load`): the first `guide.demo_episodes` of them
    /// are the run's demonstration episodes, each taking the place of a
    /// controller episode (its episode seed is drawn all the same). Refused
    /// if they are fewer, or an action is not discrete. A resumed run needs
    /// them again while its demonstration episodes are not done.
    pub fn set_demonstrations(&mut self, demos: Arc<[Demonstration]>) -> Result<(), DqnError> {
        let guide = &self.config.guide;
        lunarlab_demos::check_taken(&guide.demos, &demos, guide.demo_episodes, false)?;
        self.demonstrations = Some(demos);
        Ok(())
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
        &self.sampler.replay
    }

    /// Episodes completed.
    pub fn episodes_done(&self) -> u64 {
        self.episodes_done
    }

    /// Environment steps taken.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Updates taken (pretraining ones included).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The controller's demonstrations, if `[guide]` has any.
    pub fn demos(&self) -> Option<&ReplayBuffer> {
        self.sampler.demos.as_ref()
    }

    /// Steps the controller flies at the start of the next episode
    /// (jump-start; every step of a demonstration episode).
    pub fn guided_steps(&self) -> u32 {
        let max_steps = self.config.env.max_episode_steps;
        let (stage, env_steps) = (self.jumpstart_stage, self.env_steps);
        let guide = &self.config.guide;
        guide.guided_steps(self.episodes_done, stage, env_steps, max_steps)
    }

    /// The greedy validation score that changes this run, if any: the
    /// jump-start curriculum's threshold, when jump-start is on.
    pub fn validation_target(&self) -> Option<f64> {
        self.config.guide.jumpstart_target()
    }

    /// Tells the trainer a greedy validation check scored `score`: the
    /// jump-start curriculum moves one stage on when it reaches the
    /// threshold.
    pub fn validated(&mut self, score: f64) {
        self.jumpstart_stage = self.config.guide.stage_after(self.jumpstart_stage, score);
    }

    /// Plays one training episode, learning every `learn_every` steps
    /// (`gradient_steps` updates each time, once `learning_starts` env
    /// steps are done); after the last demonstration episode, the
    /// pretraining updates on the demonstrations, if any.
    pub fn train_episode(&mut self) -> Result<EpisodeLog, DqnError> {
        let episode = self.episodes_done;
        let demo_episode = episode < u64::from(self.config.guide.demo_episodes);
        let recorded = self.recording(demo_episode)?;
        let drawn = self.episode_seeds.next_seed();
        let start = EpisodeStart {
            episode,
            seed: recorded.as_ref().and_then(|d| d.seed).unwrap_or(drawn),
            epsilon: self.config.epsilon_now(episode, self.env_steps),
            heuristic_weight: self.shaping.weight_at(episode),
            learning_rate: self.config.learning_rate,
        };
        let (weight, gamma) = (start.heuristic_weight, self.config.gamma);
        let mut stats = UpdateMeans::default();
        let mut shaped_return = 0.0;

        let guided_steps = self.guided_steps();
        let mut obs = match &recorded {
            Some(demo) => demo.first,
            None => self.env.reset(Some(drawn)),
        };
        let mut tracker = EpisodeTracker::new();
        for t in 0.. {
            let (action, step) = match &recorded {
                Some(demo) => recorded_step(demo, t),
                None => self.flown_step(&obs, t < guided_steps as usize)?,
            };
            tracker.record(&step);
            shaped_return +=
                self.shaping
                    .shape(step.reward, &obs, &step.obs, step.terminated, gamma, weight);
            self.nstep.push(
                (obs, action, step.reward),
                &step.obs,
                step.terminated,
                step.done(),
                &mut self.emitted,
            );
            for transition in self.emitted.drain(..) {
                self.sampler.store(&transition, demo_episode);
            }
            self.env_steps += 1;

            if self.update_due() {
                for _ in 0..self.config.gradient_steps {
                    let update = self.learn(weight)?;
                    stats.add(update.loss, update.mean_q);
                    self.after_update()?;
                }
            }
            if step.done() {
                break;
            }
            obs = step.obs;
        }

        let guide = &self.config.guide;
        if guide.pretrain_updates > 0 && episode + 1 == u64::from(guide.demo_episodes) {
            self.pretrain(weight)?;
        }
        let summary = tracker.finish();
        self.episodes_done += 1;
        Ok(EpisodeLog {
            loss: stats.loss(),
            mean_q: stats.mean_q(),
            updates: Some(self.updates),
            ..EpisodeLog::new(start, &summary, shaped_return, self.env_steps)
        })
    }

    /// The recorded demonstration that is this episode, if it is a
    /// demonstration episode and `guide.demos` gives them.
    fn recording(&self, demo_episode: bool) -> Result<Option<Demonstration>, DqnError> {
        let path = &self.config.guide.demos;
        match (&self.demonstrations, demo_episode && !path.is_empty()) {
            (Some(demos), true) => Ok(Some(demos[self.episodes_done as usize].clone())),
            (None, true) => Err(DqnError::DemosMissing(path.clone())),
            (_, false) => Ok(None),
        }
    }

    /// One step flown in the environment: the controller's action on a
    /// guided step, else epsilon-greedy.
    fn flown_step(&mut self, obs: &Observation, guided: bool) -> Result<(u8, Step), DqnError> {
        let epsilon = self.config.epsilon_now(self.episodes_done, self.env_steps);
        let action = self.choose_action(obs, guided, epsilon);
        let step = self.env.step(Action::Discrete(action))?;
        Ok((action, step))
    }

    /// Whether the step just taken is followed by updates: every
    /// `learn_every` env steps, once a batch's worth of transitions is
    /// stored and `learning_starts` env steps are done.
    fn update_due(&self) -> bool {
        self.env_steps.is_multiple_of(self.config.learn_every)
            && self.sampler.len() >= self.config.batch_size
            && self.env_steps >= self.config.learning_starts
    }

    /// What follows an update: a hard target update and a reset when due.
    fn after_update(&mut self) -> Result<(), DqnError> {
        let every = self.config.target_update_every;
        if every > 0 && self.updates.is_multiple_of(every) {
            self.agent.sync_target();
        }
        if self.config.reset.due(self.updates) {
            self.agent.reset(&self.config.reset, &mut self.rng)?;
        }
        Ok(())
    }

    /// DQfD's pretraining: `guide.pretrain_updates` updates on the
    /// demonstrations alone (the replay buffer is still empty), with the
    /// large-margin loss, at the end of the last demonstration episode:
    /// before the agent's first env step, and inside an episode, so that a
    /// run of `episodes = demo_episodes` is the cloned policy alone.
    fn pretrain(&mut self, weight: f64) -> Result<(), DqnError> {
        for _ in 0..self.config.guide.pretrain_updates {
            self.learn(weight)?;
            self.after_update()?;
        }
        Ok(())
    }

    /// The action at `obs`: the controller's on a guided step; after the
    /// guided steps, epsilon-greedy: one uniform draw, and a second for a
    /// random action (or, under guided exploration, first a draw for
    /// whether the controller picks it). The draws are the run's random
    /// stream, so their number and order are part of its bits.
    fn choose_action(&mut self, obs: &Observation, guided: bool, epsilon: f64) -> u8 {
        if guided {
            controller(obs)
        } else if self.rng.random() < epsilon {
            let follow = self.config.guide.explore_prob_at(self.env_steps);
            if follow > 0.0 && self.rng.random() < follow {
                controller(obs)
            } else {
                self.rng.integers(0, 4) as u8
            }
        } else {
            self.agent.greedy_action(obs)
        }
    }

    /// One update: samples a batch, shapes its rewards with the current
    /// heuristic weight (and, for HuRL, its discount), takes one gradient
    /// step (with the large margin on demonstration rows), and feeds the
    /// TD errors back to the sampler; a NaN or infinite loss is an error.
    fn learn(&mut self, weight: f64) -> Result<UpdateStats, DqnError> {
        let from_demos = self
            .sampler
            .sample(&mut self.rng, &mut self.batch, self.env_steps);
        shape(&self.shaping, &mut self.batch, self.config.gamma, weight);
        let discount = self.shaping.discount(self.config.gamma, weight);
        let margin = (from_demos > 0).then(|| self.config.guide.large_margin_at(self.env_steps));
        let stats = self.agent.update_with(&self.batch, discount as f32, margin);
        self.sampler.feedback(self.agent.td_errors());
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

/// Shapes `batch`'s rewards in place with the heuristic at `weight`, if
/// one is on.
fn shape(shaping: &Shaping, batch: &mut Batch, gamma: f64, weight: f64) {
    if !shaping.is_on() {
        return;
    }
    for i in 0..batch.len() {
        let shaped = shaping.shape(
            f64::from(batch.rewards[i]),
            &batch.obs(i),
            &batch.next_obs(i),
            batch.terminated[i] != 0.0,
            gamma,
            weight,
        );
        batch.rewards[i] = shaped as f32;
    }
}

/// Step `t` of a recorded demonstration, its action discrete (checked when
/// it was handed over).
fn recorded_step(demo: &Demonstration, t: usize) -> (u8, Step) {
    let (action, step) = demo.steps[t];
    match action {
        Action::Discrete(a) => (a, step),
        Action::Continuous(_) => unreachable!("set_demonstrations checks every action"),
    }
}
