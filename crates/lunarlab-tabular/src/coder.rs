//! The paper's tile coder (its Algorithms GetFromTile and UpdateTile) and the
//! [`QFunction`] interface every tabular algorithm is written against.
//!
//! # The paper's formulas
//!
//! With `k` grids `G_1..G_k` and a resolution vector `r` (one tile width per
//! observation dimension), grid `i` (counted from 1) sees the observation `x`
//! at the coordinate `c_i = x - (i - 1) * r / k` and files it under the index
//! `I_i = round(c_i / r)`, per dimension. Dimensions whose resolution is 0
//! (the paper's two leg booleans) take no offset and no division: their
//! coordinate is the raw value, so a leg contributes 0 or 1.
//! `Q(x, u) = sum_i w_i * G_i[I_i, u]` with `w_i = 1 / k`, and the update
//! `G_i[I_i, u] += w_i * dQ` for every grid.
//!
//! Two consequences worth knowing, both the paper's and kept as they are:
//! * an update by `dQ` moves `Q(x, u)` by `k * (1/k) * (1/k) * dQ = dQ / k`:
//!   with `k` grids the effective learning rate is `alpha / k`;
//! * a single grid (`k = 1`) is plain bucketization.
//!
//! # Rounding
//!
//! The paper does not say which rounding it uses; its code was Python, whose
//! `round` and numpy's `np.round` both round halves to even. We do the same
//! ([`f64::round_ties_even`]): `round(0.5) = 0`, `round(1.5) = 2`,
//! `round(-0.5) = -0`, `round(-2.5) = -2`. Indices are `i32`; a coordinate
//! beyond `i32`'s range (a velocity of 10^9 tile widths) saturates, which
//! Rust's float-to-integer conversion does by definition.
//!
//! # Storage
//!
//! The grids are unbounded, so they are stored sparsely: one hash map (ahash,
//! with fixed keys so runs are reproducible) from `(grid, 8 tile indices)` to
//! the four actions' values `G_i[I, 0..4]`. Keeping the four actions of a
//! tile together is the same table as keying by `(grid, indices, action)`,
//! with one lookup instead of four when all of a state's values are needed.

use std::hash::Hash;

use ahash::{AHashMap, RandomState};
use lunarlab_env::{ConfigError, Observation, ACTIONS};
use serde::{Deserialize, Serialize};

use crate::TabularError;

/// The largest number of tilings (grids) a coder accepts.
pub const MAX_TILINGS: usize = 64;

/// The coordinates of one tile: the tiling (grid) it belongs to, counted
/// from 0, and its index along each of the 8 observation dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Tile {
    /// Which tiling (the paper's grid `i`, minus one).
    pub tiling: u16,
    /// The index along each observation dimension.
    pub coords: [i32; 8],
}

/// What identifies a state-action pair for a coder: the tiles the state
/// falls into, one per tiling, and the action.
///
/// Monte Carlo's "first occurrence of (x, u)" and every-visit's "returns per
/// state-action" need a notion of *the same* state-action; for a tile coder
/// two observations are the same exactly when they land in the same tiles,
/// because then they read and write the same table entries.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct VisitKey {
    tiles: Vec<[i32; 8]>,
    action: u8,
}

/// An action-value function over Lunar Lander observations and 4 actions.
///
/// Why a trait: every tabular algorithm reads values, asks for a state's
/// four values (for argmax) and applies an increment `dQ`; written against
/// this interface they run unchanged on the paper's coder and on the hashed
/// one.
pub trait QFunction {
    /// `Q(obs, action)`.
    fn value(&self, obs: &Observation, action: usize) -> f64;
    /// `Q(obs, u)` for the four actions.
    fn values(&self, obs: &Observation) -> [f64; ACTIONS];
    /// Applies the paper's `UpdateTile(dQ)` to `(obs, action)`: `delta` is the
    /// algorithm's `dQ = alpha * (target - Q)`.
    fn update(&mut self, obs: &Observation, action: usize, delta: f64);
    /// The identity of `(obs, action)` in this coder (see [`VisitKey`]).
    fn visit_key(&self, obs: &Observation, action: usize) -> VisitKey;
    /// Number of tiles that hold a value (ever updated).
    fn tiles_stored(&self) -> usize;
}

/// One tile width per observation dimension; 0 marks a dimension used as it
/// is (the leg booleans).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ResolutionRepr", into = "ResolutionRepr")]
pub struct Resolution {
    widths: [f64; 8],
    preset: Option<Preset>,
}

/// The paper's three named resolutions (its tile-coding section).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// `(0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0, 0)`: Table 1's resolution.
    Res1,
    /// `(0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0, 0)`: the best with 2 tilings.
    Res2,
    /// `(1.5, 1.5, 1.5, 1.5, 1.0, 1.0, 0, 0)`: the coarsest.
    Res3,
}

impl Preset {
    /// The preset's tile widths.
    pub fn widths(self) -> [f64; 8] {
        match self {
            Preset::Res1 => [0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0],
            Preset::Res2 => [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0],
            Preset::Res3 => [1.5, 1.5, 1.5, 1.5, 1.0, 1.0, 0.0, 0.0],
        }
    }
}

/// How a resolution is written in TOML: a preset's name or 8 numbers.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum ResolutionRepr {
    Named(String),
    Widths([f64; 8]),
}

impl TryFrom<ResolutionRepr> for Resolution {
    type Error = String;

    fn try_from(repr: ResolutionRepr) -> Result<Resolution, String> {
        match repr {
            ResolutionRepr::Named(name) => match name.as_str() {
                "res1" => Ok(Resolution::preset(Preset::Res1)),
                "res2" => Ok(Resolution::preset(Preset::Res2)),
                "res3" => Ok(Resolution::preset(Preset::Res3)),
                other => Err(format!(
                    "unknown resolution {other:?}: use \"res1\", \"res2\", \"res3\" or 8 numbers"
                )),
            },
            ResolutionRepr::Widths(widths) => Ok(Resolution::new(widths)),
        }
    }
}

impl From<Resolution> for ResolutionRepr {
    fn from(r: Resolution) -> ResolutionRepr {
        match r.preset {
            Some(Preset::Res1) => ResolutionRepr::Named("res1".into()),
            Some(Preset::Res2) => ResolutionRepr::Named("res2".into()),
            Some(Preset::Res3) => ResolutionRepr::Named("res3".into()),
            None => ResolutionRepr::Widths(r.widths),
        }
    }
}

impl Resolution {
    /// A resolution from 8 tile widths (checked by [`Resolution::validate`]).
    pub fn new(widths: [f64; 8]) -> Resolution {
        Resolution {
            widths,
            preset: None,
        }
    }

    /// One of the paper's named resolutions.
    pub fn preset(preset: Preset) -> Resolution {
        Resolution {
            widths: preset.widths(),
            preset: Some(preset),
        }
    }

    /// The tile widths.
    pub fn widths(&self) -> [f64; 8] {
        self.widths
    }

    /// Every width must be finite and >= 0 (0 = used as it is).
    pub fn validate(&self, key: &str) -> Result<(), TabularError> {
        for (d, w) in self.widths.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(TabularError::Config(ConfigError::new(
                    format!("{key}[{d}]"),
                    w.to_string(),
                    "a finite tile width >= 0 (0 = use the value as it is)",
                )));
            }
        }
        Ok(())
    }
}

/// The fixed hasher keys of every table, so iteration order (and with it
/// everything else) is the same from run to run.
pub(crate) fn fixed_hasher() -> RandomState {
    RandomState::with_seeds(
        0x243f_6a88_85a3_08d3,
        0x1319_8a2e_0370_7344,
        0xa409_3822_299f_31d0,
        0x082e_fa98_ec4e_6c89,
    )
}

/// The paper's tile coder: `k` offset grids of one resolution, stored
/// sparsely, uniform weights `1/k`.
#[derive(Debug, Clone)]
pub struct PaperTileCoder {
    tilings: usize,
    widths: [f64; 8],
    weight: f64,
    table: AHashMap<Tile, [f64; ACTIONS]>,
}

impl PaperTileCoder {
    /// `tilings` grids (the paper's `k`, 1 to [`MAX_TILINGS`]) of the given
    /// resolution, all values zero (the paper's initialisation).
    pub fn new(tilings: usize, resolution: Resolution) -> Result<PaperTileCoder, TabularError> {
        check_tilings(tilings)?;
        resolution.validate("coder.resolution")?;
        Ok(PaperTileCoder {
            tilings,
            widths: resolution.widths(),
            weight: 1.0 / tilings as f64,
            table: AHashMap::with_hasher(fixed_hasher()),
        })
    }

    /// The number of grids `k`.
    pub fn tilings(&self) -> usize {
        self.tilings
    }

    /// The tile widths.
    pub fn widths(&self) -> [f64; 8] {
        self.widths
    }

    /// The tile of `obs` in grid `tiling` (0-based; the paper's `i - 1`):
    /// `round((x - tiling * r / k) / r)` per dimension, the raw value where
    /// `r = 0`.
    pub fn tile(&self, obs: &Observation, tiling: usize) -> Tile {
        let mut coords = [0i32; 8];
        for (d, coord) in coords.iter_mut().enumerate() {
            let x = f64::from(obs[d]);
            let r = self.widths[d];
            *coord = if r == 0.0 {
                x.round_ties_even() as i32
            } else {
                let c = x - tiling as f64 * r / self.tilings as f64;
                (c / r).round_ties_even() as i32
            };
        }
        Tile {
            tiling: tiling as u16,
            coords,
        }
    }

    /// The stored values `G_i[I, 0..4]` of one tile (zeros if never touched).
    pub fn tile_values(&self, tile: &Tile) -> [f64; ACTIONS] {
        self.table.get(tile).copied().unwrap_or([0.0; ACTIONS])
    }

    /// Every stored tile and its four values, sorted by tile (for
    /// checkpoints and comparisons).
    pub fn entries(&self) -> Vec<(Tile, [f64; ACTIONS])> {
        let mut entries: Vec<_> = self.table.iter().map(|(t, v)| (*t, *v)).collect();
        entries.sort_unstable_by_key(|e| e.0);
        entries
    }

    /// Replaces the table with `entries` (what [`PaperTileCoder::entries`]
    /// gave).
    pub fn set_entries(&mut self, entries: impl IntoIterator<Item = (Tile, [f64; ACTIONS])>) {
        self.table.clear();
        self.table.extend(entries);
    }
}

impl QFunction for PaperTileCoder {
    fn value(&self, obs: &Observation, action: usize) -> f64 {
        (0..self.tilings)
            .map(|i| self.weight * self.tile_values(&self.tile(obs, i))[action])
            .sum()
    }

    fn values(&self, obs: &Observation) -> [f64; ACTIONS] {
        let mut q = [0.0; ACTIONS];
        for i in 0..self.tilings {
            let g = self.tile_values(&self.tile(obs, i));
            for (q, g) in q.iter_mut().zip(g) {
                *q += self.weight * g;
            }
        }
        q
    }

    fn update(&mut self, obs: &Observation, action: usize, delta: f64) {
        for i in 0..self.tilings {
            let tile = self.tile(obs, i);
            self.table.entry(tile).or_insert([0.0; ACTIONS])[action] += self.weight * delta;
        }
    }

    fn visit_key(&self, obs: &Observation, action: usize) -> VisitKey {
        VisitKey {
            tiles: (0..self.tilings)
                .map(|i| self.tile(obs, i).coords)
                .collect(),
            action: action as u8,
        }
    }

    fn tiles_stored(&self) -> usize {
        self.table.len()
    }
}

impl VisitKey {
    /// A key from the tiles of a state (one per tiling) and an action.
    pub fn new(tiles: Vec<[i32; 8]>, action: usize) -> VisitKey {
        VisitKey {
            tiles,
            action: action as u8,
        }
    }
}

pub(crate) fn check_tilings(tilings: usize) -> Result<(), TabularError> {
    if (1..=MAX_TILINGS).contains(&tilings) {
        Ok(())
    } else {
        Err(TabularError::Config(ConfigError::new(
            "coder.tilings",
            tilings.to_string(),
            format!("an integer from 1 to {MAX_TILINGS}"),
        )))
    }
}
