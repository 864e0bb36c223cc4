//! Checkpoints of a training run: a small versioned binary format, written
//! atomically, read back with a clear error for anything that is not a
//! whole, intact checkpoint of this version.
//!
//! # Format (version 2, little-endian)
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `LLTAB\r\n\x1a` (a text-mode copy mangles the `\r\n`; `\x1a` stops a DOS `type`) |
//! | 4 | format version, `u32` |
//! | 8 | payload length, `u64` |
//! | 8 | FNV-1a 64 checksum of the payload |
//! | n | payload |
//!
//! The payload: the run's [`TabularConfig`] as JSON (`u32` length first),
//! the run seed, episodes completed and environment steps taken (`u64`
//! each), the exploration and
//! episode-seed streams (PCG64 state and increment as `u128`, the buffered
//! half-word flag as `u8` and value as `u32`), then the table: a kind byte
//! (1 = paper coder, 2 = hashed), and for the paper coder a count and the
//! sorted `(tiling u16, 8 x i32 indices, 4 x f64 values)` entries; for the
//! hashed coder the collision count, a count, the sorted `(tiling, indices,
//! slot u32)` entries and the slots' `4 x f64` weights. Floats are stored as
//! their bits, so a round trip is exact; entries are sorted, so the same
//! table always gives the same bytes.

use std::path::Path;

use lunarlab_env::ACTIONS;
use lunarlab_rng::Pcg64State;

use crate::table::Coder;
use crate::{CheckpointError, TabularConfig, TabularError, Tile};

/// The first 8 bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"LLTAB\r\n\x1a";

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 2;

const HEADER_LEN: usize = 8 + 4 + 8 + 8;
const KIND_PAPER: u8 = 1;
const KIND_HASHED: u8 = 2;

/// Everything a run needs to continue exactly where it stopped (at an
/// episode boundary).
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The run's configuration.
    pub config: TabularConfig,
    /// The seed the run was started with.
    pub run_seed: u64,
    /// Training episodes completed.
    pub episodes_completed: u64,
    /// Environment steps taken in them.
    pub env_steps: u64,
    /// State of the exploration stream.
    pub exploration_rng: Pcg64State,
    /// State of the episode-seed stream.
    pub seed_rng: Pcg64State,
    /// The table.
    pub q: Coder,
}

/// FNV-1a, 64 bits: a dependency-free checksum that catches flipped or
/// shuffled bytes (not an authenticity check).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn put_tile(out: &mut Vec<u8>, tile: &Tile) {
    out.extend_from_slice(&tile.tiling.to_le_bytes());
    for c in tile.coords {
        out.extend_from_slice(&c.to_le_bytes());
    }
}

fn put_values(out: &mut Vec<u8>, values: &[f64; ACTIONS]) {
    for v in values {
        out.extend_from_slice(&v.to_bits().to_le_bytes());
    }
}

fn put_rng(out: &mut Vec<u8>, state: &Pcg64State) {
    out.extend_from_slice(&state.state.to_le_bytes());
    out.extend_from_slice(&state.inc.to_le_bytes());
    out.push(u8::from(state.has_uint32));
    out.extend_from_slice(&state.uinteger.to_le_bytes());
}

/// Reads the payload front to back; running out of bytes is malformed
/// (the checksum already passed, so the writer and reader disagree).
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CheckpointError> {
        if self.bytes.len() < N {
            return Err(CheckpointError::Malformed(format!(
                "payload ends inside {what}"
            )));
        }
        let (head, rest) = self.bytes.split_at(N);
        self.bytes = rest;
        Ok(head.try_into().expect("split at N"))
    }

    fn u8(&mut self, what: &str) -> Result<u8, CheckpointError> {
        Ok(self.take::<1>(what)?[0])
    }
    fn u16(&mut self, what: &str) -> Result<u16, CheckpointError> {
        Ok(u16::from_le_bytes(self.take(what)?))
    }
    fn u32(&mut self, what: &str) -> Result<u32, CheckpointError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }
    fn u64(&mut self, what: &str) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }
    fn u128(&mut self, what: &str) -> Result<u128, CheckpointError> {
        Ok(u128::from_le_bytes(self.take(what)?))
    }

    fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8], CheckpointError> {
        if self.bytes.len() < n {
            return Err(CheckpointError::Malformed(format!(
                "payload ends inside {what}"
            )));
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }

    fn count(&mut self, entry_len: usize, what: &str) -> Result<usize, CheckpointError> {
        let n = self.u64(what)?;
        if n.saturating_mul(entry_len as u64) > self.bytes.len() as u64 {
            return Err(CheckpointError::Malformed(format!(
                "{n} {what} do not fit in the payload"
            )));
        }
        Ok(n as usize)
    }

    fn tile(&mut self) -> Result<Tile, CheckpointError> {
        let tiling = self.u16("a tile")?;
        let mut coords = [0i32; 8];
        for c in &mut coords {
            *c = i32::from_le_bytes(self.take("a tile")?);
        }
        Ok(Tile { tiling, coords })
    }

    fn values(&mut self) -> Result<[f64; ACTIONS], CheckpointError> {
        let mut values = [0.0; ACTIONS];
        for v in &mut values {
            *v = f64::from_bits(self.u64("tile values")?);
        }
        Ok(values)
    }

    fn rng(&mut self) -> Result<Pcg64State, CheckpointError> {
        Ok(Pcg64State {
            state: self.u128("a random stream")?,
            inc: self.u128("a random stream")?,
            has_uint32: self.u8("a random stream")? != 0,
            uinteger: self.u32("a random stream")?,
        })
    }
}

const TILE_LEN: usize = 2 + 8 * 4;
const VALUES_LEN: usize = 8 * ACTIONS;

impl Checkpoint {
    /// The checkpoint's bytes, header included.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut payload = Vec::new();
        let config = serde_json::to_vec(&self.config).expect("the config serialises to JSON");
        payload.extend_from_slice(&(config.len() as u32).to_le_bytes());
        payload.extend_from_slice(&config);
        payload.extend_from_slice(&self.run_seed.to_le_bytes());
        payload.extend_from_slice(&self.episodes_completed.to_le_bytes());
        payload.extend_from_slice(&self.env_steps.to_le_bytes());
        put_rng(&mut payload, &self.exploration_rng);
        put_rng(&mut payload, &self.seed_rng);
        match &self.q {
            Coder::Paper(coder) => {
                payload.push(KIND_PAPER);
                let entries = coder.entries();
                payload.extend_from_slice(&(entries.len() as u64).to_le_bytes());
                for (tile, values) in &entries {
                    put_tile(&mut payload, tile);
                    put_values(&mut payload, values);
                }
            }
            Coder::Hashed(coder) => {
                payload.push(KIND_HASHED);
                payload.extend_from_slice(&coder.collisions().to_le_bytes());
                let (slots, weights) = coder.entries();
                payload.extend_from_slice(&(slots.len() as u64).to_le_bytes());
                for (tile, slot) in &slots {
                    put_tile(&mut payload, tile);
                    payload.extend_from_slice(&slot.to_le_bytes());
                }
                for values in weights {
                    put_values(&mut payload, values);
                }
            }
        }
        let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&fnv1a64(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        bytes
    }

    /// Decodes a checkpoint, refusing foreign, truncated, corrupt or
    /// newer-version bytes with an error that says which.
    pub fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
        let magic_len = bytes.len().min(MAGIC.len());
        if bytes[..magic_len] != MAGIC[..magic_len] {
            return Err(CheckpointError::NotACheckpoint);
        }
        if bytes.len() < HEADER_LEN {
            return Err(CheckpointError::Truncated {
                needed: HEADER_LEN as u64,
                available: bytes.len() as u64,
            });
        }
        let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(CheckpointError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let payload_len = word(12);
        let stored = word(20);
        let available = (bytes.len() - HEADER_LEN) as u64;
        if available < payload_len {
            return Err(CheckpointError::Truncated {
                needed: HEADER_LEN as u64 + payload_len,
                available: bytes.len() as u64,
            });
        }
        if available > payload_len {
            return Err(CheckpointError::Malformed(format!(
                "{} bytes after the payload",
                available - payload_len
            )));
        }
        let payload = &bytes[HEADER_LEN..];
        let found = fnv1a64(payload);
        if found != stored {
            return Err(CheckpointError::Corrupt { stored, found });
        }
        Checkpoint::decode_payload(payload)
    }

    fn decode_payload(payload: &[u8]) -> Result<Checkpoint, CheckpointError> {
        let mut r = Reader { bytes: payload };
        let config_len = r.u32("the config length")? as usize;
        let config: TabularConfig = serde_json::from_slice(r.bytes(config_len, "the config")?)
            .map_err(|e| CheckpointError::Malformed(format!("config: {e}")))?;
        config
            .validate()
            .map_err(|e| CheckpointError::Malformed(format!("config: {e}")))?;
        let run_seed = r.u64("the run seed")?;
        let episodes_completed = r.u64("the episode count")?;
        let env_steps = r.u64("the step count")?;
        let exploration_rng = r.rng()?;
        let seed_rng = r.rng()?;
        let mut q =
            Coder::new(&config.coder).map_err(|e| CheckpointError::Malformed(e.to_string()))?;
        let kind = r.u8("the table kind")?;
        match (&mut q, kind) {
            (Coder::Paper(coder), KIND_PAPER) => {
                let n = r.count(TILE_LEN + VALUES_LEN, "paper-coder tiles")?;
                let mut entries = Vec::with_capacity(n);
                for _ in 0..n {
                    entries.push((r.tile()?, r.values()?));
                }
                coder.set_entries(entries);
            }
            (Coder::Hashed(coder), KIND_HASHED) => {
                let collisions = r.u64("the collision count")?;
                let n = r.count(TILE_LEN + 4 + VALUES_LEN, "hashed-coder tiles")?;
                let mut slots = Vec::with_capacity(n);
                for _ in 0..n {
                    slots.push((r.tile()?, r.u32("a slot")?));
                }
                let mut weights = Vec::with_capacity(n);
                for _ in 0..n {
                    weights.push(r.values()?);
                }
                coder
                    .set_entries(slots, weights, collisions)
                    .map_err(CheckpointError::Malformed)?;
            }
            (_, kind) => {
                return Err(CheckpointError::Malformed(format!(
                    "table kind {kind} does not match the config's coder {:?}",
                    config.coder.kind
                )))
            }
        }
        if !r.bytes.is_empty() {
            return Err(CheckpointError::Malformed(format!(
                "{} unread bytes at the end of the payload",
                r.bytes.len()
            )));
        }
        Ok(Checkpoint {
            config,
            run_seed,
            episodes_completed,
            env_steps,
            exploration_rng,
            seed_rng,
            q,
        })
    }

    /// Writes the checkpoint atomically (through `lunarlab-io`): a crash
    /// leaves either the old file or the new one, never half of one.
    pub fn save(&self, path: &Path) -> Result<(), TabularError> {
        let io = |source| TabularError::Io {
            action: "cannot write checkpoint",
            path: path.to_path_buf(),
            source,
        };
        lunarlab_io::write_atomic(path, &self.to_bytes()).map_err(io)
    }

    /// Reads and decodes a checkpoint file.
    pub fn load(path: &Path) -> Result<Checkpoint, TabularError> {
        let bytes = std::fs::read(path).map_err(|source| TabularError::Io {
            action: "cannot read checkpoint",
            path: path.to_path_buf(),
            source,
        })?;
        Checkpoint::from_bytes(&bytes).map_err(|source| TabularError::Checkpoint {
            path: path.to_path_buf(),
            source,
        })
    }
}
