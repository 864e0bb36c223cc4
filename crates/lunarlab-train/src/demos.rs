//! A run's recorded demonstrations (`guide.demos`): loaded for its
//! environment before anything is written, their file's digest kept in the
//! run folder's `demos.toml`, and every seed refused that would train on a
//! file changed since.

use std::path::Path;
use std::sync::Arc;

use lunarlab_demos::Demos;
use lunarlab_runs::RunDir;
use serde::{Deserialize, Serialize};

use crate::{AgentConfig, TrainError};

/// The run folder's record of its demonstrations.
pub const DEMOS_RECORD: &str = "demos.toml";

/// What a run folder keeps of its demonstrations: the file, its digest and
/// how its episodes were taken.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DemosRecord {
    /// The file, as the configuration gives it.
    pub path: String,
    /// Its SHA-256, in lowercase hex.
    pub sha256: String,
    /// Its episodes.
    pub episodes: usize,
    /// The episodes the run takes (`guide.demo_episodes`, its first ones).
    pub taken: u32,
    /// Of those, the ones replayed through lunarlab's environment (they
    /// had a reset seed): their observations and rewards are lunarlab's.
    pub replayed: usize,
    /// Of those, the ones taken as recorded (no reset seed).
    pub as_recorded: usize,
}

impl DemosRecord {
    /// The record of `demos`, of which the run takes the first `taken`.
    fn of(path: &str, demos: &Demos, taken: u32) -> DemosRecord {
        let used = &demos.episodes[..taken as usize];
        let replayed = used.iter().filter(|e| e.seed.is_some()).count();
        DemosRecord {
            path: path.to_string(),
            sha256: demos.sha256.clone(),
            episodes: demos.episodes.len(),
            taken,
            replayed,
            as_recorded: used.len() - replayed,
        }
    }
}

/// The demonstrations `config` names (`guide.demos`), loaded and checked
/// for its environment, with the record a run folder keeps of them; `None`
/// if it names none.
pub fn load_demos(config: &AgentConfig) -> Result<Option<(Arc<Demos>, DemosRecord)>, TrainError> {
    let Some((path, want)) = config.demos() else {
        return Ok(None);
    };
    let demos = lunarlab_demos::load(Path::new(path), &config.env()).map_err(|source| {
        TrainError::Demos {
            path: path.to_string(),
            source: Box::new(source),
        }
    })?;
    if demos.episodes.len() < want as usize {
        return Err(TrainError::FewDemos {
            path: path.to_string(),
            have: demos.episodes.len(),
            want,
        });
    }
    let record = DemosRecord::of(path, &demos, want);
    Ok(Some((Arc::new(demos), record)))
}

/// Writes `record` into the run folder `dir`.
pub(crate) fn write_record(dir: &RunDir, record: &DemosRecord) -> Result<(), TrainError> {
    Ok(dir.write_toml(DEMOS_RECORD, record)?)
}

/// The demonstrations of the run in `dir` configured by `config`, refused
/// if their file's digest is not the one the folder recorded when the run
/// began (a folder without a record gets one).
pub(crate) fn demos_for_run(
    dir: &RunDir,
    config: &AgentConfig,
) -> Result<Option<Arc<Demos>>, TrainError> {
    let Some((demos, record)) = load_demos(config)? else {
        return Ok(None);
    };
    if !dir.path().join(DEMOS_RECORD).exists() {
        write_record(dir, &record)?;
        return Ok(Some(demos));
    }
    let kept: DemosRecord = dir.read_toml(DEMOS_RECORD)?;
    if kept.sha256 != record.sha256 {
        return Err(TrainError::DemosChanged {
            path: record.path,
            record: dir.path().join(DEMOS_RECORD),
            recorded: kept.sha256,
            now: record.sha256,
        });
    }
    Ok(Some(demos))
}
