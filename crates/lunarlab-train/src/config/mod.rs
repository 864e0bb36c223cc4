//! The configuration of a training run, parsed once into typed values: an
//! [`AgentConfig`] (tabular or DQN, the agent crate's own struct) and the
//! run's [`StopRule`], together a [`RunConfig`]. [`resolve`] builds one
//! from a preset, a TOML file, `--algo`, `--heuristic` and `--set
//! key=value` overrides, in that order; the agent crate validates it, and
//! the result is what `config.toml` holds and what every later reader gets.
//!
//! Both families speak one vocabulary: `algorithm`, `episodes`,
//! `[heuristic]`, `[env]` and `[stop]` mean the same thing in each.

mod log;
mod protocol;
mod resolve;
mod stop;
mod validation;

use lunarlab_ac::AcConfig;
use lunarlab_dqn::DqnConfig;
use lunarlab_env::LunarLanderConfig;
use lunarlab_shaping::HeuristicConfig;
use lunarlab_tabular::TabularConfig;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

pub use log::Log;
pub use protocol::Protocol;
pub use resolve::{leading_comment, preset, resolve, Overrides, PRESETS};
pub use stop::{StopKind, StopRule};
pub use validation::{Race, Select, Validation};

use resolve::{merge, parse_table};
use validation::race_switch;

use crate::TrainError;

/// Which agent crate trains an algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Tile-coded Q-learning, SARSA, Monte Carlo (`lunarlab-tabular`).
    Tabular,
    /// DQN, Double DQN, Clipped Double Q (`lunarlab-dqn`).
    Dqn,
    /// SAC and TD3 on continuous actions (`lunarlab-ac`).
    Continuous,
}

impl Family {
    /// Its name in preset folders and messages.
    pub fn name(self) -> &'static str {
        match self {
            Family::Tabular => "tabular",
            Family::Dqn => "dqn",
            Family::Continuous => "continuous",
        }
    }
}

/// Every algorithm, as `--algo` and the configuration's `algorithm` name
/// it, and its family.
pub const ALGORITHMS: [(&str, Family); 10] = [
    ("q-learning", Family::Tabular),
    ("sarsa", Family::Tabular),
    ("mc-first-visit", Family::Tabular),
    ("mc-every-visit", Family::Tabular),
    ("dqn", Family::Dqn),
    ("double-dqn", Family::Dqn),
    ("double-dqn-paper", Family::Dqn),
    ("clipped-dqn", Family::Dqn),
    ("sac", Family::Continuous),
    ("td3", Family::Continuous),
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
        .ok_or_else(|| unknown_algorithm(algorithm))
}

/// The error for an algorithm no family has, with the names there are.
fn unknown_algorithm(name: &str) -> TrainError {
    TrainError::UnknownAlgorithm {
        name: name.to_string(),
        choices: algorithm_names(),
    }
}

/// One agent's hyperparameters, as its crate defines and validates them.
#[derive(Debug, Clone, PartialEq)]
pub enum AgentConfig {
    /// A tile-coded agent.
    Tabular(TabularConfig),
    /// A deep Q agent.
    Dqn(DqnConfig),
    /// A continuous-action actor-critic agent.
    Continuous(AcConfig),
}

impl AgentConfig {
    /// The family.
    pub fn family(&self) -> Family {
        match self {
            AgentConfig::Tabular(_) => Family::Tabular,
            AgentConfig::Dqn(_) => Family::Dqn,
            AgentConfig::Continuous(_) => Family::Continuous,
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
            AgentConfig::Continuous(c) => c.algorithm.name(),
        }
    }

    /// The training episode budget.
    pub fn episodes(&self) -> u64 {
        match self {
            AgentConfig::Tabular(c) => c.episodes,
            AgentConfig::Dqn(c) => c.episodes,
            AgentConfig::Continuous(c) => c.episodes,
        }
    }

    /// The heuristic.
    pub fn heuristic(&self) -> &HeuristicConfig {
        match self {
            AgentConfig::Tabular(c) => &c.heuristic,
            AgentConfig::Dqn(c) => &c.heuristic,
            AgentConfig::Continuous(c) => &c.heuristic,
        }
    }

    /// The heuristic's mode name: `off`, `vanishing`, `potential` or `hurl`.
    pub fn heuristic_mode(&self) -> &'static str {
        self.heuristic().mode.name()
    }

    /// The episode file the demonstrations come from (`guide.demos`) and
    /// how many of its episodes are taken (`guide.demo_episodes`), if the
    /// configuration names one.
    pub fn demos(&self) -> Option<(&str, u32)> {
        match self {
            AgentConfig::Dqn(c) => {
                let path = c.guide.demos.as_str();
                (!path.is_empty()).then_some((path, c.guide.demo_episodes))
            }
            AgentConfig::Continuous(c) => {
                let path = c.guide.demos.as_str();
                (!path.is_empty()).then_some((path, c.guide.demo_episodes))
            }
            AgentConfig::Tabular(_) => None,
        }
    }

    /// The environment the agent trains (and is evaluated) in.
    pub fn env(&self) -> LunarLanderConfig {
        match self {
            AgentConfig::Tabular(c) => c.env,
            AgentConfig::Dqn(c) => c.env,
            AgentConfig::Continuous(c) => c.env,
        }
    }

    fn to_table(&self) -> Table {
        let value = match self {
            AgentConfig::Tabular(c) => Value::try_from(c),
            AgentConfig::Dqn(c) => Value::try_from(c),
            AgentConfig::Continuous(c) => Value::try_from(c),
        };
        match value.expect("agent configurations serialise to TOML") {
            Value::Table(table) => table,
            _ => unreachable!("a struct serialises to a table"),
        }
    }
}

/// Everything a run is configured with: the agent, its stop rule, its
/// validation checks and its logs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The agent's hyperparameters and environment.
    pub agent: AgentConfig,
    /// When training stops before the budget.
    pub stop: StopRule,
    /// Greedy checks during training, and which weights count.
    pub validation: Validation,
    /// Logs beside the run folder's own (TensorBoard scalars).
    pub log: Log,
}

impl RunConfig {
    /// The score a racing check must still plausibly reach to play on,
    /// when the best full check so far scored `best`: the best itself, or
    /// a lower score that changes the run when a check reaches it (the
    /// validated stop rule's threshold, and `learner_target`, the score the
    /// learner itself reacts to, [`crate::Trainer::validation_target`]), so
    /// that racing never hides a check that would stop training or change
    /// the learner. The report's "env steps to 200" needs no such floor:
    /// until a check reaches 200, the best is below 200, and afterwards
    /// later checks no longer change it.
    pub fn race_target(&self, best: f64, learner_target: Option<f64>) -> f64 {
        let mut target = best;
        if self.stop.rule == StopKind::Validated {
            target = target.min(self.stop.threshold);
        }
        if let Some(learner_target) = learner_target {
            target = target.min(learner_target);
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
                    source: Box::new(unknown_algorithm(&other.to_string())),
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
        let log = match table.remove("log") {
            Some(value) => Log::from_value(value).map_err(in_origin)?,
            None => Log::default(),
        };
        let text = toml::to_string(&table).expect("a TOML table serialises");
        let agent = match family {
            Family::Tabular => TabularConfig::from_toml_str(&text, "the tabular configuration")
                .map(AgentConfig::Tabular)
                .map_err(|e| in_origin(e.into()))?,
            Family::Dqn => DqnConfig::from_toml_str(&text)
                .map(AgentConfig::Dqn)
                .map_err(|e| in_origin(e.into()))?,
            Family::Continuous => AcConfig::from_toml_str(&text)
                .map(AgentConfig::Continuous)
                .map_err(|e| in_origin(e.into()))?,
        };
        Ok(RunConfig {
            agent,
            stop,
            validation,
            log,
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
        if let Some(log) = self.log.to_value() {
            table.insert("log".into(), log);
        }
        toml::to_string(&table).expect("a TOML table serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::resolve::{parse_set, set_path};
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
            // baseline's (`dqn-strong*`, `dqn-guided`, and the efficient
            // ones built on them) are on the paper's Algorithm 2, the best
            // rule under lunarlab's protocol.
            if let AgentConfig::Dqn(c) = &config.agent {
                let strong = name.starts_with("dqn-strong")
                    || *name == "dqn-guided"
                    || *name == "dqn-guided-efficient"
                    || *name == "dqn-efficient";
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

    fn with_protocol(name: &str, protocol: Protocol, sets: &[&str]) -> RunConfig {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        resolve(&Overrides {
            preset: Some(name),
            protocol,
            sets: &sets,
            ..Overrides::default()
        })
        .unwrap()
    }

    #[test]
    fn a_preset_on_a_base_states_only_what_differs() {
        let (AgentConfig::Dqn(strong), AgentConfig::Dqn(efficient)) = (
            with_protocol("dqn-strong", Protocol::Paper, &[]).agent,
            with_protocol("dqn-efficient", Protocol::Paper, &[]).agent,
        ) else {
            panic!("both are DQN presets")
        };
        assert_eq!((efficient.gradient_steps, efficient.learn_every), (4, 1));
        let undo = DqnConfig {
            gradient_steps: strong.gradient_steps,
            learn_every: strong.learn_every,
            learning_starts: strong.learning_starts,
            epsilon_decay_steps: strong.epsilon_decay_steps,
            tau: strong.tau,
            reset: strong.reset,
            ..efficient
        };
        assert_eq!(undo, strong);
    }

    #[test]
    fn a_presets_own_protocol_values_go_over_the_protocol_file() {
        let ours = with_protocol("dqn-efficient", Protocol::Lunarlab, &[]);
        assert_eq!(
            (ours.validation.every, ours.validation.every_steps),
            (0, 2500)
        );
        assert_eq!(ours.stop.env_steps, 300_000);
        // The protocol file's other keys still apply, and --set wins.
        assert_eq!(ours.validation.episodes, 20);
        let set = with_protocol(
            "dqn-efficient",
            Protocol::Lunarlab,
            &["stop.env_steps=1000"],
        );
        assert_eq!(set.stop.env_steps, 1000);
        // Under the paper's protocol they are dropped.
        let paper = with_protocol("dqn-efficient", Protocol::Paper, &[]);
        assert!(!paper.validation.is_on());
        assert_eq!(paper.stop.rule, StopKind::Paper);
    }

    #[test]
    fn checks_on_an_env_step_schedule_follow_each_multiple() {
        let v = Validation {
            every_steps: 2500,
            ..Validation::default()
        };
        assert!(v.is_on());
        // (episodes, env steps, last check's env steps) -> due.
        for (episodes, steps, last, due) in [
            (3, 2499, 0, false),
            (4, 2500, 0, true),
            (5, 2731, 0, true),
            (6, 4999, 2731, false),
            (7, 5210, 2731, true),
            (8, 9000, 5210, true),
        ] {
            assert_eq!(
                v.due(episodes, steps, last),
                due,
                "{episodes} {steps} {last}"
            );
        }
        let both = Validation { every: 10, ..v };
        assert!(both.due(20, 100, 0) && !both.due(21, 100, 0));
        let err = RunConfig::from_toml(
            "algorithm = \"dqn\"\n[validation]\nevery_steps = 1000000000\n",
            "test",
        )
        .unwrap_err();
        let mut text = err.to_string();
        let mut source = std::error::Error::source(&err);
        while let Some(inner) = source {
            text += &format!(": {inner}");
            source = inner.source();
        }
        assert!(
            text.contains("validation.every_steps") && text.contains("100000000"),
            "{text}"
        );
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
        // dqn-guided is dqn-strong-demos with the slower fade that
        // results/fade chose.
        let slower = resolve(&Overrides {
            preset: Some("dqn-strong-demos"),
            sets: &["guide.demo_decay_steps=300000".to_string()],
            ..Overrides::default()
        })
        .unwrap()
        .agent;
        assert_eq!(of("dqn-guided"), slower);
        assert_ne!(of("dqn-guided"), of("dqn-strong-demos"));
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

    #[test]
    fn the_log_table_is_written_only_when_set_and_bad_values_are_named() {
        let dqn = |sets: &[&str], tensorboard: Option<&str>| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            resolve(&Overrides {
                algo: Some("dqn"),
                sets: &sets,
                tensorboard: tensorboard.map(std::path::Path::new),
                ..Overrides::default()
            })
        };
        let off = dqn(&[], None).unwrap();
        assert_eq!(off.log, Log::default());
        assert!(!off.to_toml().contains("[log]"), "{}", off.to_toml());
        let on = dqn(&[], Some("tb/dqn")).unwrap();
        let dir = on.log.tensorboard.as_deref().map(std::path::Path::to_str);
        assert_eq!(dir, Some(Some("tb/dqn")));
        assert!(on.to_toml().contains("[log]\ntensorboard = \"tb/dqn\""));
        assert_eq!(RunConfig::from_toml(&on.to_toml(), "again").unwrap(), on);
        // --set goes over the flag, as over every other source.
        let set = dqn(&["log.tensorboard=tb/other"], Some("tb/dqn")).unwrap();
        assert_eq!(set.log.tensorboard, Some("tb/other".into()));
        assert_eq!(dqn(&["log.tensorboard=\"\""], Some("tb/dqn")).unwrap(), off);
        for (sets, key, value) in [
            (&["log.tensorboard=3"][..], "log.tensorboard", "= 3"),
            (&["log.tensorboard=\" \""][..], "log.tensorboard", "= \" \""),
            (&["log.tensorbord=\"tb\""][..], "log.tensorbord", "= \"tb\""),
            (&["log=true"][..], "log", "= true"),
        ] {
            let e = chain(&dqn(sets, None).unwrap_err());
            assert!(e.contains(key) && e.contains(value), "{sets:?}: {e}");
        }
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
