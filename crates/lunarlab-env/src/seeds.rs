//! Every range of reset and run seeds lunarlab uses, in one place, so that
//! no two purposes ever share an episode: choosing weights on validation
//! never sees a test episode, and nothing fitted or measured sees either.
//!
//! | seeds | what they reset |
//! | --- | --- |
//! | below 2^32 ([`MAX_RUN_SEED`]) | run seeds, and each run's training episodes (drawn from its stream) |
//! | 100 on ([`SWEEP_SEED_BASE`]) | the run seeds of lunarlab's heuristic sweep, apart from the runs it chooses for (0 on) |
//! | 2^36 on ([`MEASURE_SEED_BASE`]) | the episodes that measure a DQN's value-estimation bias |
//! | 2^37 on ([`OVERLAP_SEED_BASE`]) | the episodes that measure how much of each shaping term gymnasium's own shaping explains |
//! | 2^38 on ([`FIT_SEED_BASE`]) | the landing controller's episodes its value (HuRL's heuristic) is fitted on |
//! | 2^39 on ([`VALIDATION_SEED_BASE`]) | validation checks during training |
//! | 2^40 on ([`EVAL_SEED_BASE`]) | held-out (test) evaluation |
//!
//! A random policy's own stream starts [`RANDOM_POLICY_SEED_OFFSET`] above
//! its episode's seed.

/// Run seeds are below this (2^32): numpy's 32-bit seed range, so a run
/// can be named the same way from Python.
pub const MAX_RUN_SEED: u64 = 1 << 32;

/// The first run seed of lunarlab's heuristic sweep.
pub const SWEEP_SEED_BASE: u64 = 100;

/// First reset seed of the episodes that measure value-estimation bias.
pub const MEASURE_SEED_BASE: u64 = 1 << 36;

/// First reset seed of the shaping-overlap measurement; its episode `i` of
/// each behaviour is reset with `OVERLAP_SEED_BASE + i`.
pub const OVERLAP_SEED_BASE: u64 = 1 << 37;

/// First reset seed of the episodes the controller's value is fitted on.
pub const FIT_SEED_BASE: u64 = 1 << 38;

/// Reset seed of the first validation episode.
pub const VALIDATION_SEED_BASE: u64 = 1 << 39;

/// Reset seed of the first held-out evaluation episode.
pub const EVAL_SEED_BASE: u64 = 1 << 40;

/// Offset between an episode's seed and its random policy's default seed, so
/// the policy's stream is independent of the environment's (the recorder in
/// `tools/record_gymnasium.py` uses the same convention).
pub const RANDOM_POLICY_SEED_OFFSET: u64 = 1_000_000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ranges_do_not_overlap() {
        let bases = [
            MAX_RUN_SEED,
            MEASURE_SEED_BASE,
            OVERLAP_SEED_BASE,
            FIT_SEED_BASE,
            VALIDATION_SEED_BASE,
            EVAL_SEED_BASE,
        ];
        // Each range holds up to its distance to the next: 2^32 seeds and more.
        assert!(bases.windows(2).all(|w| w[1] - w[0] >= MAX_RUN_SEED));
        const { assert!(SWEEP_SEED_BASE < MAX_RUN_SEED) };
    }
}
