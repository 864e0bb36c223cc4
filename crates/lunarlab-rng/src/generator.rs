//! The parts of numpy's `numpy.random.Generator` that gymnasium uses.

use crate::{Pcg64, Pcg64State, SeedSequence};

/// numpy's `Generator(PCG64(...))`, bit for bit for the methods it offers.
///
/// Why: gymnasium's `self.np_random` is such a generator; LunarLander draws
/// its terrain and initial push with `uniform` and its wind phase with
/// `integers`. It is a plain value (one [`Pcg64`]), cheap to clone, and its
/// [`Generator::state`] is a checkpoint.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Generator {
    bit_generator: Pcg64,
}

impl Generator {
    /// `Generator(bit_generator)`.
    pub fn new(bit_generator: Pcg64) -> Self {
        Generator { bit_generator }
    }

    /// gymnasium's `seeding.np_random(seed)` (also numpy's
    /// `default_rng(seed)`): `Generator(PCG64(SeedSequence(seed)))`.
    pub fn from_seed(seed: u64) -> Self {
        Self::new(Pcg64::new(seed))
    }

    /// `Generator(PCG64(seed_sequence))`, e.g. for spawned or wide seeds.
    pub fn from_seed_sequence(seed_sequence: &SeedSequence) -> Self {
        Self::new(Pcg64::from_seed_sequence(seed_sequence))
    }

    /// gymnasium's `seeding.np_random(None)`: seeded from fresh OS entropy.
    /// Use [`crate::np_random`] to also learn the seed that was drawn.
    pub fn from_entropy() -> Self {
        Self::from_seed_sequence(&SeedSequence::from_entropy())
    }

    /// A generator resumed from a checkpoint taken with [`Generator::state`].
    pub fn from_state(state: Pcg64State) -> Self {
        Self::new(Pcg64::from_state(state))
    }

    /// The bit generator's full state, for checkpointing.
    pub fn state(&self) -> Pcg64State {
        self.bit_generator.state()
    }

    /// Rewinds or jumps to a checkpoint taken with [`Generator::state`].
    pub fn set_state(&mut self, state: Pcg64State) {
        self.bit_generator.set_state(state);
    }

    /// The underlying bit generator (numpy's `.bit_generator`).
    pub fn bit_generator(&self) -> &Pcg64 {
        &self.bit_generator
    }

    /// Mutable access to the bit generator, for raw draws that share this
    /// generator's stream (numpy's `.bit_generator.random_raw()`).
    pub fn bit_generator_mut(&mut self) -> &mut Pcg64 {
        &mut self.bit_generator
    }

    /// `random()`: a double in `[0, 1)`.
    pub fn random(&mut self) -> f64 {
        self.bit_generator.next_double()
    }

    /// `uniform(low, high)`: `low + (high - low) * random()`, computed in that
    /// order so results match numpy to the bit.
    ///
    /// # Panics
    /// As numpy raises: if `high - low` is not finite ("high - low range
    /// exceeds valid bounds") or is negative ("high - low < 0").
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let range = checked_range(low, high);
        low + range * self.random()
    }

    /// `uniform(low, high, size=out.len())`: fills `out` in order, drawing the
    /// same stream as that many scalar calls.
    ///
    /// # Panics
    /// As [`Generator::uniform`], even when `out` is empty.
    pub fn uniform_into(&mut self, low: f64, high: f64, out: &mut [f64]) {
        let range = checked_range(low, high);
        for slot in out {
            *slot = low + range * self.random();
        }
    }

    /// `integers(low, high)` for `int64` with `endpoint=False`: a value in
    /// `[low, high)`, by numpy's Lemire rejection sampling (on 32-bit draws
    /// when `high - low - 1` fits in 32 bits, else on 64-bit draws).
    ///
    /// # Panics
    /// If `low >= high` (numpy's "low >= high").
    pub fn integers(&mut self, low: i64, high: i64) -> i64 {
        assert!(low < high, "low >= high");
        self.bounded(low, high - 1)
    }

    /// `integers(low, high, size=out.len())`: fills `out` in order, drawing
    /// the same stream as that many scalar calls.
    ///
    /// # Panics
    /// If `low >= high`, even when `out` is empty.
    pub fn integers_into(&mut self, low: i64, high: i64, out: &mut [i64]) {
        assert!(low < high, "low >= high");
        for slot in out {
            *slot = self.bounded(low, high - 1);
        }
    }

    /// `integers(low, high, endpoint=True)`: a value in `[low, high]`, which
    /// also reaches the full `i64` range.
    ///
    /// # Panics
    /// If `low > high` (numpy's "low > high").
    pub fn integers_inclusive(&mut self, low: i64, high: i64) -> i64 {
        assert!(low <= high, "low > high");
        self.bounded(low, high)
    }

    /// A value in the closed interval `[low, high]` (numpy's
    /// `random_bounded_uint64_fill` with `use_masked=False`, one element).
    fn bounded(&mut self, low: i64, high: i64) -> i64 {
        let off = low as u64;
        let rng = high.wrapping_sub(low) as u64;
        let draw = if rng == 0 {
            0
        } else if rng < u64::from(u32::MAX) {
            u64::from(self.lemire_u32(rng as u32))
        } else if rng == u64::from(u32::MAX) {
            u64::from(self.bit_generator.next_u32())
        } else if rng == u64::MAX {
            self.bit_generator.next_u64()
        } else {
            self.lemire_u64(rng)
        };
        off.wrapping_add(draw) as i64
    }

    /// Lemire's nearly-divisionless method on 32-bit draws: a value in
    /// `[0, rng]`, `rng < u32::MAX`.
    fn lemire_u32(&mut self, rng: u32) -> u32 {
        let rng_excl = rng + 1;
        let mut m = u64::from(self.bit_generator.next_u32()) * u64::from(rng_excl);
        let mut leftover = m as u32;
        if leftover < rng_excl {
            let threshold = (u32::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u64::from(self.bit_generator.next_u32()) * u64::from(rng_excl);
                leftover = m as u32;
            }
        }
        (m >> 32) as u32
    }

    /// Lemire's nearly-divisionless method on 64-bit draws: a value in
    /// `[0, rng]`, `rng < u64::MAX`.
    fn lemire_u64(&mut self, rng: u64) -> u64 {
        let rng_excl = rng + 1;
        let mut m = u128::from(self.bit_generator.next_u64()) * u128::from(rng_excl);
        let mut leftover = m as u64;
        if leftover < rng_excl {
            let threshold = (u64::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u128::from(self.bit_generator.next_u64()) * u128::from(rng_excl);
                leftover = m as u64;
            }
        }
        (m >> 64) as u64
    }
}

/// `high - low`, with numpy's argument checks for `uniform`.
fn checked_range(low: f64, high: f64) -> f64 {
    let range = high - low;
    assert!(range.is_finite(), "high - low range exceeds valid bounds");
    assert!(range >= 0.0, "high - low < 0");
    range
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_range_draws_nothing() {
        let mut g = Generator::from_seed(1);
        let before = g.state();
        assert_eq!(g.integers(5, 6), 5);
        assert_eq!(g.integers_inclusive(-3, -3), -3);
        assert_eq!(g.state(), before);
    }

    #[test]
    fn uniform_into_matches_scalar_calls() {
        let mut a = Generator::from_seed(9);
        let mut b = a.clone();
        let mut out = [0.0; 5];
        a.uniform_into(-2.0, 3.0, &mut out);
        for v in out {
            assert_eq!(v.to_bits(), b.uniform(-2.0, 3.0).to_bits());
        }
    }

    #[test]
    #[should_panic(expected = "low >= high")]
    fn empty_integer_range_panics() {
        Generator::from_seed(0).integers(3, 3);
    }

    #[test]
    #[should_panic(expected = "high - low < 0")]
    fn reversed_uniform_range_panics() {
        Generator::from_seed(0).uniform(1.0, 0.0);
    }

    #[test]
    #[should_panic(expected = "exceeds valid bounds")]
    fn infinite_uniform_range_panics() {
        Generator::from_seed(0).uniform(0.0, f64::INFINITY);
    }
}
