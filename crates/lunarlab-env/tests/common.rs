//! Loading the gymnasium recordings in `fixtures/gymnasium/` (made by
//! `tools/record_gymnasium.py`), shared by the conformance tests.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::PathBuf;

use lunarlab_env::{Action, LunarLanderConfig};
use serde::Deserialize;

/// The repository's `fixtures/` folder.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// One recorded gymnasium episode.
#[derive(Debug, Deserialize)]
pub struct Episode {
    pub id: String,
    pub policy: String,
    pub seed: u64,
    pub continuous: bool,
    pub gravity: f64,
    pub enable_wind: bool,
    pub wind_power: f64,
    pub turbulence_power: f64,
    pub max_episode_steps: u32,
    pub actions: Vec<serde_json::Value>,
    pub obs: Vec<[f64; 8]>,
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub first_contact_step: Option<usize>,
    pub outcome: String,
}

impl Episode {
    pub fn config(&self) -> LunarLanderConfig {
        LunarLanderConfig {
            continuous: self.continuous,
            gravity: self.gravity,
            enable_wind: self.enable_wind,
            wind_power: self.wind_power,
            turbulence_power: self.turbulence_power,
            max_episode_steps: self.max_episode_steps,
        }
    }

    pub fn action(&self, t: usize) -> Action {
        let a = &self.actions[t];
        if self.continuous {
            let pair = a.as_array().expect("continuous action is a pair");
            Action::Continuous([pair[0].as_f64().unwrap(), pair[1].as_f64().unwrap()])
        } else {
            Action::Discrete(a.as_u64().expect("discrete action") as u8)
        }
    }

    /// The recorded observation `t` as gymnasium's float32 values.
    pub fn obs_f32(&self, t: usize) -> [f32; 8] {
        self.obs[t].map(|v| v as f32)
    }
}

/// Every recorded episode.
pub fn episodes() -> Vec<Episode> {
    let path = fixtures().join("gymnasium/episodes.jsonl.gz");
    let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    BufReader::new(flate2::read::GzDecoder::new(file))
        .lines()
        .map(|line| line.expect("readable fixture"))
        .filter(|line| !line.starts_with("{\"meta\""))
        .map(|line| serde_json::from_str(&line).expect("well-formed episode"))
        .collect()
}
