//! A seed's TensorBoard scalars (`[log] tensorboard`): one event file per
//! seed in `DIR/seed-N/`, and the marks that let a resumed seed cut it
//! back to its checkpoint.
//!
//! Each save of the seed (see [`super::Run::save`]) first flushes the
//! event file and records its length in the seed folder's
//! `tensorboard.json`, keyed by the episodes and validation checks saved,
//! then writes the logs and the checkpoint. The last few marks are kept,
//! so whichever of the logs and the checkpoint a crash or SIGKILL left on
//! disk, the state the seed resumes with has a mark, and the event file is
//! cut back to it: no step is written twice or lost.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use lunarlab_episode::EpisodeLog;
use lunarlab_runs::{RunDir, ValidationRow};
use lunarlab_tensorboard::EventWriter;
use serde::{Deserialize, Serialize};

use crate::TrainError;

/// The marks file in a seed folder.
pub const TENSORBOARD_MARKS: &str = "tensorboard.json";

/// How many saves' marks are kept: enough for a crash between any two
/// writes of one save.
const MARKS_KEPT: usize = 3;

/// How long scalars may wait in memory between checkpoints, so TensorBoard
/// shows a run as it trains.
const FLUSH_EVERY: Duration = Duration::from_secs(5);

/// The event file's length when the seed had trained `episodes` episodes
/// with `checks` validation checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct Mark {
    episodes: u64,
    checks: usize,
    bytes: u64,
}

/// `tensorboard.json`: the seed's event file and its last marks.
#[derive(Debug, Serialize, Deserialize)]
struct Marks {
    events: PathBuf,
    marks: Vec<Mark>,
}

/// A seed's event file while it trains.
pub(super) struct Scalars {
    writer: EventWriter,
    marks: Vec<Mark>,
    opened: Instant,
    flushed: Instant,
    /// Env steps when the file was opened (steps per second count from it).
    first_steps: u64,
}

fn write_error(path: PathBuf) -> impl FnOnce(std::io::Error) -> TrainError {
    move |source| TrainError::Write { path, source }
}

impl Scalars {
    /// The event file of seed `seed` of a run that logs to `dir`, for a seed
    /// that has trained `episodes` episodes (`env_steps` env steps) with
    /// `checks` checks: a new file if `tensorboard.json` names none, else
    /// the file it names, cut back to its mark for that state (a new file
    /// if the file is gone).
    pub(super) fn open(
        run_dir: &RunDir,
        dir: &std::path::Path,
        seed: u64,
        (episodes, checks, env_steps): (u64, usize, u64),
    ) -> Result<Scalars, TrainError> {
        let marks_name = format!("seed-{seed}/{TENSORBOARD_MARKS}");
        let marks_path = run_dir.path().join(&marks_name);
        let create = || {
            let seed_dir = dir.join(format!("seed-{seed}"));
            EventWriter::create(&seed_dir).map_err(write_error(seed_dir))
        };
        let (writer, marks) = if marks_path.exists() {
            let Marks { events, marks } = run_dir.read_json(&marks_name)?;
            let mark = marks
                .iter()
                .find(|m| (m.episodes, m.checks) == (episodes, checks))
                .ok_or(TrainError::NoTensorboardMark {
                    marks: marks_path,
                    episodes,
                    checks,
                })?;
            if events.exists() {
                let writer =
                    EventWriter::resume(&events, mark.bytes).map_err(write_error(events))?;
                (writer, marks)
            } else {
                (create()?, Vec::new())
            }
        } else {
            (create()?, Vec::new())
        };
        let now = Instant::now();
        let mut scalars = Scalars {
            writer,
            marks,
            opened: now,
            flushed: now,
            first_steps: env_steps,
        };
        // A seed that starts afresh has a mark at once, so that one
        // killed before its first checkpoint starts this file over.
        scalars.mark(run_dir, seed, (episodes, checks))?;
        Ok(scalars)
    }

    /// The scalars of one training episode at its env steps: return,
    /// length, epsilon, the updates' mean TD loss and mean Q when updates
    /// ran, and env steps per second since the file was opened.
    pub(super) fn episode(&mut self, row: &EpisodeLog) -> Result<(), TrainError> {
        let seconds = self.opened.elapsed().as_secs_f64();
        let steps = row.env_steps.saturating_sub(self.first_steps) as f64;
        let mut values = vec![
            ("episode/return", row.score as f32),
            ("episode/length", row.length as f32),
            ("episode/epsilon", row.epsilon as f32),
        ];
        values.extend(row.loss.map(|l| ("train/loss", l as f32)));
        values.extend(row.mean_q.map(|q| ("train/mean_q", q as f32)));
        if seconds > 0.0 {
            values.push(("time/steps_per_second", (steps / seconds) as f32));
        }
        self.write(row.env_steps, &values)
    }

    /// The scalars of one validation check at its env steps: its mean
    /// score and success rate.
    pub(super) fn check(&mut self, row: &ValidationRow) -> Result<(), TrainError> {
        let values = [
            ("validation/score", row.score as f32),
            ("validation/success", row.success as f32),
        ];
        self.write(row.env_steps, &values)
    }

    fn write(&mut self, step: u64, values: &[(&str, f32)]) -> Result<(), TrainError> {
        let path = self.writer.path().to_path_buf();
        self.writer
            .scalars(step, values)
            .map_err(write_error(path.clone()))?;
        if self.flushed.elapsed() >= FLUSH_EVERY {
            self.writer.flush().map_err(write_error(path))?;
            self.flushed = Instant::now();
        }
        Ok(())
    }

    /// Flushes the event file and records its length for the state of
    /// `episodes` episodes and `checks` checks in `tensorboard.json`
    /// (written atomically), before that state's logs and checkpoint.
    pub(super) fn mark(
        &mut self,
        run_dir: &RunDir,
        seed: u64,
        (episodes, checks): (u64, usize),
    ) -> Result<(), TrainError> {
        let path = self.writer.path().to_path_buf();
        let bytes = self.writer.flush().map_err(write_error(path.clone()))?;
        self.flushed = Instant::now();
        let mark = Mark {
            episodes,
            checks,
            bytes,
        };
        self.marks
            .retain(|m| (m.episodes, m.checks) != (episodes, checks));
        self.marks.push(mark);
        let excess = self.marks.len().saturating_sub(MARKS_KEPT);
        self.marks.drain(..excess);
        let events = std::path::absolute(&path).map_err(write_error(path))?;
        let marks = Marks {
            events,
            marks: self.marks.clone(),
        };
        run_dir.write_json(format!("seed-{seed}/{TENSORBOARD_MARKS}"), &marks)?;
        Ok(())
    }
}
