//! The protocol a run follows, and the keys lunarlab's protocol sets over a
//! preset (`configs/protocols/`, embedded so any directory works).

use serde::{Deserialize, Serialize};

use super::Family;
use crate::TrainError;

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
            (Protocol::Lunarlab, Family::Continuous) => Some(LUNARLAB_CONTINUOUS),
        }
    }
}

const LUNARLAB_DQN: &str = include_str!("../../../../configs/protocols/lunarlab-dqn.toml");
const LUNARLAB_TABULAR: &str = include_str!("../../../../configs/protocols/lunarlab-tabular.toml");
const LUNARLAB_CONTINUOUS: &str =
    include_str!("../../../../configs/protocols/lunarlab-continuous.toml");
