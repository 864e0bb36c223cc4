//! DQN, Double DQN and Clipped Double Q on LunarLander, each with or without
//! the paper's vanishing-bias heuristic, on a small hand-written CPU MLP.
//!
//! * [`Mlp`]: fully connected ReLU network (8 -> 256 -> 128 -> 64 -> 4 by
//!   default) with manual backprop on `matrixmultiply`'s sgemm, all buffers
//!   preallocated; [`Adam`] and [`soft_update`].
//! * [`TargetRule`]: the only difference between the agents, applied by
//!   [`td_targets`]. Every rule bootstraps through `(1 - terminated)`: a
//!   time-limit truncation is not terminal. (The paper's base code used
//!   gym's `done`, which is also true at the time limit, and so cut the
//!   bootstrap of truncated episodes: a bug this crate does not copy.)
//! * [`DqnConfig`]: every hyperparameter, the paper's setup by default,
//!   loadable from TOML and validated with the key's name and allowed range.
//! * [`Trainer`]: the training loop (one episode, top to bottom, in
//!   [`Trainer::run_episode`]), per-episode [`EpisodeLog`], atomic
//!   versioned checkpoints that resume bit for bit (`lunarlab train` and
//!   `lunarlab reproduce` run several seeds at once, one per thread).
//! * The heuristic (`lunarlab-shaping`) is applied when targets are
//!   computed, as the paper's equation does: the replay buffer keeps raw
//!   rewards and each sampled batch is shaped with the weight of the
//!   current episode, so the bias of old transitions vanishes with the
//!   weight instead of staying frozen in the buffer.
//! * [`QSurface`]: the paper's Q-value picture as CSV and PNG.
//!
//! ```no_run
//! use lunarlab_dqn::{DqnConfig, Trainer};
//! let mut trainer = Trainer::new(DqnConfig::default(), 0)?;
//! trainer.train(None, &mut |line| println!("{}", line.csv_row()))?;
//! println!("solved: {:?}", trainer.solved());
//! # Ok::<(), lunarlab_dqn::DqnError>(())
//! ```

#![warn(missing_docs)]

mod agent;
mod checkpoint;
mod config;
mod denormal;
mod error;
mod mlp;
mod optim;
mod replay;
mod surface;
mod target;
mod train;

pub use agent::{DqnAgent, GreedyPolicy, UpdateStats, ACTIONS};
pub use checkpoint::{load_weights, save_weights, CHECKPOINT_FORMAT, CHECKPOINT_VERSION};
pub use config::DqnConfig;
pub use denormal::FlushDenormals;
pub use error::DqnError;
pub use mlp::{Mlp, Workspace};
pub use optim::{soft_update, Adam};
pub use replay::{Batch, ReplayBuffer, Transition};
pub use surface::QSurface;
pub use target::{argmax, td_targets, TargetRule};
pub use train::{train_env_seed, CheckpointPlan, EpisodeLog, Solved, Trainer, MAX_RUN_SEED};
