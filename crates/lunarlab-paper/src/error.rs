//! Why a reproduction's report could not be made or rendered again: each
//! error names the preset, experiment, file or folder it is about.

use std::path::PathBuf;

/// Why a reproduction's report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A plan preset is malformed or out of range.
    #[error("{origin}: {message}")]
    Plan {
        /// The preset's file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The results lack something every table needs.
    #[error("the reproduction is incomplete: {0}")]
    Incomplete(String),
    /// Training or evaluating an experiment failed.
    #[error("experiment {id}")]
    Experiment {
        /// The experiment.
        id: &'static str,
        /// Why.
        #[source]
        source: lunarlab_train::TrainError,
    },
    /// Training, evaluating or loading a run failed.
    #[error(transparent)]
    Train(#[from] lunarlab_train::TrainError),
    /// A chart could not be drawn.
    #[error(transparent)]
    Plot(#[from] lunarlab_plot::PlotError),
    /// A folder could not be made.
    #[error("cannot create {path}")]
    Create {
        /// The folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The HTML or Markdown writer failed.
    #[error(transparent)]
    Report(#[from] lunarlab_report::ReportError),
    /// `results.json` could not be serialised.
    #[error("cannot serialise results.json")]
    Json(#[from] serde_json::Error),
    /// The reproduction could not be serialised into its data file.
    #[error("cannot serialise {path}")]
    Serialise {
        /// The data file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// A report has no data file to be rendered again from.
    #[error(
        "no {path}: a report is rendered again from the data file its reproduction wrote; \
         run lunarlab reproduce --out {out} with the report's preset to make it"
    )]
    NoData {
        /// The data file.
        path: PathBuf,
        /// The report folder.
        out: PathBuf,
    },
    /// A data file could not be read.
    #[error("cannot read {path}")]
    Read {
        /// The data file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A data file does not hold a reproduction.
    #[error("{path} does not hold a reproduction")]
    Parse {
        /// The data file.
        path: PathBuf,
        /// What is wrong, and where.
        #[source]
        source: serde_json::Error,
    },
}
