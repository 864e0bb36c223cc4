//! Tabular agents for Lunar Lander on tile coding, as the paper (Li and
//! Xiang, "Vanishing Bias Heuristic-guided Reinforcement Learning") gives
//! them: Q-learning, SARSA, Monte Carlo first- and every-visit, with or
//! without the vanishing-bias heuristic (`lunarlab-shaping`).
//!
//! * [`PaperTileCoder`]: the paper's GetFromTile / UpdateTile, `k` offset
//!   grids stored sparsely; [`HashedTileCoder`]: a tiles3-style improvement.
//!   Both are a [`QFunction`], so every algorithm runs on either.
//! * [`TabularConfig`]: every hyperparameter, from TOML, validated.
//! * [`Trainer`]: the training loop over any [`Environment`] (Lunar Lander,
//!   or the small MDPs the tests solve exactly), with per-episode
//!   [`EpisodeLog`] rows and bit-exact [`Checkpoint`]s.
//! * [`AgentPolicy`]: the trained agent as a `lunarlab_eval::Policy`, for the
//!   paper's metrics at any evaluation epsilon.
//! * [`experiment`]: many configs times many seeds on a few threads, with the
//!   paper's published numbers for comparison.
//!
//! ```no_run
//! use lunarlab_env::LunarLander;
//! use lunarlab_tabular::{TabularConfig, Trainer};
//!
//! let config = TabularConfig::load("configs/tabular/table1-q-learning.toml".as_ref())?;
//! let env = LunarLander::new(config.env)?;
//! let mut trainer = Trainer::new(config, 0, env)?;
//! trainer.train(|row| println!("{} {:.1}", row.episode, row.score))?;
//! let metrics = trainer.evaluate()?.evaluation.metrics;
//! println!("average score {:.2}", metrics.average_score.mean);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod agent;
mod checkpoint;
mod coder;
mod config;
mod env;
mod error;
pub mod experiment;
mod hashed;
mod log;
mod policy;

pub use agent::{
    every_visit_update, first_visit_update, AgentEvaluation, Coder, EpisodeLog, Trainer,
};
pub use checkpoint::{fnv1a64, Checkpoint, FORMAT_VERSION, MAGIC};
pub use coder::{
    PaperTileCoder, Preset, QFunction, Resolution, Tile, VisitKey, ACTIONS, MAX_TILINGS,
};
pub use config::{
    Algorithm, CoderConfig, CoderKind, EvalSettings, Exploration, LearningRate, TabularConfig,
};
pub use env::{Environment, Timed};
pub use error::{CheckpointError, TabularError};
pub use hashed::{HashedTileCoder, DEFAULT_CLIP_HIGH, DEFAULT_CLIP_LOW};
pub use log::{LogFormat, LogWriter, CSV_HEADER};
pub use policy::{epsilon_greedy, greedy, AgentPolicy, TieBreak};
