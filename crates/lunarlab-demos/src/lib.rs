//! Demonstrations from any teacher: recorded episodes in lunarlab's own
//! episode file ([`EpisodeFile`]: JSON Lines, a [`Header`] naming the
//! environment, then one [`RecordedEpisode`] per line), loaded as
//! [`Demos`] for a learner.
//!
//! An episode with a reset seed is replayed through lunarlab's environment
//! ([`lunarlab_env::play`] with `Pilot::Replay`), so its observations and
//! rewards are lunarlab's own; its recorded observations must agree with
//! the replay's, bit for bit, until the first leg contact (after it,
//! gymnasium's Box2D 2.3.0 and lunarlab's 2.3.1 may drift apart), else it
//! is refused naming the first differing step. An episode without a seed
//! is taken as recorded. A file's SHA-256 is its digest, which run folders
//! keep so that a resume with another dataset is refused.
//!
//! Reading Minari datasets (HDF5) is the Python package's
//! (`lunarlab.convert_minari`), which writes this format: Rust reads only
//! lunarlab's own.

#![warn(missing_docs)]

mod error;
mod file;
mod replay;
mod take;

pub use error::DemosError;
pub use file::{sha256_hex, EpisodeFile, Header, RecordedAction, RecordedEpisode, FORMAT, VERSION};
pub use replay::{load, record, Demonstration, Demos};
pub use take::{check_taken, TakeError};
