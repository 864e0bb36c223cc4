//! Tabular agents for Lunar Lander on tile coding, as the paper (Li and
//! Xiang, "Vanishing Bias Heuristic-guided Reinforcement Learning") gives
//! them: Q-learning, SARSA, Monte Carlo first- and every-visit, with or
//! without the vanishing-bias heuristic (`lunarlab-shaping`).
//!
//! * [`PaperTileCoder`]: the paper's GetFromTile / UpdateTile, `k` offset
//!   grids stored sparsely; [`HashedTileCoder`]: a tiles3-style improvement.
//!   Both are a [`QFunction`], so every algorithm runs on either.
//! * [`TabularConfig`]: every hyperparameter, from TOML, validated.
//! * [`TabularLearner`]: one training episode at a time, over any
//!   `lunarlab_env::Env` (Lunar Lander in any configuration, or the small
//!   MDPs the tests solve exactly), logging a `lunarlab_episode::EpisodeLog`
//!   per episode, with bit-exact [`Checkpoint`]s.
//! * [`AgentPolicy`]: the trained agent as a `lunarlab_env::Policy`, for the
//!   paper's metrics at any evaluation epsilon.
//!
//! Runs (budgets, seeds in parallel, run folders, evaluation) are
//! `lunarlab-train`'s job; this crate is the algorithms.
//!
//! ```no_run
//! use lunarlab_env::LunarLander;
//! use lunarlab_tabular::{TabularConfig, TabularLearner};
//!
//! let config = TabularConfig::load("my-q-learning.toml".as_ref())?;
//! let env = LunarLander::new(config.env)?;
//! let mut trainer = TabularLearner::new(config, 0, env)?;
//! for _ in 0..100 {
//!     let row = trainer.train_episode()?;
//!     println!("{} {:.1}", row.episode, row.score);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod agent;
mod checkpoint;
mod coder;
mod config;
mod error;
mod hashed;
mod policy;
mod table;

pub use agent::{every_visit_update, first_visit_update, TabularLearner};
pub use checkpoint::{fnv1a64, Checkpoint, FORMAT_VERSION, MAGIC};
pub use coder::{PaperTileCoder, Preset, QFunction, Resolution, Tile, VisitKey, MAX_TILINGS};
pub use config::{Algorithm, Exploration, LearningRate, TabularConfig};
pub use error::{CheckpointError, TabularError};
pub use hashed::{HashedTileCoder, DEFAULT_CLIP_HIGH, DEFAULT_CLIP_LOW};
pub use policy::{epsilon_greedy, greedy, AgentPolicy, TieBreak};
pub use table::{Coder, CoderConfig, CoderKind};
