//! numpy's `SeedSequence`, `PCG64` and the `Generator` methods gymnasium
//! uses, reimplemented bit for bit so LunarLander episodes replay exactly.
//!
//! gymnasium seeds an environment with `seeding.np_random(seed)`, which is
//! `Generator(PCG64(SeedSequence(seed)))`; here that is
//! [`Generator::from_seed`] (or [`np_random`], which also returns the seed as
//! gymnasium does). Every stream is checked against fixtures recorded from
//! real numpy (`tools/record_numpy_rng.py`, `fixtures/numpy/`).
//!
//! ```
//! use lunarlab_rng::Generator;
//!
//! let mut rng = Generator::from_seed(42);
//! let mut heights = [0.0; 12];
//! rng.uniform_into(0.0, 400.0 / 30.0 / 2.0, &mut heights);
//! let push = rng.uniform(-1000.0, 1000.0);
//! let wind_idx = rng.integers(-9999, 9999);
//! assert!((-1000.0..1000.0).contains(&push));
//! assert!((-9999..9999).contains(&wind_idx));
//! ```
//!
//! # Subtleties numpy has and this crate keeps
//! - [`Pcg64::next_u32`] returns the low half of a 64-bit output and buffers
//!   the high half for the next 32-bit draw; 64-bit draws and doubles neither
//!   use nor clear that buffer, so a buffered half survives `uniform` calls.
//! - [`Generator::integers`] with `high - low - 1 < 2^32 - 1` (gymnasium's
//!   `integers(-9999, 9999)`) uses Lemire's method on those buffered 32-bit
//!   draws, so two such calls usually consume one 64-bit output; wider
//!   ranges use Lemire on 64-bit draws, and ranges of exactly `2^32` or
//!   `2^64` values take one raw draw.
//!
//! # Vector environments and spawning
//! gymnasium's `SyncVectorEnv`/`AsyncVectorEnv.reset(seed=s)` seeds
//! sub-environment `i` with plain `s + i` (and `seed=None` gives each one
//! fresh entropy), so it needs only [`Generator::from_seed`]; it does not use
//! numpy's `SeedSequence.spawn`, which instead gives child `k` the parent's
//! entropy with `k` appended to the spawn key ([`SeedSequence::spawn`]).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod generator;
mod os_entropy;
mod pcg64;
mod seed_sequence;

pub use generator::Generator;
pub use pcg64::{Pcg64, Pcg64State};
pub use seed_sequence::{
    SeedSequence, DEFAULT_POOL_SIZE, INIT_A, INIT_B, MIX_MULT_L, MIX_MULT_R, MULT_A, MULT_B, XSHIFT,
};

/// gymnasium's `seeding.np_random(seed)`: the generator and the seed it was
/// built from, which for `None` is the 128-bit entropy drawn from the OS
/// (gymnasium's `np_random_seed`), so an unseeded run can still be replayed
/// with `Generator::from_seed_sequence(&SeedSequence::from_u128(seed))`.
pub fn np_random(seed: Option<u64>) -> (Generator, u128) {
    let seed_sequence = match seed {
        Some(seed) => SeedSequence::new(seed),
        None => SeedSequence::from_entropy(),
    };
    let entropy = seed_sequence
        .entropy_u128()
        .expect("integer seeds of at most 128 bits have at most four words");
    (Generator::from_seed_sequence(&seed_sequence), entropy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn np_random_reports_a_replayable_seed() {
        let (mut a, seed) = np_random(None);
        let mut b = Generator::from_seed_sequence(&SeedSequence::from_u128(seed));
        assert_eq!(
            a.bit_generator_mut().next_u64(),
            b.bit_generator_mut().next_u64()
        );
        let (c, seed) = np_random(Some(17));
        assert_eq!(seed, 17);
        assert_eq!(c, Generator::from_seed(17));
    }
}
