//! [`check_taken`]: whether a learner can take a file's first episodes as
//! its demonstration episodes.

use lunarlab_env::Action;
use thiserror::Error;

use crate::Demonstration;

/// Why a learner cannot take the demonstrations handed to it.
#[derive(Debug, Error)]
pub enum TakeError {
    /// They are fewer than `guide.demo_episodes`.
    #[error("guide.demo_episodes = {want}, but {path} holds only {have} episodes")]
    Few {
        /// The episode file.
        path: String,
        /// Its episodes.
        have: usize,
        /// `guide.demo_episodes`.
        want: u32,
    },
    /// An action is of the other kind than the learner's.
    #[error("{path}, episode {episode}: action {step} is not {kind}, as the agent's actions are")]
    Action {
        /// The episode file.
        path: String,
        /// The episode.
        episode: usize,
        /// The step.
        step: usize,
        /// The learner's kind of action: `discrete` or `continuous`.
        kind: &'static str,
    },
}

/// Checks that `demos` (from the file `path`) hold at least `want`
/// episodes, each of whose actions is of the learner's kind (one of the
/// four discrete ones, or continuous).
pub fn check_taken(
    path: &str,
    demos: &[Demonstration],
    want: u32,
    continuous: bool,
) -> Result<(), TakeError> {
    if demos.len() < want as usize {
        return Err(TakeError::Few {
            path: path.to_string(),
            have: demos.len(),
            want,
        });
    }
    let fits = |a: &Action| match a {
        Action::Discrete(d) => !continuous && *d <= 3,
        Action::Continuous(_) => continuous,
    };
    for (episode, demo) in demos.iter().enumerate().take(want as usize) {
        if let Some(step) = demo.steps.iter().position(|(a, _)| !fits(a)) {
            return Err(TakeError::Action {
                path: path.to_string(),
                episode,
                step,
                kind: if continuous { "continuous" } else { "discrete" },
            });
        }
    }
    Ok(())
}
