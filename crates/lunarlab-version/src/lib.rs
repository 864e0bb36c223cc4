//! The lunarlab version and the git commit it was built from, recorded in
//! every run manifest and report. Its own crate so that a new commit
//! rebuilds only this and its two users (the command line and the Python
//! extension), which must record the same commit for the same source.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// The lunarlab version and the git commit (12 hex digits, or "unknown"
/// when built outside a git checkout).
pub fn version() -> (String, String) {
    (
        env!("CARGO_PKG_VERSION").to_string(),
        env!("LUNARLAB_GIT_COMMIT").to_string(),
    )
}
