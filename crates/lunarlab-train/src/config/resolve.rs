//! The embedded presets, and [`resolve`]: a preset, a file, the protocol,
//! `--algo`, `--heuristic` and `--set` merged in that order into one
//! table, which [`RunConfig`] then parses and validates.

use std::path::Path;

use toml::{Table, Value};

use super::{family_of, Family, Protocol, RunConfig};
use crate::TrainError;

include!(concat!(env!("OUT_DIR"), "/presets.rs"));

/// A training preset by name: its family and TOML text.
pub fn preset(name: &str) -> Result<(Family, &'static str), TrainError> {
    PRESETS
        .iter()
        .find(|(_, preset, _)| *preset == name)
        .map(|&(family, _, text)| {
            let family = match family {
                "tabular" => Family::Tabular,
                "dqn" => Family::Dqn,
                _ => Family::Continuous,
            };
            (family, text)
        })
        .ok_or_else(|| TrainError::UnknownPreset(name.to_string()))
}

/// The key of a preset's own values under a protocol:
/// `[protocols.lunarlab]`, merged over `configs/protocols/`'s file.
const PROTOCOLS_KEY: &str = "protocols";

/// The key naming the preset a preset starts from (it then states only
/// what differs).
const BASE_KEY: &str = "base";

fn bad_protocols(origin: &str, protocol: &str) -> TrainError {
    TrainError::Toml {
        origin: origin.to_string(),
        message: format!(
            "[{PROTOCOLS_KEY}{}] must be a table of keys, e.g. [protocols.lunarlab] with validation.every_steps = 2500",
            if protocol.is_empty() { String::new() } else { format!(".{protocol}") }
        ),
    }
}

/// Preset `name` as a table: its `base` preset's table (recursively) with
/// its own keys merged over it. `seen` holds the names on the way, so a
/// circle of bases is an error, not a hang.
fn preset_table(name: &str, seen: &mut Vec<String>) -> Result<(Family, Table), TrainError> {
    let (family, text) = preset(name)?;
    let origin = format!("preset {name}");
    let mut own = parse_table(text, &origin)?;
    seen.push(name.to_string());
    let Some(base) = own.remove(BASE_KEY) else {
        return Ok((family, own));
    };
    let Value::String(base) = base else {
        return Err(TrainError::Toml {
            origin,
            message: format!("{BASE_KEY} must be a preset's name, e.g. base = \"dqn-strong\""),
        });
    };
    if seen.contains(&base) {
        return Err(TrainError::Toml {
            origin,
            message: format!(
                "{BASE_KEY} = {base:?} makes a circle: {}",
                seen.join(" -> ")
            ),
        });
    }
    let (base_family, mut table) = preset_table(&base, seen)?;
    if base_family != family {
        return Err(TrainError::Toml {
            origin,
            message: format!("{BASE_KEY} = {base:?} is a preset of the other family"),
        });
    }
    merge(&mut table, own);
    Ok((family, table))
}

/// A preset's leading comment, joined into one line.
pub fn leading_comment(text: &str) -> String {
    let words: Vec<&str> = text
        .lines()
        .map_while(|l| l.strip_prefix('#'))
        .flat_map(str::split_whitespace)
        .collect();
    words.join(" ")
}

/// What the command line (or a script) said about the configuration.
#[derive(Debug, Default)]
pub struct Overrides<'a> {
    /// `--preset NAME`.
    pub preset: Option<&'a str>,
    /// `--config FILE`.
    pub file: Option<&'a Path>,
    /// `--protocol paper|lunarlab`, applied over the preset and file.
    pub protocol: Protocol,
    /// `--algo NAME`.
    pub algo: Option<&'a str>,
    /// `--heuristic off|vanishing|potential`.
    pub heuristic: Option<&'a str>,
    /// `--tensorboard DIR`: `log.tensorboard`, applied before `--set`.
    pub tensorboard: Option<&'a Path>,
    /// `--set key=value`, in order.
    pub sets: &'a [String],
}

pub(super) fn parse_table(text: &str, origin: &str) -> Result<Table, TrainError> {
    text.parse::<Table>().map_err(|e| TrainError::Toml {
        origin: origin.to_string(),
        message: e.to_string(),
    })
}

/// Merges `over` into `base`: tables recursively, other values replaced.
pub(super) fn merge(base: &mut Table, over: Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(into)), Value::Table(from)) => merge(into, from),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Sets the dotted `key` (e.g. `heuristic.decay`) to `value`.
pub(super) fn set_path(table: &mut Table, key: &str, value: Value) -> Result<(), TrainError> {
    let bad = |reason: String| TrainError::Set {
        key: key.to_string(),
        reason,
    };
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts
        .pop()
        .filter(|s| !s.is_empty())
        .ok_or_else(|| bad("empty key".into()))?;
    let mut at = table;
    for part in parts {
        let entry = at
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        at = match entry {
            Value::Table(t) => t,
            _ => return Err(bad(format!("{part} is not a table"))),
        };
    }
    at.insert(last.to_string(), value);
    Ok(())
}

/// Parses `--set key=value`: the value as TOML (`0.5`, `true`, `[64, 64]`,
/// `"text"`), or as a bare string when it is not TOML (`vanishing`).
pub(super) fn parse_set(assignment: &str) -> Result<(String, Value), TrainError> {
    let (key, raw) = assignment.split_once('=').ok_or_else(|| TrainError::Set {
        key: assignment.to_string(),
        reason: "expected key=value, e.g. --set learning_rate=1e-3".into(),
    })?;
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()));
    Ok((key.trim().to_string(), value))
}

/// The configuration the overrides describe, validated by the agent crate
/// (unknown keys and out-of-range values are refused with the key's name).
pub fn resolve(o: &Overrides) -> Result<RunConfig, TrainError> {
    let mut sources = Vec::new();
    sources.extend(o.preset.map(|p| format!("preset {p}")));
    sources.extend(o.file.map(|f| f.display().to_string()));
    if o.protocol != Protocol::Paper {
        sources.push(format!("--protocol {}", o.protocol.name()));
    }
    sources.extend(o.algo.map(|a| format!("--algo {a}")));
    sources.extend(o.heuristic.map(|h| format!("--heuristic {h}")));
    sources.extend(
        o.tensorboard
            .map(|d| format!("--tensorboard {}", d.display())),
    );
    sources.extend(o.sets.iter().map(|s| format!("--set {s}")));
    let origin = if sources.is_empty() {
        "the configuration (no preset, file or flag given)".to_string()
    } else {
        format!("the configuration from {}", sources.join(", "))
    };
    let mut table = Table::new();
    let mut family = None;
    if let Some(name) = o.preset {
        let (preset_family, based) = preset_table(name, &mut Vec::new())?;
        table = based;
        family = Some(preset_family);
    }
    if let Some(path) = o.file {
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        merge(&mut table, parse_table(&text, &path.display().to_string())?);
    }
    // A preset's (or file's) own values under a protocol go over the
    // protocol file's, so it can choose its check interval, budget or
    // buffer; under other protocols they are dropped.
    let own = match table.remove(PROTOCOLS_KEY) {
        Some(Value::Table(mut by_protocol)) => match by_protocol.remove(o.protocol.name()) {
            Some(Value::Table(own)) => Some(own),
            Some(_) => return Err(bad_protocols(&origin, o.protocol.name())),
            None => None,
        },
        Some(_) => return Err(bad_protocols(&origin, "")),
        None => None,
    };
    let protocol_family = match (o.algo, table.get("algorithm")) {
        (Some(algo), _) => Some(family_of(algo)?),
        (None, Some(Value::String(name))) => family_of(name).ok(),
        _ => family,
    };
    if let Some(text) = protocol_family.and_then(|f| o.protocol.overrides(f)) {
        let name = format!("configs/protocols/{}", o.protocol.name());
        merge(&mut table, parse_table(text, &name)?);
    }
    if let Some(own) = own {
        merge(&mut table, own);
    }
    if let Some(algo) = o.algo {
        let algo_family = family_of(algo)?;
        if let (Some(preset), Some(f)) = (o.preset, family) {
            if f != algo_family {
                return Err(TrainError::PresetFamily {
                    algo: algo.to_string(),
                    preset: preset.to_string(),
                    family: f.name(),
                });
            }
        }
        table.insert("algorithm".into(), Value::String(algo.into()));
    }
    if let Some(mode) = o.heuristic {
        set_path(&mut table, "heuristic.mode", Value::String(mode.into()))?;
    }
    if let Some(dir) = o.tensorboard {
        let dir = Value::String(dir.to_string_lossy().into_owned());
        set_path(&mut table, "log.tensorboard", dir)?;
    }
    for assignment in o.sets {
        let (key, value) = parse_set(assignment)?;
        set_path(&mut table, &key, value)?;
    }
    RunConfig::from_table(table, &origin)
}
