//! What one episode amounted to ([`EpisodeSummary`]), added up step by step
//! ([`EpisodeTracker`]).

use lunarlab_env::{Step, Termination};
use serde::{Deserialize, Serialize};

/// Score above which an episode counts as a success (gymnasium's "solved").
pub const SUCCESS_SCORE: f64 = 200.0;

/// What one episode amounted to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// The return: sum of the environment's rewards.
    pub score: f64,
    /// Steps taken.
    pub length: u32,
    /// Steps in which any engine fired (the paper's fuel).
    pub fuel: u32,
    /// Steps in which the main engine fired.
    pub main_engine_steps: u32,
    /// Steps in which a side engine fired.
    pub side_engine_steps: u32,
    /// Reward of the last step.
    pub terminal_reward: f64,
    /// Why the episode terminated, if it did.
    #[serde(with = "termination_name")]
    pub termination: Option<Termination>,
    /// Whether the time limit ended it.
    pub truncated: bool,
}

impl EpisodeSummary {
    /// Return above 200.
    pub fn success(&self) -> bool {
        self.score > SUCCESS_SCORE
    }
}

/// Adds up an episode step by step; training loops use it for their logs.
#[derive(Debug, Clone, Default)]
pub struct EpisodeTracker {
    score: f64,
    length: u32,
    fuel: u32,
    main_engine_steps: u32,
    side_engine_steps: u32,
    terminal_reward: f64,
    termination: Option<Termination>,
    truncated: bool,
}

impl EpisodeTracker {
    /// An empty episode.
    pub fn new() -> EpisodeTracker {
        EpisodeTracker::default()
    }

    /// Counts one step.
    pub fn record(&mut self, step: &Step) {
        self.score += step.reward;
        self.length += 1;
        self.fuel += u32::from(step.fired_engine());
        self.main_engine_steps += u32::from(step.main_power > 0.0);
        self.side_engine_steps += u32::from(step.side_power > 0.0);
        self.terminal_reward = step.reward;
        self.termination = step.termination;
        self.truncated = step.truncated;
    }

    /// The episode so far.
    pub fn finish(&self) -> EpisodeSummary {
        EpisodeSummary {
            score: self.score,
            length: self.length,
            fuel: self.fuel,
            main_engine_steps: self.main_engine_steps,
            side_engine_steps: self.side_engine_steps,
            terminal_reward: self.terminal_reward,
            termination: self.termination,
            truncated: self.truncated,
        }
    }
}

/// Serialises a termination as "crashed", "out_of_bounds", "rested" or null.
mod termination_name {
    use lunarlab_env::Termination;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(t: &Option<Termination>, s: S) -> Result<S::Ok, S::Error> {
        t.map(|t| match t {
            Termination::Crashed => "crashed",
            Termination::OutOfBounds => "out_of_bounds",
            Termination::Rested => "rested",
        })
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Termination>, D::Error> {
        let name: Option<String> = Option::deserialize(d)?;
        name.map(|n| match n.as_str() {
            "crashed" => Ok(Termination::Crashed),
            "out_of_bounds" => Ok(Termination::OutOfBounds),
            "rested" => Ok(Termination::Rested),
            other => Err(serde::de::Error::custom(format!(
                "unknown termination {other:?}"
            ))),
        })
        .transpose()
    }
}
