//! [`Trainer`]: what every agent family offers the run loop, and the three
//! implementations, thin shims over `lunarlab-tabular`, `lunarlab-dqn` and
//! `lunarlab-ac`.
//! Everything that runs, evaluates, draws or reports an agent goes through
//! this interface, so none of it matches on the family.

use std::path::Path;

use lunarlab_demos::Demos;
use lunarlab_env::{Env, LunarLander, Observation, Policy, ACTIONS};
use lunarlab_episode::EpisodeLog;
use lunarlab_tabular::QFunction;

use crate::{AgentConfig, TrainError};

/// One agent in training, of either family. `Send`, so that a loaded agent
/// can live in a Python object.
pub trait Trainer: Send {
    /// Plays one training episode and learns from it.
    fn train_episode(&mut self) -> Result<EpisodeLog, TrainError>;
    /// Episodes completed.
    fn episodes_done(&self) -> u64;
    /// Environment steps taken.
    fn env_steps(&self) -> u64;
    /// Writes everything needed to continue bit for bit (atomically).
    fn save_checkpoint(&self, path: &Path) -> Result<(), TrainError>;
    /// Writes the trained model for use outside lunarlab, if the family has
    /// a separate model file ([`Trainer::model_file`]), into `dir`.
    fn save_model(&self, dir: &Path) -> Result<(), TrainError>;
    /// The file, in a seed folder, that [`Trainer::save_model`] writes
    /// (DQN: `model.safetensors`); `None` for a family whose checkpoint is
    /// its model (tabular: the table is nearly all of it).
    fn model_file(&self) -> Option<&'static str>;
    /// The agent acting greedily at `epsilon` 0: discrete actions for the
    /// tabular and DQN families, gymnasium's `Box(-1, 1, (2,))` for the
    /// continuous one. A tabular agent explores epsilon-greedily from its
    /// own stream at `epsilon` > 0; the others act greedily whatever it says.
    fn policy(&self, epsilon: f64) -> Box<dyn Policy + '_>;
    /// The agent's value of each discrete action at `obs` (for Q-value
    /// surfaces); `None` for an agent of continuous actions, which has a
    /// critic of `(s, a)` instead.
    fn q_values(&self, obs: &Observation) -> Option<[f64; ACTIONS]>;
    /// The file, in a seed folder, that holds the best-validated policy.
    fn best_file(&self) -> &'static str;
    /// Writes what the greedy policy needs (DQN: the online network;
    /// tabular: the table) to `path`, atomically.
    fn save_policy(&self, path: &Path) -> Result<(), TrainError>;
    /// Replaces the greedy policy by the one saved at `path`.
    fn load_policy(&mut self, path: &Path) -> Result<(), TrainError>;
    /// Lets the learner use `threads` threads (DQN updates; tabular agents
    /// ignore it). Results are the same bits on any number.
    fn set_threads(&mut self, _threads: usize) {}
    /// Hears the score of a greedy validation check (a DQN agent's
    /// jump-start curriculum moves on it; others ignore it).
    fn validated(&mut self, _score: f64) {}
    /// The validation score that changes the learner when a check reaches
    /// it (a DQN agent's jump-start threshold), if any: racing checks play
    /// on while they can still reach it ([`crate::RunConfig::race_target`]).
    fn validation_target(&self) -> Option<f64> {
        None
    }
}

/// `values(x, y)`: the agent's value of each discrete action at `(x, y)`
/// with the other six state variables at 0 (the paper's Q-value surface),
/// or the error for an agent of continuous actions. `algorithm` names it.
pub fn action_values_at<'a>(
    agent: &'a dyn Trainer,
    algorithm: &'static str,
) -> Result<impl Fn(f64, f64) -> [f64; ACTIONS] + 'a, TrainError> {
    let at = |x: f64, y: f64| [x as f32, y as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    agent
        .q_values(&at(0.0, 0.0))
        .ok_or(TrainError::NoActionValues(algorithm))?;
    Ok(move |x, y| agent.q_values(&at(x, y)).unwrap_or([f64::NAN; ACTIONS]))
}

/// The checkpoint file of a seed folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// A DQN seed's exported network, for use outside lunarlab.
const MODEL_FILE: &str = "model.safetensors";

/// The checkpoint file of a seed.
pub fn checkpoint_path(seed_dir: &Path) -> std::path::PathBuf {
    seed_dir.join(CHECKPOINT_FILE)
}

/// Seed of a tabular agent's exploration stream when it acts with epsilon >
/// 0 outside training (the paper's epsilon table). One fixed stream for
/// every agent and seed, so two agents evaluated at the same epsilon meet
/// the same exploration draws.
const EVALUATION_EXPLORATION_SEED: u64 = 0;

impl<E: Env + Send> Trainer for lunarlab_tabular::TabularLearner<E> {
    fn train_episode(&mut self) -> Result<EpisodeLog, TrainError> {
        Ok(lunarlab_tabular::TabularLearner::train_episode(self)?)
    }

    fn episodes_done(&self) -> u64 {
        lunarlab_tabular::TabularLearner::episodes_done(self)
    }

    fn env_steps(&self) -> u64 {
        lunarlab_tabular::TabularLearner::env_steps(self)
    }

    fn save_checkpoint(&self, path: &Path) -> Result<(), TrainError> {
        Ok(self.checkpoint().save(path)?)
    }

    fn save_model(&self, _dir: &Path) -> Result<(), TrainError> {
        Ok(())
    }

    fn model_file(&self) -> Option<&'static str> {
        None
    }

    fn policy(&self, epsilon: f64) -> Box<dyn Policy + '_> {
        Box::new(lunarlab_tabular::TabularLearner::policy(
            self,
            epsilon,
            EVALUATION_EXPLORATION_SEED,
        ))
    }

    fn q_values(&self, obs: &Observation) -> Option<[f64; ACTIONS]> {
        Some(self.q().values(obs))
    }

    fn best_file(&self) -> &'static str {
        "best.bin"
    }

    /// The whole checkpoint: the table is nearly all of it, and the format
    /// is checked on load.
    fn save_policy(&self, path: &Path) -> Result<(), TrainError> {
        Ok(self.checkpoint().save(path)?)
    }

    fn load_policy(&mut self, path: &Path) -> Result<(), TrainError> {
        let saved = lunarlab_tabular::Checkpoint::load(path)?;
        if saved.config != *self.config() {
            return Err(TrainError::CheckpointConfig(path.to_path_buf()));
        }
        self.replace_q(saved.q);
        Ok(())
    }
}

impl<E: Env + Send> Trainer for lunarlab_dqn::DqnLearner<E> {
    fn train_episode(&mut self) -> Result<EpisodeLog, TrainError> {
        Ok(lunarlab_dqn::DqnLearner::train_episode(self)?)
    }

    fn set_threads(&mut self, threads: usize) {
        self.agent_mut().set_threads(threads);
    }

    fn validated(&mut self, score: f64) {
        lunarlab_dqn::DqnLearner::validated(self, score);
    }

    fn validation_target(&self) -> Option<f64> {
        lunarlab_dqn::DqnLearner::validation_target(self)
    }

    fn episodes_done(&self) -> u64 {
        lunarlab_dqn::DqnLearner::episodes_done(self)
    }

    fn env_steps(&self) -> u64 {
        lunarlab_dqn::DqnLearner::env_steps(self)
    }

    fn save_checkpoint(&self, path: &Path) -> Result<(), TrainError> {
        Ok(lunarlab_dqn::DqnLearner::save_checkpoint(self, path)?)
    }

    fn save_model(&self, dir: &Path) -> Result<(), TrainError> {
        let path = dir.join(MODEL_FILE);
        let agent = self.agent();
        Ok(lunarlab_dqn::save_weights(
            agent.online(),
            agent.head(),
            &path,
        )?)
    }

    fn model_file(&self) -> Option<&'static str> {
        Some(MODEL_FILE)
    }

    /// DQN agents act greedily whatever `epsilon` says (the epsilon table
    /// is the tabular agents').
    fn policy(&self, _epsilon: f64) -> Box<dyn Policy + '_> {
        Box::new(self.agent().greedy_policy())
    }

    fn q_values(&self, obs: &Observation) -> Option<[f64; ACTIONS]> {
        let net = self.agent().online();
        let mut workspace = lunarlab_dqn::Workspace::new(net.sizes(), 1);
        let out = net.forward(obs, 1, &mut workspace);
        let mut q = [0.0f32; ACTIONS];
        self.agent().head().q_values(out, 1, &mut q);
        Some(q.map(f64::from))
    }

    fn best_file(&self) -> &'static str {
        "best.safetensors"
    }

    fn save_policy(&self, path: &Path) -> Result<(), TrainError> {
        let agent = self.agent();
        Ok(lunarlab_dqn::save_weights(
            agent.online(),
            agent.head(),
            path,
        )?)
    }

    fn load_policy(&mut self, path: &Path) -> Result<(), TrainError> {
        let sizes = self.agent().online().sizes().to_vec();
        let head = self.agent().head();
        let net = lunarlab_dqn::load_weights(path, &sizes, head)?;
        let layer_norm = self.agent().online().layer_norm();
        if net.layer_norm() != layer_norm {
            return Err(lunarlab_dqn::DqnError::Shape(format!(
                "{}: layer_norm {}, this run's network has layer_norm {layer_norm}",
                path.display(),
                net.layer_norm()
            ))
            .into());
        }
        *self.agent_mut().online_mut() = net;
        Ok(())
    }
}

impl<E: Env + Send> Trainer for lunarlab_ac::AcLearner<E> {
    fn train_episode(&mut self) -> Result<EpisodeLog, TrainError> {
        Ok(lunarlab_ac::AcLearner::train_episode(self)?)
    }

    fn set_threads(&mut self, threads: usize) {
        self.agent_mut().set_threads(threads);
    }

    fn episodes_done(&self) -> u64 {
        lunarlab_ac::AcLearner::episodes_done(self)
    }

    fn env_steps(&self) -> u64 {
        lunarlab_ac::AcLearner::env_steps(self)
    }

    fn save_checkpoint(&self, path: &Path) -> Result<(), TrainError> {
        Ok(lunarlab_ac::AcLearner::save_checkpoint(self, path)?)
    }

    fn save_model(&self, dir: &Path) -> Result<(), TrainError> {
        self.save_policy(&dir.join(MODEL_FILE))
    }

    fn model_file(&self) -> Option<&'static str> {
        Some(MODEL_FILE)
    }

    /// The actor's greedy action, `tanh` of its mean, whatever `epsilon` says.
    fn policy(&self, _epsilon: f64) -> Box<dyn Policy + '_> {
        Box::new(GreedyActor::new(self.agent().actor()))
    }

    fn q_values(&self, _obs: &Observation) -> Option<[f64; ACTIONS]> {
        None
    }

    fn best_file(&self) -> &'static str {
        "best.safetensors"
    }

    fn save_policy(&self, path: &Path) -> Result<(), TrainError> {
        let algorithm = self.config().algorithm;
        Ok(lunarlab_ac::save_actor(
            self.agent().actor(),
            algorithm,
            path,
        )?)
    }

    fn load_policy(&mut self, path: &Path) -> Result<(), TrainError> {
        let actor = lunarlab_ac::load_actor(path, &self.config().actor_sizes())?;
        Ok(self.agent_mut().set_actor(&actor)?)
    }
}

/// A continuous agent's actor acting greedily, with its own workspace so
/// that acting needs no mutable access to the learner.
struct GreedyActor<'a> {
    actor: &'a lunarlab_nn::Mlp,
    workspace: lunarlab_nn::Workspace,
}

impl<'a> GreedyActor<'a> {
    fn new(actor: &'a lunarlab_nn::Mlp) -> GreedyActor<'a> {
        let workspace = lunarlab_nn::Workspace::new(actor.sizes(), 1);
        GreedyActor { actor, workspace }
    }
}

impl Policy for GreedyActor<'_> {
    fn act(&mut self, obs: &Observation) -> lunarlab_env::Action {
        let mut action = [0.0f32; lunarlab_ac::ACTION_DIM];
        lunarlab_ac::greedy_actions(self.actor, obs, 1, &mut self.workspace, &mut action);
        lunarlab_env::Action::Continuous(action.map(f64::from))
    }
}

impl AgentConfig {
    /// A fresh agent with run seed `seed`, in a Lunar Lander of this
    /// configuration's environment, with the demonstrations it names
    /// (`guide.demos`) loaded from their file.
    pub fn start(&self, seed: u64) -> Result<Box<dyn Trainer>, TrainError> {
        let demos = crate::demos::load_demos(self)?.map(|(demos, _)| demos);
        self.start_with(seed, demos.as_deref())
    }

    /// A fresh agent with run seed `seed`, taking its demonstration
    /// episodes from `demos` when the configuration names a file.
    pub fn start_with(
        &self,
        seed: u64,
        demos: Option<&Demos>,
    ) -> Result<Box<dyn Trainer>, TrainError> {
        let env = LunarLander::new(self.env())?;
        Ok(match self {
            AgentConfig::Tabular(c) => {
                Box::new(lunarlab_tabular::TabularLearner::new(c.clone(), seed, env)?)
            }
            AgentConfig::Dqn(c) => {
                let mut learner = lunarlab_dqn::DqnLearner::new(c.clone(), seed, env)?;
                attach(demos, |d| learner.set_demonstrations(d))?;
                Box::new(learner)
            }
            AgentConfig::Continuous(c) => {
                let mut learner = lunarlab_ac::AcLearner::new(c.clone(), seed, env)?;
                attach(demos, |d| learner.set_demonstrations(d))?;
                Box::new(learner)
            }
        })
    }

    /// The agent saved at `path`, refused if it was trained with another
    /// configuration than this one. It has no demonstrations: training it
    /// on takes [`AgentConfig::resume_with`].
    pub fn resume(&self, path: &Path) -> Result<Box<dyn Trainer>, TrainError> {
        self.resume_with(path, None)
    }

    /// The agent saved at `path`, with `demos` for the demonstration
    /// episodes it has still to train.
    pub fn resume_with(
        &self,
        path: &Path,
        demos: Option<&Demos>,
    ) -> Result<Box<dyn Trainer>, TrainError> {
        let env = LunarLander::new(self.env())?;
        Ok(match self {
            AgentConfig::Tabular(expected) => {
                let checkpoint = lunarlab_tabular::Checkpoint::load(path)?;
                if checkpoint.config != *expected {
                    return Err(TrainError::CheckpointConfig(path.to_path_buf()));
                }
                Box::new(lunarlab_tabular::TabularLearner::resume(checkpoint, env)?)
            }
            AgentConfig::Dqn(expected) => {
                let mut learner = lunarlab_dqn::DqnLearner::resume_expecting(path, expected, env)?;
                attach(demos, |d| learner.set_demonstrations(d))?;
                Box::new(learner)
            }
            AgentConfig::Continuous(expected) => {
                let mut learner = lunarlab_ac::AcLearner::resume_expecting(path, expected, env)?;
                attach(demos, |d| learner.set_demonstrations(d))?;
                Box::new(learner)
            }
        })
    }
}

/// Hands `demos`' episodes to a learner through `set`, if there are any.
fn attach<E>(
    demos: Option<&Demos>,
    set: impl FnOnce(std::sync::Arc<[lunarlab_demos::Demonstration]>) -> Result<(), E>,
) -> Result<(), TrainError>
where
    TrainError: From<E>,
{
    if let Some(demos) = demos {
        set(demos.episodes.clone().into())?;
    }
    Ok(())
}
