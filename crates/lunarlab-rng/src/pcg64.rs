//! numpy's `PCG64` bit generator (PCG XSL-RR 128/64).

use crate::SeedSequence;

/// Everything that determines a [`Pcg64`]'s future output, mirroring numpy's
/// `PCG64.state` dict (`state`, `inc`, `has_uint32`, `uinteger`), so a run
/// can be checkpointed and resumed exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Pcg64State {
    /// The 128-bit LCG state (numpy's `state["state"]`).
    pub state: u128,
    /// The 128-bit LCG increment, odd when seeded normally (numpy's
    /// `state["inc"]`).
    pub inc: u128,
    /// Whether the high half of the last 64-bit output is waiting to be
    /// returned by the next [`Pcg64::next_u32`] (numpy's `has_uint32`).
    pub has_uint32: bool,
    /// That buffered high half; meaningful only when `has_uint32` is set,
    /// but kept as numpy keeps it (numpy's `uinteger`).
    pub uinteger: u32,
}

/// numpy's `PCG64` bit generator, bit for bit: a 128-bit LCG with the XSL-RR
/// output function, plus numpy's one-word buffer for 32-bit draws.
///
/// Why: gymnasium environments draw from `Generator(PCG64(...))`; matching
/// it exactly lets this port replay gymnasium episodes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Pcg64 {
    state: u128,
    inc: u128,
    has_uint32: bool,
    uinteger: u32,
}

impl Pcg64 {
    /// The LCG multiplier (PCG's `PCG_DEFAULT_MULTIPLIER_128`).
    pub const MULTIPLIER: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;

    /// `PCG64(seed)` for an integer seed, i.e. `PCG64(SeedSequence(seed))`.
    pub fn new(seed: u64) -> Self {
        Self::from_seed_sequence(&SeedSequence::new(seed))
    }

    /// `PCG64(seed_sequence)`: takes `generate_state(4, uint64)` as
    /// `[initstate_hi, initstate_lo, initseq_hi, initseq_lo]` and seeds as
    /// numpy does.
    pub fn from_seed_sequence(seed_sequence: &SeedSequence) -> Self {
        let words = seed_sequence.generate_state_u64(4);
        let initstate = (u128::from(words[0]) << 64) | u128::from(words[1]);
        let initseq = (u128::from(words[2]) << 64) | u128::from(words[3]);
        Self::from_initstate(initstate, initseq)
    }

    /// PCG's `srandom(initstate, initseq)`: the reference seeding procedure,
    /// for callers holding raw PCG parameters rather than a seed sequence.
    pub fn from_initstate(initstate: u128, initseq: u128) -> Self {
        let mut rng = Pcg64 {
            state: 0,
            inc: (initseq << 1) | 1,
            has_uint32: false,
            uinteger: 0,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(initstate);
        rng.step();
        rng
    }

    /// A generator resumed from a checkpoint taken with [`Pcg64::state`]
    /// (numpy's `PCG64.state = ...` setter).
    pub fn from_state(state: Pcg64State) -> Self {
        Pcg64 {
            state: state.state,
            inc: state.inc,
            has_uint32: state.has_uint32,
            uinteger: state.uinteger,
        }
    }

    /// The full state, for checkpointing (numpy's `PCG64.state` getter).
    pub fn state(&self) -> Pcg64State {
        Pcg64State {
            state: self.state,
            inc: self.inc,
            has_uint32: self.has_uint32,
            uinteger: self.uinteger,
        }
    }

    /// Overwrites the full state, e.g. to rewind to a checkpoint.
    pub fn set_state(&mut self, state: Pcg64State) {
        *self = Self::from_state(state);
    }

    /// Advances the LCG by one step.
    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(Self::MULTIPLIER)
            .wrapping_add(self.inc);
    }

    /// The next 64 raw bits (numpy's `next_uint64` / `random_raw`): step, then
    /// XSL-RR of the new state. Leaves the 32-bit buffer alone.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let folded = ((self.state >> 64) as u64) ^ (self.state as u64);
        folded.rotate_right((self.state >> 122) as u32)
    }

    /// The next 32 raw bits (numpy's `next_uint32`): returns the low half of a
    /// fresh 64-bit output and buffers its high half for the following call.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.has_uint32 {
            self.has_uint32 = false;
            return self.uinteger;
        }
        let next = self.next_u64();
        self.has_uint32 = true;
        self.uinteger = (next >> 32) as u32;
        next as u32
    }

    /// A double in `[0, 1)` from the top 53 bits of [`Pcg64::next_u64`]
    /// (numpy's `next_double`); ignores the 32-bit buffer.
    #[inline]
    pub fn next_double(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_u32_returns_low_then_high_half() {
        let mut a = Pcg64::new(3);
        let mut b = a.clone();
        let full = a.next_u64();
        assert_eq!(b.next_u32(), full as u32);
        assert!(b.state().has_uint32);
        assert_eq!(b.next_u32(), (full >> 32) as u32);
        assert!(!b.state().has_uint32);
    }

    #[test]
    fn state_round_trips() {
        let mut a = Pcg64::new(11);
        a.next_u32();
        let mut b = Pcg64::from_state(a.state());
        assert_eq!(a.next_u32(), b.next_u32());
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
