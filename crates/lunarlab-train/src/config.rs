//! The configuration of a training run, parsed once into typed values: an
//! [`AgentConfig`] (tabular or DQN, the agent crate's own struct) and the
//! run's [`StopRule`], together a [`RunConfig`]. [`resolve`] builds one
//! from a preset, a TOML file, `--algo`, `--heuristic` and `--set
//! key=value` overrides, in that order; the agent crate validates it, and
//! the result is what `config.toml` holds and what every later reader gets.
//!
//! Both families speak one vocabulary: `algorithm`, `episodes`,
//! `[heuristic]`, `[env]` and `[stop]` mean the same thing in each.

use std::path::Path;

use lunarlab_dqn::DqnConfig;
use lunarlab_env::{ConfigError, LunarLanderConfig};
use lunarlab_shaping::HeuristicConfig;
use lunarlab_tabular::TabularConfig;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::TrainError;

include!(concat!(env!("OUT_DIR"), "/presets.rs"));

/// Which agent crate trains an algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Tile-coded Q-learning, SARSA, Monte Carlo (`lunarlab-tabular`).
    Tabular,
    /// DQN, Double DQN, Clipped Double Q (`lunarlab-dqn`).
    Dqn,
}

impl Family {
    /// Its name in preset folders and messages.
    pub fn name(self) -> &'static str {
        match self {
            Family::Tabular => "tabular",
            Family::Dqn => "dqn",
        }
    }
}

/// Every algorithm, as `--algo` and the configuration's `algorithm` name
/// it, and its family.
pub const ALGORITHMS: [(&str, Family); 8] = [
    ("q-learning", Family::Tabular),
    ("sarsa", Family::Tabular),
    ("mc-first-visit", Family::Tabular),
    ("mc-every-visit", Family::Tabular),
    ("dqn", Family::Dqn),
    ("double-dqn", Family::Dqn),
    ("double-dqn-paper", Family::Dqn),
    ("clipped-dqn", Family::Dqn),
];

/// Every algorithm name, for messages.
pub(crate) fn algorithm_names() -> String {
    let names: Vec<&str> = ALGORITHMS.iter().map(|(name, _)| *name).collect();
    names.join(", ")
}

/// The family of an algorithm name (`clipped-double-q`, the name Clipped
/// DQN had before, is still understood).
pub fn family_of(algorithm: &str) -> Result<Family, TrainError> {
    let algorithm = match algorithm {
        "clipped-double-q" => "clipped-dqn",
        name => name,
    };
    ALGORITHMS
        .iter()
        .find(|(name, _)| *name == algorithm)
        .map(|&(_, family)| family)
        .ok_or_else(|| TrainError::UnknownAlgorithm(algorithm.to_string()))
}

/// When a run stops training, besides its episode budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopKind {
    /// Train the whole budget of `episodes`.
    Budget,
    /// The paper's early stop: at the first episode whose trailing
    /// `window`-episode mean training return reaches `threshold`.
    Paper,
    /// A fixed budget of environment steps: stop after the episode that
    /// reaches `env_steps`.
    EnvSteps,
    /// Stop once `checks` greedy validations in a row score at least
    /// `threshold` (needs `[validation]`).
    Validated,
}

/// The `[stop]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopRule {
    /// Which rule.
    pub rule: StopKind,
    /// The score the paper rule's training mean, or the validated rule's
    /// validation scores, must reach (the paper's base code: 200).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// The paper rule's window, in episodes (its base code: 100).
    #[serde(default = "default_window")]
    pub window: usize,
    /// The env-steps rule's budget.
    #[serde(default = "default_env_steps")]
    pub env_steps: u64,
    /// The validated rule's number of checks in a row.
    #[serde(default = "default_checks")]
    pub checks: usize,
}

fn default_threshold() -> f64 {
    200.0
}

fn default_window() -> usize {
    100
}

fn default_env_steps() -> u64 {
    500_000
}

fn default_checks() -> usize {
    3
}

impl StopRule {
    /// What a family does when `[stop]` is not given: the deep agents stop
    /// as the paper's base code does, the tabular ones train their budget
    /// (the paper's tables train 5000 episodes).
    pub fn default_for(family: Family) -> StopRule {
        StopRule {
            rule: match family {
                Family::Tabular => StopKind::Budget,
                Family::Dqn => StopKind::Paper,
            },
            threshold: default_threshold(),
            window: default_window(),
            env_steps: default_env_steps(),
            checks: default_checks(),
        }
    }

    fn validate(&self, validation: &Validation) -> Result<(), TrainError> {
        let range = |key, value: String, allowed| {
            Err(TrainError::Range(ConfigError::new(key, value, allowed)))
        };
        if !self.threshold.is_finite() {
            return range(
                "stop.threshold",
                self.threshold.to_string(),
                "a finite number",
            );
        }
        if !(1..=100_000).contains(&self.window) {
            return range(
                "stop.window",
                self.window.to_string(),
                "1 to 100000 episodes",
            );
        }
        if !(1..=1_000_000_000).contains(&self.env_steps) {
            return range("stop.env_steps", self.env_steps.to_string(), "1 to 10^9");
        }
        if !(1..=1000).contains(&self.checks) {
            return range("stop.checks", self.checks.to_string(), "1 to 1000");
        }
        if self.rule == StopKind::Validated && validation.every == 0 {
            return range(
                "stop.rule",
                "\"validated\"".into(),
                "\"validated\" only with validation.every >= 1",
            );
        }
        Ok(())
    }
}

/// Which weights a run is evaluated (and drawn, and loaded) with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Select {
    /// The weights training ended with (the paper's protocol).
    Final,
    /// The weights of the best greedy validation score.
    BestValidated,
}

/// The `[validation]` table: greedy checks during training on episodes of
/// their own reset seeds (from [`lunarlab_env::seeds::VALIDATION_SEED_BASE`], apart from
/// the training seeds, below 2^32, and the test seeds, from 2^40).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Training episodes between two checks; 0 never validates (the
    /// paper's protocol).
    #[serde(default)]
    pub every: u64,
    /// Greedy episodes per check; every check plays the same ones.
    #[serde(default = "default_validation_episodes")]
    pub episodes: usize,
    /// Which weights evaluation uses.
    #[serde(default = "default_select")]
    pub select: Select,
    /// Racing checks: stop a check early once it can no longer plausibly
    /// beat the best full check. Absent, every check plays every episode
    /// (as before racing existed; such a configuration writes no
    /// `[validation.race]` table, so its `config.toml` is unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub race: Option<Race>,
}

/// `validation.race = true` races with the default constants and `false`
/// plays every check in full, so `--set validation.race=false` turns off
/// the racing a protocol file sets; a table is left as it is.
fn race_switch(mut validation: Value) -> Value {
    if let Some(table) = validation.as_table_mut() {
        match table.get("race") {
            Some(Value::Boolean(true)) => {
                table.insert("race".into(), Value::Table(Table::new()));
            }
            Some(Value::Boolean(false)) => {
                table.remove("race");
            }
            _ => {}
        }
    }
    validation
}

/// The `[validation.race]` table: how a check races the best one.
///
/// A check plays its episodes in their fixed order. After its first
/// `first` episodes, and after every later one, it stops if even an
/// optimistic guess of its full mean stays below the best full check so
/// far: with `n` of `N` episodes played, mean `m` and sample standard
/// deviation `s`, it stops when `m + z * s / sqrt(n) * sqrt(1 - n / N)`
/// is below the best score. The last factor (sampling without replacement
/// from the fixed `N` episodes) is why the bound closes on the full mean
/// as `n` nears `N`. Only full checks can become the best, so selection
/// still compares full-length scores; racing saves the episodes of the
/// checks that would lose anyway, most of all the mid-training ones whose
/// greedy policy hovers to the time limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Race {
    /// Episodes every check plays before it may stop: the sample the
    /// first standard deviation is estimated from.
    #[serde(default = "default_race_first")]
    pub first: usize,
    /// Standard errors above its partial mean that a check may still
    /// reach: larger stops fewer checks (and fewer that could have won).
    #[serde(default = "default_race_z")]
    pub z: f64,
}

fn default_race_first() -> usize {
    5
}

fn default_race_z() -> f64 {
    2.0
}

impl Default for Race {
    fn default() -> Self {
        Race {
            first: default_race_first(),
            z: default_race_z(),
        }
    }
}

impl Race {
    /// Whether a check that has played the episodes scoring `scores` (in
    /// order), of `of` in all, stops: it has played at least `first` but
    /// not all, and the optimistic bound on its full mean is below
    /// `target` (the best full score, or a lower threshold that a check
    /// reaching it must be seen to reach).
    pub fn stops(&self, scores: &[f64], of: usize, target: f64) -> bool {
        let n = scores.len();
        if n < self.first.max(2) || n >= of {
            return false;
        }
        let count = n as f64;
        let mean = scores.iter().sum::<f64>() / count;
        let var = scores.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (count - 1.0);
        let left = 1.0 - count / of as f64;
        mean + self.z * (var / count * left).sqrt() < target
    }

    /// A `first` of `validation.episodes` or more is allowed and stops no
    /// check, so that a protocol file's racing composes with a smaller
    /// `validation.episodes` set over it (a test's tiny runs).
    fn validate(&self) -> Result<(), TrainError> {
        if !(2..=10_000).contains(&self.first) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.race.first",
                self.first,
                "2 to 10000 (a check needs two episodes for a spread)",
            )));
        }
        if !(self.z.is_finite() && self.z >= 0.0 && self.z <= 10.0) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.race.z",
                self.z,
                "0 to 10",
            )));
        }
        Ok(())
    }
}

fn default_validation_episodes() -> usize {
    10
}

fn default_select() -> Select {
    Select::Final
}

impl Default for Validation {
    fn default() -> Self {
        Validation {
            every: 0,
            episodes: default_validation_episodes(),
            select: default_select(),
            race: None,
        }
    }
}

impl Validation {
    /// Whether the run validates at all.
    pub fn is_on(&self) -> bool {
        self.every > 0
    }

    fn validate(&self) -> Result<(), TrainError> {
        if !(1..=10_000).contains(&self.episodes) {
            return Err(TrainError::Range(ConfigError::new(
                "validation.episodes",
                self.episodes,
                "1 to 10000",
            )));
        }
        if self.select == Select::BestValidated && !self.is_on() {
            return Err(TrainError::Range(ConfigError::new(
                "validation.select",
                "\"best-validated\"",
                "\"best-validated\" only with validation.every >= 1",
            )));
        }
        // A race without checks (every = 0) is allowed and does nothing, as
        // `episodes` is: `--set validation.every=0` over a protocol file
        // that races turns validation off without a second key.
        if let Some(race) = &self.race {
            race.validate()?;
        }
        Ok(())
    }
}

/// The protocol a run follows: the paper's as printed, or ours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// The paper's: its stop rule, the final weights, its buffer.
    #[default]
    Paper,
    /// lunarlab's: a fixed budget, the best-validated weights, and the
    /// changes `configs/protocols/` lists, each with its ablation.
    Lunarlab,
}

impl Protocol {
    /// Its name, as `--protocol` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Paper => "paper",
            Protocol::Lunarlab => "lunarlab",
        }
    }

    /// Parses `--protocol`.
    pub fn from_name(name: &str) -> Result<Protocol, TrainError> {
        match name {
            "paper" => Ok(Protocol::Paper),
            "lunarlab" => Ok(Protocol::Lunarlab),
            other => Err(TrainError::Protocol(other.to_string())),
        }
    }

    /// The keys this protocol sets for a family, over the preset's (none
    /// for the paper's).
    pub fn overrides(self, family: Family) -> Option<&'static str> {
        match (self, family) {
            (Protocol::Paper, _) => None,
            (Protocol::Lunarlab, Family::Dqn) => Some(LUNARLAB_DQN),
            (Protocol::Lunarlab, Family::Tabular) => Some(LUNARLAB_TABULAR),
        }
    }
}

const LUNARLAB_DQN: &str = include_str!("../../../configs/protocols/lunarlab-dqn.toml");
const LUNARLAB_TABULAR: &str = include_str!("../../../configs/protocols/lunarlab-tabular.toml");

/// One agent's hyperparameters, as its crate defines and validates them.
#[derive(Debug, Clone, PartialEq)]
pub enum AgentConfig {
    /// A tile-coded agent.
    Tabular(TabularConfig),
    /// A deep Q agent.
    Dqn(DqnConfig),
}

impl AgentConfig {
    /// The family.
    pub fn family(&self) -> Family {
        match self {
            AgentConfig::Tabular(_) => Family::Tabular,
            AgentConfig::Dqn(_) => Family::Dqn,
        }
    }

    /// The algorithm's name, as `--algo` and `algorithm = ...` give it.
    pub fn algorithm(&self) -> &'static str {
        use lunarlab_tabular::Algorithm;
        match self {
            AgentConfig::Tabular(c) => match c.algorithm {
                Algorithm::QLearning => "q-learning",
                Algorithm::Sarsa => "sarsa",
                Algorithm::McFirstVisit => "mc-first-visit",
                Algorithm::McEveryVisit => "mc-every-visit",
            },
            AgentConfig::Dqn(c) => c.algorithm.name(),
        }
    }

    /// The training episode budget.
    pub fn episodes(&self) -> u64 {
        match self {
            AgentConfig::Tabular(c) => c.episodes,
            AgentConfig::Dqn(c) => c.episodes,
        }
    }

    /// The heuristic.
    pub fn heuristic(&self) -> &HeuristicConfig {
        match self {
            AgentConfig::Tabular(c) => &c.heuristic,
            AgentConfig::Dqn(c) => &c.heuristic,
        }
    }

    /// The heuristic's mode name: `off`, `vanishing`, `potential` or `hurl`.
    pub fn heuristic_mode(&self) -> &'static str {
        self.heuristic().mode.name()
    }

    /// The environment the agent trains (and is evaluated) in.
    pub fn env(&self) -> LunarLanderConfig {
        match self {
            AgentConfig::Tabular(c) => c.env,
            AgentConfig::Dqn(c) => c.env,
        }
    }

    fn to_table(&self) -> Table {
        let value = match self {
            AgentConfig::Tabular(c) => Value::try_from(c),
            AgentConfig::Dqn(c) => Value::try_from(c),
        };
        match value.expect("agent configurations serialise to TOML") {
            Value::Table(table) => table,
            _ => unreachable!("a struct serialises to a table"),
        }
    }
}

/// Everything a run is configured with: the agent and its stop rule.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The agent's hyperparameters and environment.
    pub agent: AgentConfig,
    /// When training stops before the budget.
    pub stop: StopRule,
    /// Greedy checks during training, and which weights count.
    pub validation: Validation,
}

impl RunConfig {
    /// The score a racing check must still plausibly reach to play on,
    /// when the best full check so far scored `best`: the best itself, or
    /// a lower score that changes the run when a check reaches it (the
    /// validated stop rule's threshold, a jump-start guide's stage
    /// threshold), so that racing never hides a check that would stop
    /// training or move the curriculum on. The report's "env steps to 200"
    /// needs no such floor: until a check reaches 200, the best is below
    /// 200, and afterwards later checks no longer change it.
    pub fn race_target(&self, best: f64) -> f64 {
        let mut target = best;
        if self.stop.rule == StopKind::Validated {
            target = target.min(self.stop.threshold);
        }
        if let AgentConfig::Dqn(c) = &self.agent {
            if c.guide.jumpstart_steps > 0 {
                target = target.min(c.guide.jumpstart_threshold);
            }
        }
        target
    }

    /// Parses and validates a configuration; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<RunConfig, TrainError> {
        RunConfig::from_table(parse_table(text, origin)?, origin)
    }

    fn from_table(mut table: Table, origin: &str) -> Result<RunConfig, TrainError> {
        let algorithm = match table.get("algorithm") {
            Some(Value::String(name)) => name.clone(),
            Some(other) => {
                return Err(TrainError::Invalid {
                    origin: origin.to_string(),
                    source: Box::new(TrainError::UnknownAlgorithm(other.to_string())),
                });
            }
            None => return Err(TrainError::NoAlgorithm(origin.to_string())),
        };
        let family = family_of(&algorithm)?;
        // Keys left out of `[stop]` keep the family's default.
        let mut stop = match Value::try_from(StopRule::default_for(family)) {
            Ok(Value::Table(defaults)) => defaults,
            _ => unreachable!("a struct serialises to a table"),
        };
        match table.remove("stop") {
            Some(Value::Table(given)) => merge(&mut stop, given),
            Some(other) => {
                return Err(TrainError::Toml {
                    origin: origin.to_string(),
                    message: format!("stop = {other} should be a table"),
                })
            }
            None => {}
        }
        let stop: StopRule = Value::Table(stop)
            .try_into()
            .map_err(|e: toml::de::Error| TrainError::Toml {
                origin: format!("{origin}, [stop]"),
                message: e.message().to_string(),
            })?;
        let in_origin = |source: TrainError| TrainError::Invalid {
            origin: origin.to_string(),
            source: Box::new(source),
        };
        let validation: Validation = match table.remove("validation") {
            Some(value) => race_switch(value)
                .try_into()
                .map_err(|e: toml::de::Error| TrainError::Toml {
                    origin: format!("{origin}, [validation]"),
                    message: e.message().to_string(),
                })?,
            None => Validation::default(),
        };
        validation.validate().map_err(in_origin)?;
        stop.validate(&validation).map_err(in_origin)?;
        let text = toml::to_string(&table).expect("a TOML table serialises");
        let agent = match family {
            Family::Tabular => TabularConfig::from_toml_str(&text, "the tabular configuration")
                .map(AgentConfig::Tabular)
                .map_err(|e| in_origin(e.into()))?,
            Family::Dqn => DqnConfig::from_toml_str(&text)
                .map(AgentConfig::Dqn)
                .map_err(|e| in_origin(e.into()))?,
        };
        Ok(RunConfig {
            agent,
            stop,
            validation,
        })
    }

    /// The configuration as TOML, every key written out (what `config.toml`
    /// holds).
    pub fn to_toml(&self) -> String {
        let mut table = self.agent.to_table();
        let stop = Value::try_from(self.stop).expect("the stop rule serialises");
        table.insert("stop".into(), stop);
        let validation = Value::try_from(self.validation).expect("validation serialises");
        table.insert("validation".into(), validation);
        toml::to_string(&table).expect("a TOML table serialises")
    }
}

/// A training preset by name: its family and TOML text.
pub fn preset(name: &str) -> Result<(Family, &'static str), TrainError> {
    PRESETS
        .iter()
        .find(|(_, preset, _)| *preset == name)
        .map(|&(family, _, text)| {
            let family = if family == "tabular" {
                Family::Tabular
            } else {
                Family::Dqn
            };
            (family, text)
        })
        .ok_or_else(|| TrainError::UnknownPreset(name.to_string()))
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
    /// `--set key=value`, in order.
    pub sets: &'a [String],
}

fn parse_table(text: &str, origin: &str) -> Result<Table, TrainError> {
    text.parse::<Table>().map_err(|e| TrainError::Toml {
        origin: origin.to_string(),
        message: e.to_string(),
    })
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
fn set_path(table: &mut Table, key: &str, value: Value) -> Result<(), TrainError> {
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
fn parse_set(assignment: &str) -> Result<(String, Value), TrainError> {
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
    sources.extend(o.sets.iter().map(|s| format!("--set {s}")));
    let origin = if sources.is_empty() {
        "the configuration (no preset, file or flag given)".to_string()
    } else {
        format!("the configuration from {}", sources.join(", "))
    };
    let mut table = Table::new();
    let mut family = None;
    if let Some(name) = o.preset {
        let (preset_family, text) = preset(name)?;
        table = parse_table(text, &format!("preset {name}"))?;
        family = Some(preset_family);
    }
    if let Some(path) = o.file {
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        merge(&mut table, parse_table(&text, &path.display().to_string())?);
    }
    let protocol_family = match (o.algo, table.get("algorithm")) {
        (Some(algo), _) => Some(family_of(algo)?),
        (None, Some(Value::String(name))) => family_of(name).ok(),
        _ => family,
    };
    if let Some(text) = protocol_family.and_then(|f| o.protocol.overrides(f)) {
        let name = format!("configs/protocols/{}", o.protocol.name());
        merge(&mut table, parse_table(text, &name)?);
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
    for assignment in o.sets {
        let (key, value) = parse_set(assignment)?;
        set_path(&mut table, &key, value)?;
    }
    RunConfig::from_table(table, &origin)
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

    #[test]
    fn every_preset_resolves_and_round_trips() {
        assert!(PRESETS.len() >= 20);
        for (_, name, _) in PRESETS {
            let config = resolve(&Overrides {
                preset: Some(name),
                ..Overrides::default()
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
            let again = RunConfig::from_toml(&config.to_toml(), name).unwrap();
            assert_eq!(again, config, "{name}");
            // A deep preset says in its name what it trains; the strong
            // baseline's (`dqn-strong*`, `dqn-guided`) are on the paper's
            // Algorithm 2, the best rule under lunarlab's protocol.
            if let AgentConfig::Dqn(c) = &config.agent {
                let strong = name.starts_with("dqn-strong") || *name == "dqn-guided";
                let algorithm = ["double-dqn-paper", "double-dqn", "clipped-dqn", "dqn"]
                    .into_iter()
                    .find(|a| name.starts_with(a) || name.starts_with(&format!("fig2-{a}")))
                    .map(|a| if strong { "double-dqn-paper" } else { a })
                    .unwrap_or_else(|| panic!("{name} names no algorithm"));
                assert_eq!(config.agent.algorithm(), algorithm, "{name}");
                let vanishing = config.agent.heuristic_mode() == "vanishing";
                assert_eq!(vanishing, name.contains("heuristic"), "{name}");
                let batch = if name.ends_with("b1024") { 1024 } else { 64 };
                assert_eq!(c.batch_size, batch, "{name}");
                assert_eq!(config.stop.rule, StopKind::Paper, "{name}");
            }
        }
    }

    #[test]
    fn dqn_guided_is_the_guide_the_sweep_chose() {
        let of = |name| {
            resolve(&Overrides {
                preset: Some(name),
                ..Overrides::default()
            })
            .unwrap()
            .agent
        };
        assert_eq!(of("dqn-guided"), of("dqn-strong-demos"));
    }

    #[test]
    fn both_families_share_the_vocabulary() {
        for algo in ["q-learning", "dqn"] {
            let sets = [
                "episodes=7".to_string(),
                "heuristic.mode=potential".to_string(),
                "env.gravity=-5.0".to_string(),
            ];
            let config = resolve(&Overrides {
                algo: Some(algo),
                sets: &sets,
                ..Overrides::default()
            })
            .unwrap();
            assert_eq!(config.agent.algorithm(), algo);
            assert_eq!(config.agent.episodes(), 7);
            assert_eq!(config.agent.heuristic_mode(), "potential");
            assert_eq!(config.agent.env().gravity, -5.0);
        }
        let dqn = resolve(&Overrides {
            algo: Some("dqn"),
            ..Overrides::default()
        })
        .unwrap();
        assert_eq!(dqn.stop, StopRule::default_for(Family::Dqn));
    }

    fn race(first: usize, z: f64) -> Race {
        Race { first, z }
    }

    #[test]
    fn racing_stops_a_check_that_cannot_win() {
        // Five crashes against a best of 200: no 15 episodes left can lift
        // a mean of -104 to 200, and the bound says so at the fifth.
        let crashes = [-100.0, -120.0, -90.0, -110.0, -100.0];
        let r = race(5, 2.0);
        assert!(!r.stops(&crashes[..4], 20, 200.0), "not before `first`");
        assert!(r.stops(&crashes, 20, 200.0));
        // The same five against a best they could still reach do not stop.
        assert!(!r.stops(&crashes, 20, -100.0));
        // Hovering policies: a tight spread far below the best stops too.
        let hovers = [40.0, 55.0, 30.0, 62.0, 48.0, 51.0];
        assert!(r.stops(&hovers, 20, 230.0));
        // A wide spread keeps it going: it might still land the rest.
        let mixed = [-100.0, 280.0, -80.0, 260.0, 240.0];
        assert!(!r.stops(&mixed, 20, 200.0));
    }

    #[test]
    fn racing_never_stops_a_check_that_can_win() {
        // Full checks that beat the best of 220: a late-training one (mean
        // 236, a crash and a hover among landings, the crash first), and
        // an unsteady one (mean 225, landings and near-misses in turn). No
        // prefix of either stops.
        let landings = [
            -40.0, 250.0, 262.0, 241.0, 255.0, 270.0, 238.0, 30.0, 266.0, 249.0, 259.0, 244.0,
            268.0, 252.0, 236.0, 261.0, 247.0, 258.0, 243.0, 265.0,
        ];
        let unsteady: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 150.0 } else { 300.0 })
            .collect();
        for scores in [landings.to_vec(), unsteady] {
            let full = scores.iter().sum::<f64>() / 20.0;
            assert!(full > 220.0);
            for n in 0..=20 {
                assert!(
                    !race(5, 2.0).stops(&scores[..n], 20, 220.0),
                    "{n} of {full}"
                );
            }
        }
        // A partial mean at or above the target never stops, whatever z.
        let good = [210.0, 230.0, 190.0, 250.0, 220.0];
        assert!(!race(2, 0.0).stops(&good, 20, 220.0));
        // A finished check is never stopped (it is a full check), nor one
        // of fewer episodes than `first`.
        assert!(!race(2, 2.0).stops(&[-100.0; 20], 20, 200.0));
        assert!((0..10).all(|n| !race(10, 0.0).stops(&[-100.0; 10][..n], 10, 200.0)));
    }

    /// The bound is statistical, not a guarantee: a check whose first
    /// episodes are all its worst can lose a race it would have won, and
    /// a larger z is what makes that rarer. (The constants were chosen on
    /// traces where no such check was lost: results/validation.)
    #[test]
    fn racing_can_stop_a_winner_whose_worst_episodes_come_first() {
        let sorted: Vec<f64> = (0..20).map(|i| 180.0 + 6.5 * f64::from(i)).collect();
        assert!(sorted.iter().sum::<f64>() / 20.0 > 220.0);
        assert!(race(5, 2.0).stops(&sorted[..5], 20, 220.0));
        assert!((0..=20).all(|n| !race(5, 8.0).stops(&sorted[..n], 20, 220.0)));
    }

    #[test]
    fn racing_closes_on_the_full_mean_near_the_end() {
        // A wide spread (140 or 240) around a mean below the best (200):
        // five episodes cannot tell, nineteen of twenty can, since the one
        // left moves the full mean by a twentieth of its distance only.
        let scores: Vec<f64> = (0..19)
            .map(|i| if i % 2 == 0 { 140.0 } else { 240.0 })
            .collect();
        assert!(!race(5, 2.0).stops(&scores[..5], 20, 200.0));
        assert!(race(5, 2.0).stops(&scores, 20, 200.0));
    }

    #[test]
    fn racing_is_written_only_when_on_and_round_trips() {
        let with = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            resolve(&Overrides {
                algo: Some("dqn"),
                sets: &sets,
                ..Overrides::default()
            })
            .unwrap()
        };
        let off = with(&["validation.every=5"]);
        assert_eq!(off.validation.race, None);
        assert!(!off.to_toml().contains("race"), "{}", off.to_toml());
        let on = with(&["validation.every=5", "validation.race.first=3"]);
        assert_eq!(on.validation.race, Some(race(3, 2.0)));
        // true races with the defaults, false turns a set race off again.
        let yes = with(&["validation.every=5", "validation.race=true"]);
        assert_eq!(yes.validation.race, Some(Race::default()));
        let no = with(&[
            "validation.every=5",
            "validation.race.z=3",
            "validation.race=false",
        ]);
        assert_eq!(no, off);
        assert_eq!(RunConfig::from_toml(&on.to_toml(), "again").unwrap(), on);
        // A configuration written before racing existed reads as off.
        let old = off.to_toml();
        assert_eq!(RunConfig::from_toml(&old, "old").unwrap(), off);
    }

    #[test]
    fn bad_racing_values_are_refused_with_key_value_and_range() {
        let err = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            chain(
                &resolve(&Overrides {
                    algo: Some("dqn"),
                    sets: &sets,
                    ..Overrides::default()
                })
                .unwrap_err(),
            )
        };
        let on = "validation.every=5";
        for (sets, key, value, allowed) in [
            (
                vec![on, "validation.race.first=1"],
                "validation.race.first",
                "= 1",
                "2 to",
            ),
            (
                vec![on, "validation.race.first=20000"],
                "validation.race.first",
                "= 20000",
                "2 to 10000",
            ),
            (
                vec![on, "validation.race.z=-1.0"],
                "validation.race.z",
                "= -1",
                "0 to 10",
            ),
            (
                vec![on, "validation.race.z=nan"],
                "validation.race.z",
                "= NaN",
                "0 to 10",
            ),
        ] {
            let e = err(&sets);
            assert!(
                e.contains(key) && e.contains(value) && e.contains(allowed),
                "{sets:?}: {e}"
            );
        }
        let e = err(&[on, "validation.race.n0=3"]);
        assert!(e.contains("n0") && e.contains("[validation]"), "{e}");
        // Validation off over a protocol that races is not an error.
        let sets = [
            "validation.race=true".to_string(),
            "validation.every=0".to_string(),
        ];
        let off = resolve(&Overrides {
            algo: Some("dqn"),
            sets: &sets,
            ..Overrides::default()
        })
        .unwrap();
        assert!(!off.validation.is_on());
    }

    /// The error and its causes, joined as the command line prints them.
    fn chain(err: &dyn std::error::Error) -> String {
        let mut text = err.to_string();
        let mut cause = err.source();
        while let Some(c) = cause {
            text = format!("{text}: {c}");
            cause = c.source();
        }
        text
    }

    #[test]
    fn errors_name_the_key_and_the_value() {
        let err = |sets: &[&str], algo: &str| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            chain(
                &resolve(&Overrides {
                    algo: Some(algo),
                    sets: &sets,
                    ..Overrides::default()
                })
                .unwrap_err(),
            )
        };
        let e = err(&["env.gravity=3.0"], "dqn");
        assert!(e.contains("env.gravity") && e.contains('3'), "{e}");
        let e = err(&["env.continuous=true"], "sarsa");
        assert!(e.contains("env.continuous"), "{e}");
        let e = err(&["stop.window=0"], "dqn");
        assert!(e.contains("stop.window") && e.contains('0'), "{e}");
        let e = err(&["target_rule=\"dqn\""], "dqn");
        assert!(e.contains("target_rule"), "{e}");
        assert!(
            e.starts_with("the configuration from --algo dqn, --set target_rule"),
            "{e}"
        );
        let e = resolve(&Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("--algo"), "{e}");
        let e = resolve(&Overrides {
            preset: Some("dqn"),
            algo: Some("sarsa"),
            ..Overrides::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("sarsa") && e.contains("dqn"), "{e}");
    }
}
