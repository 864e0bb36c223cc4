//! A hashed tile coder in the style of Sutton's `tiles3`, the improvement on
//! the paper's coder: better-spread offsets, bounded memory, a step size that
//! does not shrink with the number of tilings.
//!
//! # The algorithm (tiles3's, re-derived)
//!
//! Each dimension `d` with a tile width `w_d > 0` is clipped to a range
//! `[lo_d, hi_d]` and scaled to tile units, `s_d = (clip(x_d) - lo_d) / w_d`,
//! then quantised to `k`-ths of a tile, `q_d = floor(s_d * k)`. Tiling `t`
//! (0-based) files it under `floor((q_d + t * (2j + 1)) / k)`, where `j` is
//! the dimension's rank among the scaled ones: tiling `t` is displaced by
//! `t * (1, 3, 5, 7, ...) / k` of a tile, an asymmetric displacement, so the
//! tilings do not all line up along the diagonal as the paper's uniform
//! offsets `(i - 1) * r / k` do. Dimensions of width 0 (the leg booleans)
//! are used as they are, identical in every tiling.
//!
//! The tile `(t, coordinates)` is mapped to a slot of a fixed-size index
//! table (tiles3's IHT): the first `size` distinct tiles get slots `0, 1, 2,
//! ...`; once the table is full, a new tile shares the slot `hash(tile) mod
//! size` with whatever lives there, and that is counted as a collision.
//! Unlike tiles3, a read never claims a slot (an unclaimed tile reads as 0,
//! its initial value, until the table is full), so evaluating a state does
//! not use up the table; slots are claimed by the first update.
//!
//! `Q(x, u) = sum over tilings of w[slot_t][u]` and an update `dQ` adds
//! `dQ / k` to each of the `k` weights, so `Q` moves by `dQ` whatever `k` is
//! (tiles3's "step size divided by the number of tilings"). The paper's coder
//! instead moves `Q` by `dQ / k`.
//!
//! # Clipping ranges
//!
//! tiles3 expects inputs in a known range; Lunar Lander's observation space
//! is nominally unbounded in velocity. [`DEFAULT_CLIP_LOW`] and
//! [`DEFAULT_CLIP_HIGH`] are the ranges actually visited: the 0.1% and 99.9%
//! quantiles, widened to round numbers, of every observation of 200 episodes
//! each of gymnasium's heuristic pilot and of uniformly random actions
//! (`cargo run --release -p lunarlab-tabular --example obs_ranges` prints
//! them). Measured (68,086 observations): x -0.92..0.95, y -0.20..1.67,
//! vx -1.57..1.52, vy -1.68..0.46, angle -2.09..1.85, angular velocity
//! -2.19..2.17 (the extremes reach ±1, -0.39..1.71, ±1.9, -2.1..0.5, ±3.2,
//! ±5.8). Values beyond a range fall into the edge tile.

use ahash::AHashMap;
use lunarlab_env::{ConfigError, Observation, ACTIONS};

use crate::coder::{check_tilings, fixed_hasher, Tile, VisitKey};
use crate::{QFunction, Resolution, TabularError};

/// Lower ends of the clipping ranges: x, y, vx, vy, angle, angular velocity,
/// left leg, right leg (see the module documentation for where they come
/// from).
pub const DEFAULT_CLIP_LOW: [f64; 8] = [-1.0, -0.25, -1.75, -1.75, -2.25, -2.25, 0.0, 0.0];

/// Upper ends of the clipping ranges, in the order of [`DEFAULT_CLIP_LOW`].
pub const DEFAULT_CLIP_HIGH: [f64; 8] = [1.0, 1.75, 1.75, 0.5, 2.25, 2.25, 1.0, 1.0];

/// The hashed tile coder: `k` tilings with asymmetric offsets, a bounded
/// index table, weights moved by `dQ / k`.
#[derive(Debug, Clone)]
pub struct HashedTileCoder {
    tilings: usize,
    widths: [f64; 8],
    low: [f64; 8],
    high: [f64; 8],
    size: usize,
    slots: AHashMap<Tile, u32>,
    weights: Vec<[f64; ACTIONS]>,
    collisions: u64,
}

impl HashedTileCoder {
    /// `tilings` tilings of tile widths `resolution` over inputs clipped to
    /// `[low, high]`, with an index table of `size` slots.
    pub fn new(
        tilings: usize,
        resolution: Resolution,
        low: [f64; 8],
        high: [f64; 8],
        size: usize,
    ) -> Result<HashedTileCoder, TabularError> {
        check_tilings(tilings)?;
        resolution.validate("coder.resolution")?;
        for d in 0..8 {
            if !(low[d].is_finite() && high[d].is_finite() && low[d] <= high[d]) {
                return Err(TabularError::Config(ConfigError::new(
                    format!("coder.clip_low[{d}] / coder.clip_high[{d}]"),
                    format!("[{}, {}]", low[d], high[d]),
                    "finite numbers with clip_low <= clip_high",
                )));
            }
        }
        if !(1..=1 << 28).contains(&size) {
            return Err(TabularError::Config(ConfigError::new(
                "coder.table_size",
                size.to_string(),
                "an integer from 1 to 2^28",
            )));
        }
        Ok(HashedTileCoder {
            tilings,
            widths: resolution.widths(),
            low,
            high,
            size,
            slots: AHashMap::with_hasher(fixed_hasher()),
            weights: Vec::new(),
            collisions: 0,
        })
    }

    /// The number of tilings `k`.
    pub fn tilings(&self) -> usize {
        self.tilings
    }

    /// The index table's capacity.
    pub fn table_size(&self) -> usize {
        self.size
    }

    /// Updates that wrote to a slot shared with another tile because the
    /// table was full.
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// The tile of `obs` in tiling `tiling` (0-based), tiles3's way.
    pub fn tile(&self, obs: &Observation, tiling: usize) -> Tile {
        let k = self.tilings as i64;
        let t = tiling as i64;
        let mut coords = [0i32; 8];
        let mut rank = 0i64;
        for (d, coord) in coords.iter_mut().enumerate() {
            let x = f64::from(obs[d]);
            let w = self.widths[d];
            *coord = if w == 0.0 {
                x.round_ties_even() as i32
            } else {
                let s = (x.clamp(self.low[d], self.high[d]) - self.low[d]) / w;
                let q = (s * k as f64).floor() as i64;
                let displaced = q + t * (2 * rank + 1);
                rank += 1;
                displaced.div_euclid(k) as i32
            };
        }
        Tile {
            tiling: tiling as u16,
            coords,
        }
    }

    /// The slot a tile reads from, if any: its own, or once the table is full
    /// the hashed shared one.
    fn read_slot(&self, tile: &Tile) -> Option<usize> {
        match self.slots.get(tile) {
            Some(&slot) => Some(slot as usize),
            None if self.slots.len() >= self.size => Some(self.hashed_slot(tile)),
            None => None,
        }
    }

    fn hashed_slot(&self, tile: &Tile) -> usize {
        (fixed_hasher().hash_one(tile) % self.size as u64) as usize
    }

    /// The slot a tile writes to, claiming a new one while the table has room.
    fn claim_slot(&mut self, tile: Tile) -> usize {
        if let Some(&slot) = self.slots.get(&tile) {
            return slot as usize;
        }
        if self.slots.len() >= self.size {
            self.collisions += 1;
            return self.hashed_slot(&tile);
        }
        let slot = self.slots.len();
        self.slots.insert(tile, slot as u32);
        self.weights.push([0.0; ACTIONS]);
        slot
    }

    /// Every claimed tile with its slot, sorted by tile, and the weights by
    /// slot (for checkpoints).
    pub fn entries(&self) -> (Vec<(Tile, u32)>, &[[f64; ACTIONS]]) {
        let mut slots: Vec<_> = self.slots.iter().map(|(t, s)| (*t, *s)).collect();
        slots.sort_unstable_by_key(|e| e.0);
        (slots, &self.weights)
    }

    /// Restores what [`HashedTileCoder::entries`] and
    /// [`HashedTileCoder::collisions`] gave; fails if the slots do not
    /// number the weights `0..n` exactly or exceed the table.
    pub fn set_entries(
        &mut self,
        slots: Vec<(Tile, u32)>,
        weights: Vec<[f64; ACTIONS]>,
        collisions: u64,
    ) -> Result<(), String> {
        if weights.len() != slots.len() || weights.len() > self.size {
            return Err(format!(
                "{} tiles for {} weights in a table of {} slots",
                slots.len(),
                weights.len(),
                self.size
            ));
        }
        let mut seen = vec![false; weights.len()];
        for (_, slot) in &slots {
            match seen.get_mut(*slot as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(format!("slot {slot} is out of range or used twice")),
            }
        }
        self.slots.clear();
        self.slots.extend(slots);
        self.weights = weights;
        self.collisions = collisions;
        Ok(())
    }
}

impl QFunction for HashedTileCoder {
    fn value(&self, obs: &Observation, action: usize) -> f64 {
        (0..self.tilings)
            .filter_map(|t| self.read_slot(&self.tile(obs, t)))
            .map(|slot| self.weights[slot][action])
            .sum()
    }

    fn values(&self, obs: &Observation) -> [f64; ACTIONS] {
        let mut q = [0.0; ACTIONS];
        for t in 0..self.tilings {
            if let Some(slot) = self.read_slot(&self.tile(obs, t)) {
                for (q, w) in q.iter_mut().zip(self.weights[slot]) {
                    *q += w;
                }
            }
        }
        q
    }

    fn update(&mut self, obs: &Observation, action: usize, delta: f64) {
        let step = delta / self.tilings as f64;
        for t in 0..self.tilings {
            let slot = self.claim_slot(self.tile(obs, t));
            self.weights[slot][action] += step;
        }
    }

    fn visit_key(&self, obs: &Observation, action: usize) -> VisitKey {
        VisitKey::new(
            (0..self.tilings)
                .map(|t| self.tile(obs, t).coords)
                .collect(),
            action,
        )
    }

    fn tiles_stored(&self) -> usize {
        self.slots.len()
    }
}
