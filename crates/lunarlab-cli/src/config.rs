//! Resolving a training configuration from a preset, a TOML file, `--algo`,
//! `--heuristic` and `--set key=value` overrides, in that order; the agent
//! crate then validates the result (unknown keys and out-of-range values are
//! refused with the key's name).

use std::path::Path;

use anyhow::{bail, Context, Result};
use toml::{Table, Value};

use crate::agents::{Family, ALGORITHMS};

include!(concat!(env!("OUT_DIR"), "/presets.rs"));

/// A preset by name: its family and TOML text.
pub fn preset(name: &str) -> Result<(Family, &'static str)> {
    for &(family, preset, text) in PRESETS {
        if preset == name {
            let family = if family == "tabular" {
                Family::Tabular
            } else {
                Family::Dqn
            };
            return Ok((family, text));
        }
    }
    bail!("unknown preset {name:?}; `lunarlab presets` lists them")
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

/// A preset's leading comment, cut to at most 100 characters, as its
/// one-line description in `lunarlab presets`.
pub fn describe(text: &str) -> String {
    let line = leading_comment(text);
    match line.char_indices().nth(100) {
        Some((cut, _)) => format!("{}...", &line[..cut]),
        None => line,
    }
}

/// What the command line said about the configuration.
#[derive(Debug, Default)]
pub struct Overrides<'a> {
    /// `--preset NAME`.
    pub preset: Option<&'a str>,
    /// `--config FILE`.
    pub file: Option<&'a Path>,
    /// `--algo NAME`.
    pub algo: Option<&'a str>,
    /// `--heuristic off|vanishing|potential`.
    pub heuristic: Option<&'a str>,
    /// `--set key=value`, in order.
    pub sets: &'a [String],
}

/// The resolved configuration: family, algorithm name and TOML text.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The `--algo` name.
    pub algo: String,
    /// The heuristic mode it ended with.
    pub heuristic: String,
    /// The full TOML configuration.
    pub toml: String,
}

fn parse_table(text: &str, origin: &str) -> Result<Table> {
    text.parse::<Table>()
        .with_context(|| format!("{origin} is not valid TOML"))
}

/// Merges `over` into `base`: tables recursively, other values replaced.
fn merge(base: &mut Table, over: Table) {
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
fn set_path(table: &mut Table, key: &str, value: Value) -> Result<()> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts
        .pop()
        .filter(|s| !s.is_empty())
        .with_context(|| format!("--set {key:?}: empty key"))?;
    let mut at = table;
    for part in parts {
        let entry = at
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        at = match entry {
            Value::Table(t) => t,
            _ => bail!("--set {key}: {part} is not a table"),
        };
    }
    at.insert(last.to_string(), value);
    Ok(())
}

/// Parses `--set key=value`: the value as TOML (`0.5`, `true`, `[64, 64]`,
/// `"text"`), or as a bare string when it is not TOML (`vanishing`).
fn parse_set(assignment: &str) -> Result<(String, Value)> {
    let (key, raw) = assignment.split_once('=').with_context(|| {
        format!("--set {assignment:?}: expected key=value, e.g. --set learning_rate=1e-3")
    })?;
    let key = key.trim();
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()));
    Ok((key.to_string(), value))
}

fn family_of_algo(algo: &str) -> Result<(Family, &'static str)> {
    ALGORITHMS
        .iter()
        .find(|(name, _, _)| *name == algo)
        .map(|&(_, family, value)| (family, value))
        .with_context(|| {
            let names: Vec<&str> = ALGORITHMS.iter().map(|a| a.0).collect();
            format!(
                "unknown --algo {algo:?}; choose one of {}",
                names.join(", ")
            )
        })
}

/// Resolves the configuration and validates it with the agent crate.
pub fn resolve(o: &Overrides) -> Result<Resolved> {
    let mut table = Table::new();
    let mut family = None;
    if let Some(name) = o.preset {
        let (preset_family, text) = preset(name)?;
        table = parse_table(text, &format!("preset {name}"))?;
        family = Some(preset_family);
    }
    if let Some(path) = o.file {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        merge(&mut table, parse_table(&text, &path.display().to_string())?);
    }
    if let Some(algo) = o.algo {
        let (algo_family, value) = family_of_algo(algo)?;
        if family.is_some_and(|f| f != algo_family) {
            bail!(
                "--algo {algo} does not fit preset {:?} (a {:?} preset)",
                o.preset.unwrap_or(""),
                family.unwrap()
            );
        }
        family = Some(algo_family);
        table.insert(
            algo_family.algorithm_key().into(),
            Value::String(value.into()),
        );
    }
    let family = match family {
        Some(f) => f,
        None if table.contains_key("target_rule") => Family::Dqn,
        None if table.contains_key("algorithm") => Family::Tabular,
        None => bail!("say which algorithm to train: --algo NAME, or --preset NAME (`lunarlab presets` lists them)"),
    };
    if let Some(mode) = o.heuristic {
        set_path(
            &mut table,
            &format!("{}.mode", family.heuristic_table()),
            Value::String(mode.into()),
        )?;
    }
    for assignment in o.sets {
        let (key, value) = parse_set(assignment)?;
        set_path(&mut table, &key, value)?;
    }
    let toml = toml::to_string(&table).context("cannot write the resolved config")?;
    family.check_config(&toml, "the resolved config")?;
    let algo_value = table.get(family.algorithm_key()).and_then(Value::as_str);
    let algo = ALGORITHMS
        .iter()
        .find(|(_, f, value)| *f == family && Some(*value) == algo_value)
        .map(|a| a.0)
        .unwrap_or(match family {
            Family::Tabular => "q-learning",
            Family::Dqn => "dqn",
        })
        .to_string();
    let heuristic = table
        .get(family.heuristic_table())
        .and_then(|t| t.get("mode"))
        .and_then(Value::as_str)
        .unwrap_or("off")
        .to_string();
    Ok(Resolved {
        algo,
        heuristic,
        toml,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_parse_as_toml_or_strings() {
        assert_eq!(
            parse_set("a.b=0.5").unwrap(),
            ("a.b".into(), Value::Float(0.5))
        );
        assert_eq!(
            parse_set("mode=vanishing").unwrap().1,
            Value::String("vanishing".into())
        );
        assert_eq!(
            parse_set("hidden=[64, 32]")
                .unwrap()
                .1
                .as_array()
                .unwrap()
                .len(),
            2
        );
        assert!(parse_set("nokey").is_err());
    }

    #[test]
    fn later_sources_win_and_tables_merge() {
        let mut base = parse_table("a = 1\n[t]\nx = 1\ny = 2\n", "base").unwrap();
        merge(&mut base, parse_table("[t]\ny = 3\n", "over").unwrap());
        set_path(&mut base, "t.z", Value::Integer(4)).unwrap();
        assert_eq!(
            toml::to_string(&base).unwrap(),
            "a = 1\n\n[t]\nx = 1\ny = 3\nz = 4\n"
        );
    }
}
