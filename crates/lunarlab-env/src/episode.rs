//! [`play`]: one episode from a reset seed, flown by a policy or by
//! replayed actions, with a callback after the reset and after every step.
//! The one loop behind `lunarlab rollout`, `lunarlab render`, the report's
//! GIFs and strips, every held-out evaluation and the fit of the
//! controller's value, so they all fly the same episode.

use thiserror::Error;

use crate::{Action, EnvError, LunarLander, LunarLanderConfig, Observation, Policy, Step};

/// Who flies an episode.
pub enum Pilot<'a> {
    /// A policy picks every action (a scripted one, or a trained agent).
    Policy(Box<dyn Policy + 'a>),
    /// Recorded actions, in order; the episode stops early when they run
    /// out, and extra ones are ignored.
    Replay(Vec<Action>),
}

/// A [`Pilot`] in flight: replayed actions are taken one by one.
enum Flying<'a> {
    Policy(Box<dyn Policy + 'a>),
    Replay(std::vec::IntoIter<Action>),
}

/// One episode to play: the environment, the seed it is reset with (as
/// `env.reset(seed=S)` in gymnasium) and who flies it.
pub struct Episode<'a> {
    /// The environment's configuration.
    pub config: LunarLanderConfig,
    /// The reset seed.
    pub seed: u64,
    /// Who picks the actions.
    pub pilot: Pilot<'a>,
}

/// An action the environment refused, with the step it was meant for (the
/// first step is 1), since the environment's own error cannot know it.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("step {step}")]
pub struct StepError {
    /// The step the action was meant for.
    pub step: u32,
    /// Why the environment refused it.
    #[source]
    pub source: EnvError,
}

/// Why [`play`] stopped before the episode ended: the environment could
/// not be built or refused an action, or a callback failed with its own
/// error `E`.
#[derive(Debug, Error)]
pub enum PlayError<E> {
    /// The configuration is out of range.
    #[error(transparent)]
    Config(EnvError),
    /// The environment refused an action.
    #[error(transparent)]
    Step(StepError),
    /// A callback failed.
    #[error(transparent)]
    Callback(E),
}

impl PlayError<std::convert::Infallible> {
    /// The environment's error behind a play whose callbacks cannot fail:
    /// its configuration's, or the refused action's (whose step the caller
    /// does not need).
    pub fn into_env_error(self) -> EnvError {
        match self {
            PlayError::Config(err) | PlayError::Step(StepError { source: err, .. }) => err,
            PlayError::Callback(never) => match never {},
        }
    }
}

/// Plays `episode`, calling `on_reset` with the environment and its first
/// observation and `on_step` with the environment, the action and its step
/// after every step. Stops when the episode ends (terminated or truncated)
/// or the replayed actions run out; a failing callback stops it at once.
pub fn play<E>(
    episode: Episode,
    mut on_reset: impl FnMut(&LunarLander, &Observation) -> Result<(), E>,
    mut on_step: impl FnMut(&LunarLander, &Action, &Step) -> Result<(), E>,
) -> Result<(), PlayError<E>> {
    let Episode {
        config,
        seed,
        pilot,
    } = episode;
    let mut env = LunarLander::new(config).map_err(PlayError::Config)?;
    let mut pilot = match pilot {
        Pilot::Policy(policy) => Flying::Policy(policy),
        Pilot::Replay(actions) => Flying::Replay(actions.into_iter()),
    };
    let mut obs = env.reset(Some(seed));
    on_reset(&env, &obs).map_err(PlayError::Callback)?;
    loop {
        let action = match &mut pilot {
            Flying::Policy(policy) => policy.act(&obs),
            Flying::Replay(actions) => match actions.next() {
                Some(action) => action,
                None => return Ok(()),
            },
        };
        let step = env.step(action).map_err(|source| {
            PlayError::Step(StepError {
                step: env.elapsed_steps() + 1,
                source,
            })
        })?;
        on_step(&env, &action, &step).map_err(PlayError::Callback)?;
        if step.done() {
            return Ok(());
        }
        obs = step.obs;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BaselinePolicy;
    use crate::ConfigError;

    fn replay(actions: Vec<Action>) -> Episode<'static> {
        Episode {
            config: LunarLanderConfig::default(),
            seed: 0,
            pilot: Pilot::Replay(actions),
        }
    }

    #[test]
    fn a_replay_stops_when_its_actions_run_out() {
        let mut steps = 0;
        play::<()>(
            replay(vec![Action::Discrete(0); 3]),
            |_, _| Ok(()),
            |env, _, _| {
                steps += 1;
                assert_eq!(env.elapsed_steps(), steps);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(steps, 3);
    }

    #[test]
    fn a_refused_action_names_its_step() {
        let actions = vec![Action::Discrete(0), Action::Discrete(7)];
        let err = play::<()>(replay(actions), |_, _| Ok(()), |_, _, _| Ok(())).unwrap_err();
        assert!(matches!(
            err,
            PlayError::Step(StepError {
                step: 2,
                source: EnvError::DiscreteActionOutOfRange(7)
            })
        ));
    }

    #[test]
    fn a_policy_flies_until_the_episode_ends_and_a_callback_error_stops_it() {
        let heuristic = || Episode {
            config: LunarLanderConfig::default(),
            seed: 0,
            pilot: Pilot::Policy(Box::new(BaselinePolicy::heuristic(false))),
        };
        let mut done = false;
        play::<()>(
            heuristic(),
            |_, _| Ok(()),
            |_, _, step| {
                assert!(!done, "a step after the episode ended");
                done = step.done();
                Ok(())
            },
        )
        .unwrap();
        assert!(done);
        let err = play(heuristic(), |_, _| Err("no"), |_, _, _| Ok(())).unwrap_err();
        assert!(matches!(err, PlayError::Callback("no")));
    }

    #[test]
    fn a_bad_config_is_refused_before_the_reset() {
        let mut episode = replay(Vec::new());
        episode.config.gravity = 1.0;
        let err = play::<()>(episode, |_, _| panic!("reset"), |_, _, _| Ok(())).unwrap_err();
        assert!(matches!(
            err,
            PlayError::Config(EnvError::Config(ConfigError { ref key, .. })) if key == "gravity"
        ));
    }
}
