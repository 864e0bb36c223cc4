//! [`ResetConfig`]: periodic resets of the Q network, the replay buffer
//! kept (Nikishin et al. 2022, "The Primacy Bias in Deep RL"; D'Oro et al.
//! 2023, "Sample-Efficient RL by Breaking the Replay Ratio Barrier"). At a
//! high replay ratio a network fitted hard to its first data stops
//! learning from new data; a reset gives the replay to a fresh (or
//! partly fresh) network, which relearns it quickly.

use serde::{Deserialize, Serialize};

use crate::keys::check;
use crate::DqnError;

/// What a reset does to the weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResetMode {
    /// The last `layers` layers re-initialised (Nikishin et al.).
    LastLayers,
    /// Every weight shrunk toward a fresh initialisation:
    /// `theta <- shrink * theta + (1 - shrink) * phi` (Ash and Adams 2020,
    /// as D'Oro et al. use it).
    ShrinkPerturb,
}

/// The `[reset]` table. A reset happens after every `every_updates`-th
/// update; the online and target networks get the same fresh weights
/// (drawn from the run's random stream, PyTorch's `nn.Linear` scheme), and
/// Adam's moments are kept.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResetConfig {
    /// Updates between two resets (0: never, the default).
    pub every_updates: u64,
    /// Which weights change.
    pub mode: ResetMode,
    /// Layers re-initialised, counted from the output (`last-layers`).
    pub layers: usize,
    /// The share of the old weights kept (`shrink-perturb`).
    pub shrink: f64,
    /// No reset after this many updates (0: no end), so the last stretch
    /// of training refines rather than relearns.
    pub until_updates: u64,
}

impl Default for ResetConfig {
    fn default() -> Self {
        ResetConfig {
            every_updates: 0,
            mode: ResetMode::LastLayers,
            layers: 1,
            shrink: 0.8,
            until_updates: 0,
        }
    }
}

impl ResetConfig {
    /// Whether it is the default, never-resetting table (then it is left
    /// out of written configurations).
    pub fn is_off(&self) -> bool {
        *self == ResetConfig::default()
    }

    /// Whether a reset follows update number `updates` (1-based).
    pub fn due(&self, updates: u64) -> bool {
        self.every_updates > 0
            && updates.is_multiple_of(self.every_updates)
            && (self.until_updates == 0 || updates <= self.until_updates)
    }

    /// Checks the table for a network of `layers` layers.
    pub(crate) fn validate(&self, layers: usize) -> Result<(), DqnError> {
        check(
            self.every_updates <= 100_000_000,
            "reset.every_updates",
            self.every_updates,
            "0 to 100000000 (0: never)",
        )?;
        check(
            (1..=layers).contains(&self.layers),
            "reset.layers",
            self.layers,
            "1 to the number of layers (hidden layers + 1)",
        )?;
        check(
            (0.0..1.0).contains(&self.shrink),
            "reset.shrink",
            self.shrink,
            "in [0, 1)",
        )?;
        check(
            self.until_updates <= 100_000_000,
            "reset.until_updates",
            self.until_updates,
            "0 to 100000000 (0: no end)",
        )
    }
}

/// Applies a reset to `params`, given a fresh initialisation `fresh` of
/// the same network and the offset `from` where the reset layers start.
pub(crate) fn apply(config: &ResetConfig, params: &mut [f32], fresh: &[f32], from: usize) {
    match config.mode {
        ResetMode::LastLayers => params[from..].copy_from_slice(&fresh[from..]),
        ResetMode::ShrinkPerturb => {
            let keep = config.shrink as f32;
            for (p, &f) in params.iter_mut().zip(fresh) {
                *p = keep * *p + (1.0 - keep) * f;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resets_fall_on_multiples_until_the_end() {
        let r = ResetConfig {
            every_updates: 100,
            until_updates: 250,
            ..ResetConfig::default()
        };
        let due: Vec<u64> = (1..=400).filter(|&u| r.due(u)).collect();
        assert_eq!(due, vec![100, 200]);
        assert!(!ResetConfig::default().due(100));
    }

    #[test]
    fn last_layers_copy_the_suffix_and_shrink_mixes_every_weight() {
        let fresh = [10.0f32, 20.0, 30.0, 40.0];
        let mut p = [1.0f32, 2.0, 3.0, 4.0];
        apply(&ResetConfig::default(), &mut p, &fresh, 2);
        assert_eq!(p, [1.0, 2.0, 30.0, 40.0]);
        let shrink = ResetConfig {
            mode: ResetMode::ShrinkPerturb,
            shrink: 0.75,
            ..ResetConfig::default()
        };
        let mut p = [1.0f32, 2.0, 3.0, 4.0];
        apply(&shrink, &mut p, &fresh, 2);
        // 0.75 * p + 0.25 * fresh, by hand.
        assert_eq!(p, [3.25, 6.5, 9.75, 13.0]);
    }
}
