//! [`AcLearner`]: the training loop of SAC and TD3, one loop for both, read
//! top to bottom in [`AcLearner::train_episode`]: uniformly random actions
//! for `learning_starts` env steps, then the agent's own, one round of
//! updates every `train_every` env steps. With `[guide]`, the landing
//! controller flies the first episodes into a buffer of its own, whose
//! share of each batch fades, its actions cloned with a weight that fades
//! too, after optional pretraining on them alone.

use std::sync::Arc;

use lunarlab_demos::Demonstration;
use lunarlab_env::seeds::MAX_RUN_SEED;
use lunarlab_env::{heuristic_action, Action, Env, Observation};
use lunarlab_episode::{EpisodeLog, EpisodeSeeds, EpisodeStart, EpisodeTracker, UpdateMeans};
use lunarlab_rng::Generator;
use lunarlab_shaping::{Shaping, ShapingMode};

use crate::agent::{AcAgent, Step, UpdateStats};
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::{AcConfig, AcError, ACTION_DIM};

/// A SAC or TD3 training run: environment, agent, replay buffers and random
/// streams. It trains one episode at a time; how many, and when to stop,
/// is the caller's (`lunarlab-train`'s run loop).
pub struct AcLearner<E> {
    pub(crate) config: AcConfig,
    pub(crate) seed: u64,
    env: E,
    shaping: Shaping,
    pub(crate) agent: AcAgent,
    pub(crate) replay: ReplayBuffer,
    /// The controller's demonstrations (`[guide] demo_episodes > 0`).
    pub(crate) demos: Option<ReplayBuffer>,
    pub(crate) rng: Generator,
    pub(crate) episode_seeds: EpisodeSeeds,
    batch: Batch,
    pub(crate) episodes_done: u64,
    pub(crate) env_steps: u64,
    /// The recorded demonstrations (`guide.demos`), once handed over.
    demonstrations: Option<Arc<[Demonstration]>>,
}

impl<E: Env> AcLearner<E> {
    /// A fresh run of `config` with run seed `seed` (below 2^32), in `env`.
    /// The agent's stream (weights, noise, sampling) and the episode seeds
    /// follow the rule every trainer shares (`EpisodeSeeds::for_run`).
    pub fn new(config: AcConfig, seed: u64, env: E) -> Result<AcLearner<E>, AcError> {
        config.validate()?;
        if seed >= MAX_RUN_SEED {
            return Err(AcError::Seed(seed));
        }
        let (mut rng, episode_seeds) = EpisodeSeeds::for_run(seed);
        let agent = AcAgent::new(&config, &mut rng)?;
        let replay = ReplayBuffer::new(config.buffer_size);
        let demos = (config.guide.demo_episodes > 0).then(|| ReplayBuffer::new(config.buffer_size));
        AcLearner::assemble(
            config,
            seed,
            agent,
            (replay, demos),
            (rng, episode_seeds),
            env,
        )
    }

    pub(crate) fn assemble(
        config: AcConfig,
        seed: u64,
        agent: AcAgent,
        (replay, demos): (ReplayBuffer, Option<ReplayBuffer>),
        (rng, episode_seeds): (Generator, EpisodeSeeds),
        env: E,
    ) -> Result<AcLearner<E>, AcError> {
        if config.heuristic.mode == ShapingMode::Hurl {
            return Err(AcError::Config(lunarlab_env::ConfigError::new(
                "heuristic.mode",
                "hurl",
                "off, vanishing or potential (HuRL's value is fitted for the discrete controller)",
            )));
        }
        Ok(AcLearner {
            shaping: Shaping::new(config.heuristic)?,
            batch: Batch::with_size(config.batch_size),
            replay,
            demos,
            env,
            agent,
            rng,
            episode_seeds,
            seed,
            episodes_done: 0,
            env_steps: 0,
            demonstrations: None,
            config,
        })
    }

    /// Hands over the episodes of `guide.demos`, loaded by the caller
    /// (`lunarlab_demos::load`): the first `guide.demo_episodes` of them
    /// are the run's demonstration episodes, each taking the place of a
    /// controller episode (its episode seed is drawn all the same). Refused
    /// if they are fewer, or an action is not continuous. A resumed run
    /// needs them again while its demonstration episodes are not done.
    pub fn set_demonstrations(&mut self, demos: Arc<[Demonstration]>) -> Result<(), AcError> {
        let guide = &self.config.guide;
        lunarlab_demos::check_taken(&guide.demos, &demos, guide.demo_episodes, true)?;
        self.demonstrations = Some(demos);
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> &AcConfig {
        &self.config
    }

    /// The agent.
    pub fn agent(&self) -> &AcAgent {
        &self.agent
    }

    /// Mutable access to the agent.
    pub fn agent_mut(&mut self) -> &mut AcAgent {
        &mut self.agent
    }

    /// Episodes completed.
    pub fn episodes_done(&self) -> u64 {
        self.episodes_done
    }

    /// Environment steps taken (the controller's included).
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Updates taken (pretraining included).
    pub fn updates(&self) -> u64 {
        self.agent.updates
    }

    /// The replay buffer of the agent's own transitions.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// The controller's demonstrations, if `[guide]` has any.
    pub fn demos(&self) -> Option<&ReplayBuffer> {
        self.demos.as_ref()
    }

    /// Plays one training episode and learns from it.
    pub fn train_episode(&mut self) -> Result<EpisodeLog, AcError> {
        let episode = self.episodes_done;
        let demo_episode = self.config.guide.is_demo_episode(episode);
        let recorded = self.recording(demo_episode)?;
        let drawn = self.episode_seeds.next_seed();
        let start = EpisodeStart {
            episode,
            seed: recorded.as_ref().and_then(|d| d.seed).unwrap_or(drawn),
            epsilon: 0.0,
            heuristic_weight: self.shaping.weight_at(episode),
            learning_rate: self.config.learning_rate_at(self.env_steps),
        };
        let weight = start.heuristic_weight;
        let gamma = self.config.gamma;
        let mut means = UpdateMeans::default();
        let mut shaped_return = 0.0;

        let mut tracker = EpisodeTracker::new();
        if let Some(recording) = &recorded {
            shaped_return = self.take_recorded(recording, &mut tracker, weight);
        } else {
            let mut obs = self.env.reset(Some(start.seed));
            loop {
                let action = self.choose_action(&obs, demo_episode);
                let step = self.env.step(Action::Continuous(action.map(f64::from)))?;
                tracker.record(&step);
                shaped_return += self.shaping.shape(
                    step.reward,
                    &obs,
                    &step.obs,
                    step.terminated,
                    gamma,
                    weight,
                );
                let transition = Transition {
                    obs,
                    action,
                    reward: step.reward as f32,
                    next_obs: step.obs,
                    terminated: step.terminated,
                };
                match (&mut self.demos, demo_episode) {
                    (Some(demos), true) => demos.push(&transition),
                    _ => self.replay.push(&transition),
                }
                self.env_steps += 1;
                if !demo_episode && self.update_due() {
                    for _ in 0..self.config.gradient_steps {
                        let update = self.learn(weight)?;
                        means.add(update.critic_loss, update.mean_q);
                    }
                }
                if step.done() {
                    break;
                }
                obs = step.obs;
            }
        }

        let (pretrain, demo_episodes) = (
            self.config.guide.pretrain_updates,
            self.config.guide.demo_episodes,
        );
        if pretrain > 0 && episode + 1 == u64::from(demo_episodes) {
            for _ in 0..pretrain {
                self.learn(weight)?;
            }
        }
        let summary = tracker.finish();
        self.episodes_done += 1;
        Ok(EpisodeLog {
            loss: means.loss(),
            mean_q: means.mean_q(),
            updates: Some(self.agent.updates),
            ..EpisodeLog::new(start, &summary, shaped_return, self.env_steps)
        })
    }

    /// The recorded demonstration that is this episode, if it is a
    /// demonstration episode and `guide.demos` gives them.
    fn recording(&self, demo_episode: bool) -> Result<Option<Demonstration>, AcError> {
        let path = &self.config.guide.demos;
        match (&self.demonstrations, demo_episode && !path.is_empty()) {
            (Some(demos), true) => Ok(Some(demos[self.episodes_done as usize].clone())),
            (None, true) => Err(AcError::DemosMissing(path.clone())),
            (_, false) => Ok(None),
        }
    }

    /// Takes `recording`'s steps into the demonstration buffer as the
    /// controller's would be (actions clipped to [-1, 1], as the env flies
    /// them, and rounded to f32, as the buffer stores them; every step an
    /// env step), without updates; returns the shaped return.
    fn take_recorded(
        &mut self,
        recording: &Demonstration,
        tracker: &mut EpisodeTracker,
        weight: f64,
    ) -> f64 {
        let mut shaped_return = 0.0;
        let mut obs = recording.first;
        for (action, step) in &recording.steps {
            let Action::Continuous(a) = *action else {
                unreachable!("set_demonstrations refuses discrete actions")
            };
            tracker.record(step);
            shaped_return += self.shaping.shape(
                step.reward,
                &obs,
                &step.obs,
                step.terminated,
                self.config.gamma,
                weight,
            );
            let transition = Transition {
                obs,
                action: a.map(|x| x.clamp(-1.0, 1.0) as f32),
                reward: step.reward as f32,
                next_obs: step.obs,
                terminated: step.terminated,
            };
            if let Some(demos) = &mut self.demos {
                demos.push(&transition);
            }
            self.env_steps += 1;
            obs = step.obs;
        }
        shaped_return
    }

    /// One more update exactly as training takes them after an env step (a
    /// batch from the buffers; this env step's learning rate, guidance and
    /// the next episode's heuristic weight), without the env step: how
    /// `examples/bench_train_ac.rs` times the update alone. It moves the
    /// agent and the random stream on as training would; `None` before any
    /// env step, when there is nothing to sample.
    pub fn update_once(&mut self) -> Result<Option<UpdateStats>, AcError> {
        let stored = self.replay.len() + self.demos.as_ref().map_or(0, ReplayBuffer::len);
        if stored == 0 {
            return Ok(None);
        }
        self.learn(self.shaping.weight_at(self.episodes_done))
            .map(Some)
    }

    /// The action at `obs`: the controller's in a demonstration episode;
    /// uniform in [-1, 1]^2 for the first `learning_starts` env steps; then
    /// the agent's, exploring, or (`guide.propose`) the controller's when
    /// it is proposed and the critics value it more. Rounded to f32, as the
    /// buffer stores it.
    fn choose_action(&mut self, obs: &Observation, demo_episode: bool) -> [f32; ACTION_DIM] {
        if demo_episode {
            return controller(obs);
        }
        if self.env_steps < self.config.learning_starts {
            return [0; ACTION_DIM].map(|_| self.rng.uniform(-1.0, 1.0) as f32);
        }
        let noise = self.config.td3.action_noise;
        let own = self.agent.act(obs, Some((&mut self.rng, noise)));
        let propose = self.config.guide.propose_at(self.env_steps);
        if propose > 0.0 && self.rng.random() < propose {
            let teacher = controller(obs);
            if self.agent.prefers(obs, &teacher, &own) {
                return teacher;
            }
        }
        own
    }

    /// Whether the step just taken is followed by a round of updates: past
    /// `learning_starts` env steps (as SB3 counts them), every
    /// `train_every`, with anything to sample.
    fn update_due(&self) -> bool {
        let stored = self.replay.len() + self.demos.as_ref().map_or(0, ReplayBuffer::len);
        self.env_steps > self.config.learning_starts
            && self.env_steps.is_multiple_of(self.config.train_every)
            && stored > 0
    }

    /// One update: a batch (its demonstration rows first), shaped with the
    /// heuristic's weight, at this env step's learning rate and guidance.
    fn learn(&mut self, weight: f64) -> Result<UpdateStats, AcError> {
        self.sample();
        shape(&self.shaping, &mut self.batch, self.config.gamma, weight);
        self.agent
            .set_learning_rate(self.config.learning_rate_at(self.env_steps) as f32);
        let step = Step {
            gamma: self.config.gamma as f32,
            tau: self.config.tau as f32,
            bc_weight: self.config.guide.bc_weight_at(self.env_steps) as f32,
            q_filter: self.config.guide.q_filter,
        };
        let stats = self.agent.update(&self.batch, step, &mut self.rng);
        let bad = |what, loss: f32| AcError::NonFiniteLoss {
            what,
            loss,
            update: self.agent.updates - 1,
            episode: self.episodes_done,
            env_step: self.env_steps,
        };
        if !stats.critic_loss.is_finite() {
            return Err(bad("critic", stats.critic_loss));
        }
        match stats.actor_loss {
            Some(loss) if !loss.is_finite() => Err(bad("actor", loss)),
            _ => Ok(stats),
        }
    }

    /// Fills the batch: `round(batch * share)` rows from the
    /// demonstrations (all of them while the agent's own buffer is empty),
    /// then the rest from replay.
    fn sample(&mut self) {
        let size = self.batch.len();
        let demo_rows = match &self.demos {
            Some(demos) if !demos.is_empty() => {
                if self.replay.is_empty() {
                    size
                } else {
                    let share = self.config.guide.demo_share_at(self.env_steps);
                    ((size as f64 * share).round() as usize).min(size)
                }
            }
            _ => 0,
        };
        if let Some(demos) = &self.demos {
            demos.sample_into(&mut self.rng, &mut self.batch, 0, demo_rows);
        }
        self.replay
            .sample_into(&mut self.rng, &mut self.batch, demo_rows, size - demo_rows);
        self.batch.demos = demo_rows;
    }
}

/// The continuous landing controller's action at `obs`, in [-1, 1]^2 and
/// rounded to f32 as the buffer stores it.
fn controller(obs: &Observation) -> [f32; ACTION_DIM] {
    match heuristic_action(obs, true) {
        Action::Continuous(a) => a.map(|v| v.clamp(-1.0, 1.0) as f32),
        Action::Discrete(_) => unreachable!("heuristic_action(_, true) is continuous"),
    }
}

/// Shapes `batch`'s rewards in place with the heuristic at `weight`, if on.
fn shape(shaping: &Shaping, batch: &mut Batch, gamma: f64, weight: f64) {
    if !shaping.is_on() {
        return;
    }
    for i in 0..batch.len() {
        let obs: Observation = batch.obs[i * 8..(i + 1) * 8].try_into().expect("8 values");
        let next: Observation = batch.next_obs[i * 8..(i + 1) * 8]
            .try_into()
            .expect("8 values");
        let terminated = batch.terminated[i] != 0.0;
        let shaped = shaping.shape(
            f64::from(batch.rewards[i]),
            &obs,
            &next,
            terminated,
            gamma,
            weight,
        );
        batch.rewards[i] = shaped as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lunarlab_env::LunarLander;

    fn config(algorithm: &str, extra: &str) -> AcConfig {
        let text = format!(
            "algorithm = \"{algorithm}\"\nhidden = [32, 32]\nbatch_size = 128\nlearning_starts = 200\n{extra}"
        );
        AcConfig::from_toml_str(&text).unwrap()
    }

    const GUIDED: &str = "[guide]\ndemo_episodes = 1\ndemo_share = 0.5\ndemo_decay_steps = 2000\nbc_weight = 0.4\nbc_decay_steps = 2000\nq_filter = true\npretrain_updates = 20\npropose = 0.5\npropose_decay_steps = 2000\n";

    fn learner(config: &AcConfig, threads: usize) -> AcLearner<LunarLander> {
        let mut learner =
            AcLearner::new(config.clone(), 3, LunarLander::new(config.env).unwrap()).unwrap();
        learner.agent_mut().set_threads(threads);
        learner
    }

    fn params(learner: &AcLearner<LunarLander>) -> Vec<u32> {
        let agent = learner.agent();
        let mut bits: Vec<u32> = agent.actor.params().iter().map(|v| v.to_bits()).collect();
        for net in agent.critics.online.iter().chain(&agent.critics.target) {
            bits.extend(net.params().iter().map(|v| v.to_bits()));
        }
        bits.push(agent.log_alpha.to_bits());
        bits
    }

    /// A checkpoint written between episodes resumes to the same bits as
    /// the run that went on, for both algorithms with and without the
    /// teacher; two update threads train the same bits as one.
    #[test]
    fn resume_and_threads_keep_the_bits() {
        let dir = tempfile::tempdir().unwrap();
        for (algorithm, extra) in [("sac", ""), ("td3", ""), ("sac", GUIDED), ("td3", GUIDED)] {
            let config = config(algorithm, extra);
            let mut straight = learner(&config, 1);
            let mut parallel = learner(&config, 2);
            for _ in 0..2 {
                straight.train_episode().unwrap();
                parallel.train_episode().unwrap();
            }
            let path = dir.path().join(format!("{algorithm}.bin"));
            straight.save_checkpoint(&path).unwrap();
            let env = LunarLander::new(config.env).unwrap();
            let mut resumed = AcLearner::resume_expecting(&path, &config, env).unwrap();
            let (a, b, c) = (
                straight.train_episode().unwrap(),
                resumed.train_episode().unwrap(),
                parallel.train_episode().unwrap(),
            );
            assert!(straight.updates() > 0, "{algorithm}: no updates");
            assert_eq!(a, b, "{algorithm} {extra}: resumed episode differs");
            assert_eq!(a, c, "{algorithm} {extra}: two threads differ");
            assert_eq!(
                params(&straight),
                params(&resumed),
                "{algorithm}: resumed weights differ"
            );
            assert_eq!(
                params(&straight),
                params(&parallel),
                "{algorithm}: threaded weights differ"
            );
            let other = AcConfig {
                gamma: 0.98,
                ..config.clone()
            };
            let env = LunarLander::new(config.env).unwrap();
            let refused = AcLearner::resume_expecting(&path, &other, env)
                .err()
                .unwrap()
                .to_string();
            assert!(refused.contains("another configuration"), "{refused}");
        }
    }

    /// The controller's episodes go to the demonstration buffer, count as
    /// env steps and are what the batches start from.
    #[test]
    fn demonstrations_fill_their_own_buffer_and_count() {
        let config = config("sac", GUIDED);
        let mut learner = learner(&config, 1);
        let log = learner.train_episode().unwrap();
        let demos = learner.demos().unwrap().len() as u64;
        assert_eq!(demos, u64::from(log.length));
        assert_eq!(learner.env_steps(), demos);
        assert!(learner.replay().is_empty());
        assert_eq!(learner.updates(), 20, "the pretraining updates");
        assert!(log.score > 100.0, "the controller lands: {}", log.score);
    }
}
