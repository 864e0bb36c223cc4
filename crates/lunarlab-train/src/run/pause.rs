//! A testing hook: with `LUNARLAB_PAUSE_AFTER_EPISODES=N` set, a seed that
//! has just trained its episode N writes its checkpoint and waits for an
//! interrupt, so that a test's signal always lands while the run is paused.

use std::ffi::OsStr;
use std::sync::OnceLock;
use std::time::Duration;

use super::TrainOptions;
use crate::TrainError;

/// The environment variable of the pause hook.
pub const PAUSE_VAR: &str = "LUNARLAB_PAUSE_AFTER_EPISODES";

/// How often a paused seed asks whether it was interrupted.
const PAUSE_POLL: Duration = Duration::from_millis(10);

/// One seed's pause: the episode it pauses after, if any, and its label.
pub(crate) struct Pause<'a> {
    after: Option<u64>,
    label: &'a str,
}

impl<'a> Pause<'a> {
    /// Seed `label`'s pause, as [`PAUSE_VAR`] says (read once per process).
    pub(crate) fn of(label: &'a str) -> Result<Self, TrainError> {
        static AFTER: OnceLock<Result<Option<u64>, String>> = OnceLock::new();
        let after = AFTER.get_or_init(|| parse(std::env::var_os(PAUSE_VAR).as_deref()));
        match after {
            Ok(after) => Ok(Pause {
                after: *after,
                label,
            }),
            Err(value) => Err(TrainError::PauseVar {
                var: PAUSE_VAR,
                value: value.clone(),
            }),
        }
    }

    /// Whether a seed that has just trained its episode `episodes` pauses.
    pub(crate) fn is_due(&self, episodes: u64) -> bool {
        self.after == Some(episodes)
    }

    /// Tells `options.progress` that the seed paused, then waits until
    /// `options.interrupted` says so.
    pub(crate) fn wait(&self, options: &TrainOptions) {
        let episodes = self.after.unwrap_or_default();
        options.progress.note(
            self.label,
            &format!("paused after episode {episodes} ({PAUSE_VAR}); waiting for an interrupt"),
        );
        while !(options.interrupted)() {
            std::thread::sleep(PAUSE_POLL);
        }
    }
}

/// The episode [`PAUSE_VAR`]'s `value` names (`None` if unset), or the
/// value itself if it is not a whole number of episodes from 1.
fn parse(value: Option<&OsStr>) -> Result<Option<u64>, String> {
    let Some(value) = value else {
        return Ok(None);
    };
    match value.to_str().map(|v| v.parse::<u64>()) {
        Some(Ok(episodes)) if episodes >= 1 => Ok(Some(episodes)),
        _ => Err(value.to_string_lossy().into_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_whole_number_of_episodes_pauses_and_anything_else_is_refused() {
        assert_eq!(parse(None), Ok(None));
        assert_eq!(parse(Some(OsStr::new("3"))), Ok(Some(3)));
        for bad in ["", "0", "-1", "2.5", "ten", " 3"] {
            assert_eq!(
                parse(Some(OsStr::new(bad))),
                Err(bad.to_string()),
                "{bad:?}"
            );
        }
        let message = TrainError::PauseVar {
            var: PAUSE_VAR,
            value: "ten".into(),
        }
        .to_string();
        assert!(
            message.starts_with("LUNARLAB_PAUSE_AFTER_EPISODES=\"ten\""),
            "{message}"
        );
    }
}
