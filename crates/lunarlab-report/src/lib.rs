//! The reproduction report: a [`Report`] built from computed results, and
//! two writers that lay the same report out as a self-contained HTML page
//! (PNG figures embedded, GIFs linked beside it) and as Markdown.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod files;
mod format;
pub mod html;
pub mod markdown;
mod model;

pub use model::{Block, Cell, Claim, Figure, Measured, Report, Section, Table, Verdict};

use std::path::PathBuf;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A figure named in the report is not in the report folder.
    #[error("figure {path} is missing")]
    MissingFigure {
        /// The figure's path.
        path: PathBuf,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// The output file could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
