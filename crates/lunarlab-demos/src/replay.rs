//! [`load`]: an episode file's episodes as [`Demos`], the seeded ones
//! replayed through lunarlab's environment; [`record`]: a policy's episode
//! as a [`RecordedEpisode`].

use std::convert::Infallible;
use std::path::{Path, PathBuf};

use lunarlab_env::{
    play, Action, Episode, LunarLander, LunarLanderConfig, Observation, Pilot, PlayError, Policy,
    Step,
};

use crate::{DemosError, EpisodeFile, RecordedAction, RecordedEpisode};

/// One demonstration episode as a learner takes it: the first observation
/// and every step, with the action that led to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The reset seed, if the file knew it (the episode was then replayed).
    pub seed: Option<u64>,
    /// The reset's observation.
    pub first: Observation,
    /// Each action and the step it gave; the last step ends the episode
    /// (terminated, or truncated: an episode whose actions run out first
    /// is cut there as at a time limit).
    pub steps: Vec<(Action, Step)>,
}

/// A file's demonstrations, loaded for one environment.
#[derive(Debug, Clone, PartialEq)]
pub struct Demos {
    /// The file.
    pub path: PathBuf,
    /// Its SHA-256, in lowercase hex.
    pub sha256: String,
    /// The episodes, in file order.
    pub episodes: Vec<Demonstration>,
}

impl Demos {
    /// Episodes replayed through lunarlab's environment (they had a seed).
    pub fn replayed(&self) -> usize {
        self.episodes.iter().filter(|e| e.seed.is_some()).count()
    }

    /// Episodes taken as recorded (they had no seed).
    pub fn as_recorded(&self) -> usize {
        self.episodes.len() - self.replayed()
    }
}

/// The episode file at `path` as demonstrations in `env`: refused unless
/// it was recorded in `env`; a seeded episode is replayed (and refused if
/// its observations differ before the first leg contact), any other is
/// taken as recorded.
pub fn load(path: &Path, env: &LunarLanderConfig) -> Result<Demos, DemosError> {
    let file = EpisodeFile::read(path)?;
    if file.header.env != *env {
        let json = |c: &LunarLanderConfig| serde_json::to_string(c).expect("a config serialises");
        return Err(DemosError::WrongEnv {
            path: path.to_path_buf(),
            file: json(&file.header.env),
            run: json(env),
        });
    }
    LunarLander::new(*env).map_err(|source| DemosError::Env {
        path: path.to_path_buf(),
        source,
    })?;
    let episodes = file
        .episodes
        .iter()
        .enumerate()
        .map(|(i, e)| {
            check_actions(path, i, e, env)?;
            match e.seed {
                Some(seed) => replayed(path, (i, seed), e, env),
                None => Ok(as_recorded(e)),
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(Demos {
        path: path.to_path_buf(),
        sha256: file.sha256,
        episodes,
    })
}

/// Refuses an episode whose actions are of the other kind than `env`'s, out
/// of range, or more than its time limit.
fn check_actions(
    path: &Path,
    episode: usize,
    e: &RecordedEpisode,
    env: &LunarLanderConfig,
) -> Result<(), DemosError> {
    let bad = |problem: String| DemosError::Shape {
        path: path.to_path_buf(),
        episode,
        problem,
    };
    if e.actions.len() > env.max_episode_steps as usize {
        return Err(bad(format!(
            "{} actions, more than env.max_episode_steps = {}",
            e.actions.len(),
            env.max_episode_steps
        )));
    }
    for (t, action) in e.actions.iter().enumerate() {
        let fits = match action {
            RecordedAction::Discrete(a) => !env.continuous && *a < 4,
            RecordedAction::Continuous(a) => env.continuous && a.iter().all(|x| x.is_finite()),
        };
        if !fits {
            let kind = if env.continuous {
                "two finite throttles"
            } else {
                "0 to 3"
            };
            return Err(bad(format!(
                "action {t} is {action:?}; the run's environment takes {kind}"
            )));
        }
    }
    Ok(())
}

/// Whether an observation shows a leg touching the ground.
fn touching(obs: &Observation) -> bool {
    obs[6] != 0.0 || obs[7] != 0.0
}

/// Episode `index` (reset with `seed`) replayed through lunarlab's
/// environment, its recorded observations checked against the replay's
/// until the first leg contact.
fn replayed(
    path: &Path,
    (index, seed): (usize, u64),
    e: &RecordedEpisode,
    env: &LunarLanderConfig,
) -> Result<Demonstration, DemosError> {
    let actions: Vec<Action> = e.actions.iter().map(|&a| a.into()).collect();
    let mut first = [0.0; 8];
    let mut steps = Vec::with_capacity(actions.len());
    let episode = Episode {
        config: *env,
        seed,
        pilot: Pilot::Replay(actions),
    };
    play::<Infallible>(
        episode,
        |_, obs| {
            first = *obs;
            Ok(())
        },
        |_, action, step| {
            steps.push((*action, *step));
            Ok(())
        },
    )
    .map_err(|err| match err {
        PlayError::Step(source) => DemosError::Replay {
            path: path.to_path_buf(),
            episode: index,
            seed,
            source,
        },
        PlayError::Config(source) => DemosError::Env {
            path: path.to_path_buf(),
            source,
        },
        PlayError::Callback(never) => match never {},
    })?;
    let ours = std::iter::once(first).chain(steps.iter().map(|(_, s)| s.obs));
    for (step, (recorded, replayed)) in e.observations.iter().zip(ours).enumerate() {
        if touching(recorded) || touching(&replayed) {
            break;
        }
        if *recorded != replayed {
            return Err(DemosError::Differs {
                path: path.to_path_buf(),
                episode: index,
                seed,
                step,
                recorded: *recorded,
                replayed,
            });
        }
    }
    cut_at_end(&mut steps);
    Ok(Demonstration {
        seed: Some(seed),
        first,
        steps,
    })
}

/// Marks the last step truncated when it did not end the episode (the
/// recording stopped there).
fn cut_at_end(steps: &mut [(Action, Step)]) {
    if let Some((_, last)) = steps.last_mut() {
        if !last.terminated && !last.truncated {
            last.truncated = true;
        }
    }
}

/// The engines' throttles an action asks for, as gymnasium computes them:
/// (main, side).
fn throttles(action: Action) -> (f64, f64) {
    match action {
        Action::Discrete(2) => (1.0, 0.0),
        Action::Discrete(1 | 3) => (0.0, 1.0),
        Action::Discrete(_) => (0.0, 0.0),
        Action::Continuous([main, side]) => {
            let m = if main > 0.0 {
                (main.clamp(0.0, 1.0) + 1.0) / 2.0
            } else {
                0.0
            };
            let s = if side.abs() > 0.5 {
                side.abs().clamp(0.5, 1.0)
            } else {
                0.0
            };
            (m, s)
        }
    }
}

/// An episode without a seed, as recorded.
fn as_recorded(e: &RecordedEpisode) -> Demonstration {
    let last = e.actions.len() - 1;
    let mut steps: Vec<(Action, Step)> = e
        .actions
        .iter()
        .enumerate()
        .map(|(t, &a)| {
            let action = Action::from(a);
            let (main_power, side_power) = throttles(action);
            let step = Step {
                obs: e.observations[t + 1],
                reward: e.rewards[t],
                terminated: t == last && e.terminated,
                truncated: t == last && e.truncated,
                termination: None,
                main_power,
                side_power,
            };
            (action, step)
        })
        .collect();
    cut_at_end(&mut steps);
    Demonstration {
        seed: None,
        first: e.observations[0],
        steps,
    }
}

/// One episode of `policy` in `env` reset with `seed`, as a file records it.
pub fn record(
    env: &LunarLanderConfig,
    seed: u64,
    policy: &mut dyn Policy,
) -> Result<RecordedEpisode, DemosError> {
    let mut out = RecordedEpisode {
        seed: Some(seed),
        actions: Vec::new(),
        observations: Vec::new(),
        rewards: Vec::new(),
        terminated: false,
        truncated: false,
    };
    let episode = Episode {
        config: *env,
        seed,
        pilot: Pilot::Policy(Box::new(policy)),
    };
    let mut first = [0.0; 8];
    let played = play::<Infallible>(
        episode,
        |_, obs| {
            first = *obs;
            Ok(())
        },
        |_, action, step| {
            out.actions.push((*action).into());
            out.observations.push(step.obs);
            out.rewards.push(step.reward);
            (out.terminated, out.truncated) = (step.terminated, step.truncated);
            Ok(())
        },
    );
    played.map_err(|source| DemosError::Record { seed, source })?;
    out.observations.insert(0, first);
    Ok(out)
}
