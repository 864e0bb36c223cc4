//! The Q-table behind a tabular agent: which tile coder holds it and its
//! shape ([`CoderConfig`], the `[coder]` table of a configuration), and
//! [`Coder`], either coder as the configuration chose. Apart from the agent
//! and the configuration so that both can use it without using each other.

use lunarlab_env::{Observation, ACTIONS};
use serde::{Deserialize, Serialize};

use crate::{
    HashedTileCoder, PaperTileCoder, Preset, QFunction, Resolution, TabularError, VisitKey,
    DEFAULT_CLIP_HIGH, DEFAULT_CLIP_LOW,
};

/// Which tile coder holds the Q-values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoderKind {
    /// The paper's GetFromTile / UpdateTile ([`crate::PaperTileCoder`]).
    Paper,
    /// The tiles3-style hashed coder ([`crate::HashedTileCoder`]).
    Hashed,
}

/// The tile coder's shape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoderConfig {
    /// `paper` or `hashed`.
    pub kind: CoderKind,
    /// Number of tilings (the paper's `k`, its tables' `T`).
    pub tilings: usize,
    /// Tile widths: `"res1"`, `"res2"`, `"res3"` or 8 numbers.
    pub resolution: Resolution,
    /// Hashed coder only: slots in the index table.
    pub table_size: usize,
    /// Hashed coder only: lower ends of the input clipping ranges.
    pub clip_low: [f64; 8],
    /// Hashed coder only: upper ends of the input clipping ranges.
    pub clip_high: [f64; 8],
}

impl Default for CoderConfig {
    fn default() -> Self {
        CoderConfig {
            kind: CoderKind::Paper,
            tilings: 1,
            resolution: Resolution::preset(Preset::Res1),
            table_size: 1 << 20,
            clip_low: DEFAULT_CLIP_LOW,
            clip_high: DEFAULT_CLIP_HIGH,
        }
    }
}

/// Either tile coder, as the configuration chose.
#[derive(Debug, Clone)]
pub enum Coder {
    /// The paper's coder.
    Paper(PaperTileCoder),
    /// The tiles3-style hashed coder.
    Hashed(HashedTileCoder),
}

impl Coder {
    /// An all-zero coder of the configured kind and shape.
    pub fn new(config: &CoderConfig) -> Result<Coder, TabularError> {
        Ok(match config.kind {
            CoderKind::Paper => {
                Coder::Paper(PaperTileCoder::new(config.tilings, config.resolution)?)
            }
            CoderKind::Hashed => Coder::Hashed(HashedTileCoder::new(
                config.tilings,
                config.resolution,
                config.clip_low,
                config.clip_high,
                config.table_size,
            )?),
        })
    }

    fn inner(&self) -> &dyn QFunction {
        match self {
            Coder::Paper(c) => c,
            Coder::Hashed(c) => c,
        }
    }

    fn inner_mut(&mut self) -> &mut dyn QFunction {
        match self {
            Coder::Paper(c) => c,
            Coder::Hashed(c) => c,
        }
    }
}

impl QFunction for Coder {
    fn value(&self, obs: &Observation, action: usize) -> f64 {
        self.inner().value(obs, action)
    }
    fn values(&self, obs: &Observation) -> [f64; ACTIONS] {
        self.inner().values(obs)
    }
    fn update(&mut self, obs: &Observation, action: usize, delta: f64) {
        self.inner_mut().update(obs, action, delta)
    }
    fn visit_key(&self, obs: &Observation, action: usize) -> VisitKey {
        self.inner().visit_key(obs, action)
    }
    fn tiles_stored(&self) -> usize {
        self.inner().tiles_stored()
    }
}
