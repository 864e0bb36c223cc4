//! The `[log]` table: where a run writes logs beside its run folder's
//! CSV and JSONL tables (TensorBoard scalars).

use std::path::PathBuf;

use lunarlab_env::ConfigError;
use toml::{Table, Value};

use crate::TrainError;

/// The `[log]` table. Absent (or empty) it writes nothing and is left
/// out of `config.toml`, so a run without it has the folder it had before
/// the table existed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Log {
    /// `log.tensorboard`: the folder TensorBoard scalars go to, one run per
    /// seed (`DIR/seed-N/events.out.tfevents.*`); relative to the
    /// directory training starts in. Kept outside the run folder: event
    /// files hold wall times, which differ from run to run.
    pub tensorboard: Option<PathBuf>,
}

impl Log {
    /// Parses the `[log]` table, refusing an unknown key or a value that is
    /// not a path, naming the key and the value. `tensorboard = ""` is off
    /// (so `--set log.tensorboard=""` turns off a file's folder).
    pub(super) fn from_value(value: Value) -> Result<Log, TrainError> {
        let Value::Table(table) = value else {
            return Err(TrainError::Range(ConfigError::new(
                "log",
                value,
                "a table, e.g. [log] with tensorboard = \"tb\"",
            )));
        };
        let mut log = Log::default();
        for (key, value) in table {
            match (key.as_str(), value) {
                ("tensorboard", Value::String(dir)) if dir.is_empty() => {
                    log.tensorboard = None;
                }
                ("tensorboard", Value::String(dir)) if !dir.trim().is_empty() => {
                    log.tensorboard = Some(PathBuf::from(dir));
                }
                ("tensorboard", value) => {
                    return Err(TrainError::Range(ConfigError::new(
                        "log.tensorboard",
                        value,
                        "a folder's path as a string, e.g. \"tb\" (\"\": off)",
                    )))
                }
                (other, value) => {
                    return Err(TrainError::Range(ConfigError::new(
                        format!("log.{other}"),
                        value,
                        "no such key; [log] has tensorboard",
                    )))
                }
            }
        }
        Ok(log)
    }

    /// The table as `config.toml` holds it; `None` when it sets nothing.
    pub(super) fn to_value(&self) -> Option<Value> {
        let dir = self.tensorboard.as_ref()?;
        let mut table = Table::new();
        table.insert(
            "tensorboard".into(),
            Value::String(dir.to_string_lossy().into_owned()),
        );
        Some(Value::Table(table))
    }
}
