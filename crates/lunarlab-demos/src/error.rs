//! [`DemosError`]: why an episode file was refused, naming the file and,
//! where there is one, the episode (0-based, in file order) and step.

use std::path::PathBuf;

use std::convert::Infallible;

use lunarlab_env::{EnvError, Observation, PlayError, StepError};
use thiserror::Error;

/// Why demonstrations could not be read, written or replayed.
#[derive(Debug, Error)]
pub enum DemosError {
    /// The file could not be read.
    #[error("cannot read demonstrations {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write demonstrations {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The path is a Minari dataset (a folder, or its HDF5 file), which
    /// the Python side converts (HDF5 needs h5py).
    #[error("{} is a Minari dataset, not a lunarlab episode file: lunarlab.train(demos=...) takes it as it is; for [guide] demos convert it first with lunarlab.convert_minari", path.display())]
    Minari {
        /// The dataset.
        path: PathBuf,
    },
    /// The file is not UTF-8 text.
    #[error("{} is not a lunarlab episode file (not UTF-8 text; a Minari dataset is converted by lunarlab.convert_minari)", path.display())]
    NotText {
        /// The file.
        path: PathBuf,
    },
    /// The header line does not parse.
    #[error("{}, line {line}: not a lunarlab episode file header", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// The header names another format or version.
    #[error("{} is format {format:?} version {version}; this build reads \"lunarlab-demos\" version 1", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Its format.
        format: String,
        /// Its version.
        version: u32,
    },
    /// An episode line does not parse.
    #[error("{}, line {line}: not a lunarlab episode", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// The file has no episodes.
    #[error("{} holds no episodes", .0.display())]
    Empty(PathBuf),
    /// An episode's lengths or actions do not fit.
    #[error("{}, episode {episode}: {problem}", path.display())]
    Shape {
        /// The file.
        path: PathBuf,
        /// The episode.
        episode: usize,
        /// What does not fit.
        problem: String,
    },
    /// The file was recorded in another environment than the run's.
    #[error("{} was recorded in another environment: its env is {file}, the run's is {run}", path.display())]
    WrongEnv {
        /// The file.
        path: PathBuf,
        /// The file's environment, as JSON.
        file: String,
        /// The run's, as JSON.
        run: String,
    },
    /// The environment could not be built.
    #[error("the environment of {} is out of range", path.display())]
    Env {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: EnvError,
    },
    /// Replaying an episode, the environment refused an action.
    #[error("{}, episode {episode} (seed {seed}): replay refused an action", path.display())]
    Replay {
        /// The file.
        path: PathBuf,
        /// The episode.
        episode: usize,
        /// Its reset seed.
        seed: u64,
        /// The step and why.
        #[source]
        source: StepError,
    },
    /// A seeded episode's recorded observation differs from lunarlab's
    /// replay before the first leg contact.
    #[error(
        "{}, episode {episode} (seed {seed}): the observation after step {step} differs from \
         lunarlab's replay before the first leg contact (recorded {recorded:?}, replayed {replayed:?}); \
         was it recorded in this environment?",
        path.display()
    )]
    Differs {
        /// The file.
        path: PathBuf,
        /// The episode.
        episode: usize,
        /// Its reset seed.
        seed: u64,
        /// The step (0: the reset's observation).
        step: usize,
        /// The file's observation.
        recorded: Observation,
        /// lunarlab's.
        replayed: Observation,
    },
    /// Recording a policy's episode failed.
    #[error("cannot record the episode of seed {seed}")]
    Record {
        /// The reset seed.
        seed: u64,
        /// Why.
        #[source]
        source: PlayError<Infallible>,
    },
}
