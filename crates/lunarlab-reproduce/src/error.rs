//! Why a reproduction could not run: each error names the experiment,
//! file or folder it is about; the report's own errors are
//! [`PaperError`]s.

use lunarlab_paper::PaperError;

/// Why a reproduction could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// The plan, or the report made of what was trained.
    #[error(transparent)]
    Paper(#[from] PaperError),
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
    /// An agent's GIF or strip could not be recorded.
    #[error(transparent)]
    Render(#[from] lunarlab_env::PlayError<lunarlab_render::RenderError>),
}

impl ReproduceError {
    /// The reproduction lacks something the report needs.
    pub(crate) fn incomplete(what: String) -> ReproduceError {
        ReproduceError::Paper(PaperError::Incomplete(what))
    }
}
