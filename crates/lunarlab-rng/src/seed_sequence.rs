//! numpy's `SeedSequence`: turns a seed of any size into well-mixed state words.

use crate::os_entropy;

/// Number of 32-bit words in the entropy pool unless asked otherwise
/// (numpy's `DEFAULT_POOL_SIZE`); also the smallest pool numpy accepts.
pub const DEFAULT_POOL_SIZE: usize = 4;

/// Starting value of the hash constant used while mixing entropy into the
/// pool (numpy's `INIT_A`).
pub const INIT_A: u32 = 0x43b0_d7e5;

/// Multiplier applied to the hash constant after every mixing hash
/// (numpy's `MULT_A`).
pub const MULT_A: u32 = 0x931e_8875;

/// Starting value of the hash constant used when drawing output words from
/// the pool (numpy's `INIT_B`).
pub const INIT_B: u32 = 0x8b51_f9dd;

/// Multiplier applied to the output hash constant after every output word
/// (numpy's `MULT_B`).
pub const MULT_B: u32 = 0x58f3_8ded;

/// Multiplier of the left operand when two pool words are combined
/// (numpy's `MIX_MULT_L`).
pub const MIX_MULT_L: u32 = 0xca01_f9dd;

/// Multiplier of the right operand when two pool words are combined
/// (numpy's `MIX_MULT_R`).
pub const MIX_MULT_R: u32 = 0x4973_f715;

/// Right shift of the xorshift step that ends every hash and mix: half the
/// bits of a 32-bit word (numpy's `XSHIFT`).
pub const XSHIFT: u32 = 16;

/// Hashes one word with the running constant `hash_const`, advancing the
/// constant, exactly as numpy's `hashmix`.
fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut value = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    value = value.wrapping_mul(*hash_const);
    value ^ (value >> XSHIFT)
}

/// Combines two words irreversibly, exactly as numpy's `mix`.
fn mix(x: u32, y: u32) -> u32 {
    let result = MIX_MULT_L
        .wrapping_mul(x)
        .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    result ^ (result >> XSHIFT)
}

/// Splits a non-negative integer into little-endian 32-bit words the way
/// numpy coerces a Python `int`: zero is one zero word, anything else has no
/// high zero words.
fn int_words(value: u128) -> Vec<u32> {
    if value == 0 {
        return vec![0];
    }
    let mut words = Vec::with_capacity(4);
    let mut rest = value;
    while rest > 0 {
        words.push(rest as u32);
        rest >>= 32;
    }
    words
}

/// A reproducible source of seed words, bit for bit numpy's
/// `numpy.random.SeedSequence`.
///
/// Why: gymnasium seeds every environment with
/// `PCG64(SeedSequence(seed))`, so reproducing its episodes needs this exact
/// hash of the seed. The entropy is kept as little-endian 32-bit words, which
/// is how numpy sees it after coercion: an integer entropy `n` becomes the
/// words of `n` (see [`SeedSequence::from_u128`]), a `uint32` array (or a list
/// of integers below 2^32) is taken word for word (see
/// [`SeedSequence::from_words`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeedSequence {
    entropy: Vec<u32>,
    spawn_key: Vec<u64>,
    pool_size: usize,
    n_children_spawned: u64,
    pool: Vec<u32>,
}

impl SeedSequence {
    /// `SeedSequence(entropy)` for an integer seed, as gymnasium's
    /// `np_random(seed)` builds it.
    pub fn new(entropy: u64) -> Self {
        Self::from_u128(u128::from(entropy))
    }

    /// `SeedSequence(entropy)` for an integer seed of up to 128 bits, e.g. the
    /// 128-bit entropy that numpy draws for `SeedSequence()` and that
    /// gymnasium reports as the seed of an unseeded environment.
    pub fn from_u128(entropy: u128) -> Self {
        Self::from_parts(int_words(entropy), Vec::new(), DEFAULT_POOL_SIZE)
    }

    /// `SeedSequence(np.array(words, dtype=np.uint32))`: entropy given as
    /// little-endian 32-bit words, for seeds wider than 128 bits.
    ///
    /// Note that numpy distinguishes `[5, 0]` from the integer `5` (whose
    /// words are just `[5]`) once the entropy is longer than the pool or a
    /// spawn key is present; strip high zero words to get the integer's
    /// behaviour. An empty slice is accepted, as numpy accepts `[]`.
    pub fn from_words(words: &[u32]) -> Self {
        Self::from_parts(words.to_vec(), Vec::new(), DEFAULT_POOL_SIZE)
    }

    /// `SeedSequence()`: fresh entropy from the operating system (128 bits, as
    /// numpy's `randbits(pool_size * 32)`), for runs that need no replay but
    /// should still be able to report their seed via
    /// [`SeedSequence::entropy_u128`].
    pub fn from_entropy() -> Self {
        Self::from_u128(os_entropy::random_u128())
    }

    /// The general constructor, numpy's
    /// `SeedSequence(entropy, spawn_key=spawn_key, pool_size=pool_size)` with
    /// entropy given as words: lets callers rebuild any sequence numpy can
    /// make, including spawned children.
    ///
    /// Each spawn-key element is coerced like a Python `int` (one word below
    /// 2^32, two above).
    ///
    /// # Panics
    /// If `pool_size` is below [`DEFAULT_POOL_SIZE`], which numpy rejects.
    pub fn from_parts(entropy: Vec<u32>, spawn_key: Vec<u64>, pool_size: usize) -> Self {
        assert!(
            pool_size >= DEFAULT_POOL_SIZE,
            "The size of the entropy pool should be at least {DEFAULT_POOL_SIZE}"
        );
        let mut seq = SeedSequence {
            entropy,
            spawn_key,
            pool_size,
            n_children_spawned: 0,
            pool: Vec::new(),
        };
        seq.pool = seq.mixed_pool();
        seq
    }

    /// The same entropy with `spawn_key` as numpy's `spawn_key=` argument, so
    /// independent streams can be derived from one seed.
    pub fn with_spawn_key(self, spawn_key: Vec<u64>) -> Self {
        Self::from_parts(self.entropy, spawn_key, self.pool_size)
    }

    /// The same entropy and spawn key with a larger pool (numpy's
    /// `pool_size=`), for callers that replicate such sequences.
    ///
    /// # Panics
    /// If `pool_size` is below [`DEFAULT_POOL_SIZE`].
    pub fn with_pool_size(self, pool_size: usize) -> Self {
        Self::from_parts(self.entropy, self.spawn_key, pool_size)
    }

    /// The entropy words this sequence was built from (numpy's `.entropy`,
    /// split into little-endian 32-bit words).
    pub fn entropy_words(&self) -> &[u32] {
        &self.entropy
    }

    /// The entropy as an integer when it fits in 128 bits, which is how
    /// gymnasium reports `np_random_seed`; `None` for wider entropy.
    pub fn entropy_u128(&self) -> Option<u128> {
        if self.entropy.len() > 4 {
            return None;
        }
        Some(
            self.entropy
                .iter()
                .rev()
                .fold(0u128, |acc, &w| (acc << 32) | u128::from(w)),
        )
    }

    /// The spawn key (numpy's `.spawn_key`): empty for a root sequence, the
    /// path of child indices for a spawned one.
    pub fn spawn_key(&self) -> &[u64] {
        &self.spawn_key
    }

    /// Number of 32-bit words in the pool (numpy's `.pool_size`).
    pub fn pool_size(&self) -> usize {
        self.pool_size
    }

    /// How many children [`SeedSequence::spawn`] has handed out so far
    /// (numpy's `.n_children_spawned`), so the next ones get fresh keys.
    pub fn n_children_spawned(&self) -> u64 {
        self.n_children_spawned
    }

    /// The mixed entropy pool (numpy's `.pool`), exposed for checks.
    pub fn pool(&self) -> &[u32] {
        &self.pool
    }

    /// `n_words` 32-bit words of seed state, numpy's
    /// `generate_state(n_words, dtype=np.uint32)`.
    pub fn generate_state_u32(&self, n_words: usize) -> Vec<u32> {
        let mut hash_const = INIT_B;
        self.pool
            .iter()
            .cycle()
            .take(n_words)
            .map(|&word| {
                let mut value = word ^ hash_const;
                hash_const = hash_const.wrapping_mul(MULT_B);
                value = value.wrapping_mul(hash_const);
                value ^ (value >> XSHIFT)
            })
            .collect()
    }

    /// `n_words` 64-bit words of seed state, numpy's
    /// `generate_state(n_words, dtype=np.uint64)`: twice as many 32-bit words,
    /// paired little-endian (first word low). This is what seeds PCG64.
    pub fn generate_state_u64(&self, n_words: usize) -> Vec<u64> {
        self.generate_state_u32(2 * n_words)
            .chunks_exact(2)
            .map(|pair| u64::from(pair[0]) | (u64::from(pair[1]) << 32))
            .collect()
    }

    /// `n_children` independent child sequences, numpy's `spawn`: child `i`
    /// has this entropy and spawn key `self.spawn_key + (k,)` where `k`
    /// counts every child spawned so far, so repeated calls never repeat.
    pub fn spawn(&mut self, n_children: u64) -> Vec<SeedSequence> {
        let start = self.n_children_spawned;
        self.n_children_spawned += n_children;
        (start..start + n_children)
            .map(|i| {
                let mut key = self.spawn_key.clone();
                key.push(i);
                Self::from_parts(self.entropy.clone(), key, self.pool_size)
            })
            .collect()
    }

    /// Run entropy followed by the spawn key's words; with a spawn key, short
    /// run entropy is first zero-padded to the pool size (numpy's fix for
    /// gh-16539, applied only when a spawn key exists to keep old streams).
    fn assembled_entropy(&self) -> Vec<u32> {
        let mut words = self.entropy.clone();
        if !self.spawn_key.is_empty() && words.len() < self.pool_size {
            words.resize(self.pool_size, 0);
        }
        for &k in &self.spawn_key {
            words.extend(int_words(u128::from(k)));
        }
        words
    }

    /// numpy's `mix_entropy`: hash the first `pool_size` words into the pool,
    /// cross-mix every pool word into every other, then fold in the rest.
    fn mixed_pool(&self) -> Vec<u32> {
        let entropy = self.assembled_entropy();
        let mut hash_const = INIT_A;
        let mut pool: Vec<u32> = (0..self.pool_size)
            .map(|i| hashmix(entropy.get(i).copied().unwrap_or(0), &mut hash_const))
            .collect();
        for i_src in 0..self.pool_size {
            for i_dst in 0..self.pool_size {
                if i_src != i_dst {
                    let hashed = hashmix(pool[i_src], &mut hash_const);
                    pool[i_dst] = mix(pool[i_dst], hashed);
                }
            }
        }
        for &word in entropy.iter().skip(self.pool_size) {
            for slot in pool.iter_mut() {
                *slot = mix(*slot, hashmix(word, &mut hash_const));
            }
        }
        pool
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn int_words_matches_python_int_coercion() {
        assert_eq!(int_words(0), vec![0]);
        assert_eq!(int_words(5), vec![5]);
        assert_eq!(int_words(1 << 32), vec![0, 1]);
        assert_eq!(int_words(u128::MAX), vec![u32::MAX; 4]);
    }

    #[test]
    fn entropy_round_trips_through_u128() {
        let seq = SeedSequence::from_u128(0x1234_5678_9abc_def0_1111_2222_3333_4444);
        assert_eq!(
            seq.entropy_u128(),
            Some(0x1234_5678_9abc_def0_1111_2222_3333_4444)
        );
        assert_eq!(SeedSequence::from_words(&[1; 5]).entropy_u128(), None);
    }

    #[test]
    fn spawn_counts_children() {
        let mut root = SeedSequence::new(7);
        let a = root.spawn(2);
        let b = root.spawn(1);
        assert_eq!(a[1].spawn_key(), &[1]);
        assert_eq!(b[0].spawn_key(), &[2]);
        assert_eq!(root.n_children_spawned(), 3);
        assert_eq!(b[0], SeedSequence::new(7).with_spawn_key(vec![2]));
    }
}
