//! Why a reproduction's report could not be made: each error names the
//! preset, experiment, file or folder it is about.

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
    /// The environment refused an evaluation.
    #[error(transparent)]
    Env(#[from] lunarlab_env::EnvError),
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
    /// An agent's GIF or strip could not be recorded.
    #[error(transparent)]
    Render(#[from] lunarlab_env::PlayError<lunarlab_render::RenderError>),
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
}
