//! lunarlab's continuous-action agents for `LunarLanderContinuous-v3`:
//! SAC and TD3, each readable top to bottom as CleanRL's single files are
//! (`sac.rs`, `td3.rs`), on `lunarlab-nn`'s MLP and Adam, with the same
//! bits on every kernel path and any number of threads.
//!
//! * [`AcConfig`]: every hyperparameter, parsed once and validated;
//! * [`AcLearner`]: the training loop (random actions first, one round of
//!   updates every `train_every` env steps), with the landing controller as
//!   a teacher that fades (`[guide]`);
//! * [`AcAgent`]: the networks, and how a trained one acts;
//! * checkpoints that resume bit for bit, and the actor exported as
//!   `model.safetensors` for a plain numpy forward pass
//!   ([`save_actor`], [`load_actor`]).
//!
//! ```
//! use lunarlab_ac::{AcConfig, AcLearner};
//! use lunarlab_env::{LunarLander, LunarLanderConfig};
//! let config = AcConfig::from_toml_str("hidden = [16]\nbatch_size = 8\nlearning_starts = 50\n")?;
//! let env = LunarLander::new(config.env)?;
//! let mut learner = AcLearner::new(config, 0, env)?;
//! let log = learner.train_episode()?;
//! assert_eq!(log.env_steps, learner.env_steps());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod agent;
mod checkpoint;
mod config;
mod critics;
mod error;
mod learner;
pub mod math;
mod policy;
mod replay;
mod sac;
mod td3;

pub use agent::{AcAgent, UpdateStats};
pub use checkpoint::{load_actor, save_actor, CHECKPOINT_FORMAT, CHECKPOINT_VERSION, MODEL_FORMAT};
pub use config::{AcConfig, Algorithm, GuideConfig, SacConfig, Td3Config};
pub use error::AcError;
pub use learner::AcLearner;
pub use policy::greedy_actions;
pub use replay::{Batch, ReplayBuffer, Transition};

/// The observation's size.
pub const OBS_DIM: usize = 8;
/// The action's size: `[main, lateral]`, each in [-1, 1].
pub const ACTION_DIM: usize = 2;
