//! The one error type of this crate.

use std::path::PathBuf;

/// Why a frame, GIF or strip could not be written. Every variant names the
/// destination path so the message alone says which file failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The file system refused: missing directory, no permission, disk full.
    #[error("cannot write {}", path.display())]
    Io {
        /// The destination that could not be written.
        path: PathBuf,
        /// The underlying operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The GIF encoder failed (usually an I/O error underneath).
    #[error("cannot write {}", path.display())]
    Gif {
        /// The destination GIF.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: gif::EncodingError,
    },
    /// The PNG encoder failed (usually an I/O error underneath).
    #[error("cannot write {}", path.display())]
    Png {
        /// The destination PNG.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: png::EncodingError,
    },
    /// A frame's size differs from the first frame written to the same file,
    /// or is too large for the format.
    #[error(
        "cannot write {}: frame is {}x{}, expected {}x{}",
        path.display(), got.0, got.1, expected.0, expected.1
    )]
    FrameSize {
        /// The destination file.
        path: PathBuf,
        /// The size the file was started with (or the format's limit).
        expected: (u32, u32),
        /// The size of the offending frame.
        got: (u32, u32),
    },
    /// Nothing to write: a GIF finished without frames, or an empty strip.
    #[error("cannot write {}: no frames", path.display())]
    NoFrames {
        /// The destination file.
        path: PathBuf,
    },
    /// A caller-supplied argument makes no sense (e.g. a strip with 0 columns,
    /// or a path without a file name).
    #[error("cannot write {}: {reason}", path.display())]
    BadArgument {
        /// The destination file.
        path: PathBuf,
        /// What is wrong with the request.
        reason: String,
    },
}
