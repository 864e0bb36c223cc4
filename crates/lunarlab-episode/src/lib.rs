//! An episode as every learner and every evaluation records it, shared by
//! both agent families, the run loop and the evaluation:
//!
//! * [`EpisodeSummary`] and [`EpisodeTracker`]: what an episode amounted to
//!   (score, length, fuel, how it ended), added up step by step;
//! * [`EpisodeSeeds`]: the one rule that draws a run's training-episode
//!   seeds, and [`EpisodeStart`], where one starts;
//! * [`EpisodeLog`]: the one row type of every training log;
//! * [`TrailingMean`] and [`first_reached`]: the running mean of the last N
//!   returns behind progress lines, the paper's early stop and "episodes to
//!   200";
//! * [`check_shared_sections`]: the check of the `[heuristic]` and `[env]`
//!   sections every agent's configuration shares.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod log;
mod sections;
mod summary;

pub use log::{first_reached, EpisodeLog, EpisodeSeeds, EpisodeStart, TrailingMean, UpdateMeans};
pub use sections::{check_hidden, check_shared_sections};
pub use summary::{EpisodeSummary, EpisodeTracker, SUCCESS_SCORE};
