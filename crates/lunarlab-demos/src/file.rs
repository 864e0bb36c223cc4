//! lunarlab's episode file: JSON Lines, a header line then one line per
//! episode ([`Header`], [`RecordedEpisode`]), read and written whole.

use std::path::Path;

use lunarlab_env::{Action, LunarLanderConfig, Observation};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::DemosError;

/// The header's `format`.
pub const FORMAT: &str = "lunarlab-demos";

/// The header's `version`: this build reads and writes version 1.
pub const VERSION: u32 = 1;

/// The first line of an episode file: what it is and the environment its
/// episodes were flown in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The environment, as a run's `[env]` table (its defaults for keys
    /// left out).
    pub env: LunarLanderConfig,
    /// Who flew the episodes (free text, for people).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub source: String,
}

impl Header {
    /// The header of a file of episodes flown in `env` by `source`.
    pub fn new(env: LunarLanderConfig, source: &str) -> Header {
        Header {
            format: FORMAT.to_string(),
            version: VERSION,
            env,
            source: source.to_string(),
        }
    }
}

/// One recorded action: a discrete action's number, or the two
/// continuous throttles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RecordedAction {
    /// 0 noop, 1 left engine, 2 main engine, 3 right engine.
    Discrete(u8),
    /// Main and lateral throttle, each in [-1, 1].
    Continuous([f64; 2]),
}

impl From<RecordedAction> for Action {
    fn from(action: RecordedAction) -> Action {
        match action {
            RecordedAction::Discrete(a) => Action::Discrete(a),
            RecordedAction::Continuous(a) => Action::Continuous(a),
        }
    }
}

impl From<Action> for RecordedAction {
    fn from(action: Action) -> RecordedAction {
        match action {
            Action::Discrete(a) => RecordedAction::Discrete(a),
            Action::Continuous(a) => RecordedAction::Continuous(a),
        }
    }
}

/// One episode line: `T` actions, the `T + 1` observations from the
/// reset's to the last step's, the `T` rewards, and how the last step
/// ended it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedEpisode {
    /// The reset seed (`env.reset(seed=S)`), if known: the episode is then
    /// replayed through lunarlab's environment.
    pub seed: Option<u64>,
    /// The actions, in order.
    pub actions: Vec<RecordedAction>,
    /// The observations: the reset's, then each step's.
    pub observations: Vec<Observation>,
    /// Each step's reward.
    pub rewards: Vec<f64>,
    /// The last step ended the episode in a terminal state.
    pub terminated: bool,
    /// The last step reached the time limit (or the recording stopped).
    pub truncated: bool,
}

/// An episode file as read: its header, its episodes and the SHA-256 of
/// its bytes, in lowercase hex.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeFile {
    /// The first line.
    pub header: Header,
    /// The episode lines, in order.
    pub episodes: Vec<RecordedEpisode>,
    /// The SHA-256 of the file's bytes.
    pub sha256: String,
}

/// The SHA-256 of `bytes`, in lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl EpisodeFile {
    /// Reads the episode file at `path`: a header of this format and
    /// version, then at least one episode whose lengths agree.
    pub fn read(path: &Path) -> Result<EpisodeFile, DemosError> {
        let hdf5 = path.extension().is_some_and(|e| e == "hdf5" || e == "h5");
        if path.is_dir() || hdf5 {
            return Err(DemosError::Minari {
                path: path.to_path_buf(),
            });
        }
        let bytes = std::fs::read(path).map_err(|source| DemosError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let text = std::str::from_utf8(&bytes).map_err(|_| DemosError::NotText {
            path: path.to_path_buf(),
        })?;
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, line)| !line.trim().is_empty());
        let header = match lines.next() {
            Some((n, line)) => parse_header(path, n + 1, line)?,
            None => return Err(DemosError::Empty(path.to_path_buf())),
        };
        let mut episodes = Vec::new();
        for (n, line) in lines {
            let episode: RecordedEpisode =
                serde_json::from_str(line).map_err(|source| DemosError::Line {
                    path: path.to_path_buf(),
                    line: n + 1,
                    source,
                })?;
            check_lengths(path, episodes.len(), &episode)?;
            episodes.push(episode);
        }
        if episodes.is_empty() {
            return Err(DemosError::Empty(path.to_path_buf()));
        }
        Ok(EpisodeFile {
            header,
            episodes,
            sha256: sha256_hex(&bytes),
        })
    }

    /// The file's bytes: the header line, then one line per episode.
    pub fn to_bytes(header: &Header, episodes: &[RecordedEpisode]) -> Vec<u8> {
        let mut out = serde_json::to_vec(header).expect("a header serialises");
        out.push(b'\n');
        for episode in episodes {
            serde_json::to_writer(&mut out, episode).expect("an episode serialises");
            out.push(b'\n');
        }
        out
    }

    /// Writes `episodes` flown in `header.env` to `path`, atomically.
    pub fn write(
        path: &Path,
        header: &Header,
        episodes: &[RecordedEpisode],
    ) -> Result<(), DemosError> {
        lunarlab_io::write_atomic(path, &EpisodeFile::to_bytes(header, episodes)).map_err(
            |source| DemosError::Write {
                path: path.to_path_buf(),
                source,
            },
        )
    }
}

/// The header on line `line`, refused unless it is this format's.
fn parse_header(path: &Path, line: usize, text: &str) -> Result<Header, DemosError> {
    let header: Header = serde_json::from_str(text).map_err(|source| DemosError::Header {
        path: path.to_path_buf(),
        line,
        source,
    })?;
    if header.format != FORMAT || header.version != VERSION {
        return Err(DemosError::Format {
            path: path.to_path_buf(),
            format: header.format,
            version: header.version,
        });
    }
    Ok(header)
}

/// Refuses an episode whose observations or rewards do not fit its actions.
fn check_lengths(path: &Path, index: usize, e: &RecordedEpisode) -> Result<(), DemosError> {
    let steps = e.actions.len();
    let problem = if steps == 0 {
        Some("no actions".to_string())
    } else if e.observations.len() != steps + 1 {
        Some(format!(
            "{} observations for {steps} actions (one more is needed: the reset's)",
            e.observations.len()
        ))
    } else if e.rewards.len() != steps {
        Some(format!("{} rewards for {steps} actions", e.rewards.len()))
    } else {
        None
    };
    match problem {
        Some(problem) => Err(DemosError::Shape {
            path: path.to_path_buf(),
            episode: index,
            problem,
        }),
        None => Ok(()),
    }
}
