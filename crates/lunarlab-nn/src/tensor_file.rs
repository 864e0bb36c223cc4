//! The bytes of a safetensors file, for every agent family's checkpoints
//! and weight files: writing one canonically and atomically, reading one
//! back with tensors checked for dtype and length, and the FNV-1a checksum
//! over a checkpoint's tensors.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::NnError;

/// A checkpoint error naming the file, so a refused resume says which one.
pub fn bad(path: &Path, reason: impl Into<String>) -> NnError {
    NnError::File {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// One FNV-1a 64 step over `bytes`: cheap, and enough to tell a damaged
/// file from a whole one (it is no defence against tampering).
fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

/// FNV-1a 64 over `tensors` in the order given (a checkpoint's, by name).
pub fn checksum<'a>(tensors: impl Iterator<Item = &'a [u8]>) -> u64 {
    tensors.fold(0xcbf2_9ce4_8422_2325, fnv1a)
}

/// Writes `bytes` to `path` atomically (through `lunarlab-io`), creating
/// its folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), NnError> {
    let io = |source| NnError::Io {
        action: "cannot write",
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(io)?;
    }
    lunarlab_io::write_atomic(path, bytes).map_err(io)
}

/// A safetensors file of `tensors` (by name: dtype, shape, bytes) and
/// `metadata`, its header canonical (see [`canonical_header`]).
pub fn serialize(
    tensors: &BTreeMap<&str, (Dtype, Vec<usize>, &[u8])>,
    metadata: HashMap<String, String>,
) -> Vec<u8> {
    let views = tensors.iter().map(|(name, (dtype, shape, data))| {
        let view = TensorView::new(*dtype, shape.clone(), data).expect("shape matches data");
        (name.to_string(), view)
    });
    let bytes =
        safetensors::tensor::serialize(views, &Some(metadata)).expect("valid tensors serialise");
    canonical_header(bytes)
}

/// Rewrites a safetensors file's JSON header with its keys sorted.
///
/// `safetensors` takes the metadata as a `HashMap`, whose iteration order
/// changes from process to process, so the same weights would give
/// different bytes; sorting the header (serde_json's map is ordered) makes
/// the same state give the same file, bit for bit. The header stays padded
/// with spaces to a multiple of 8 bytes, as the format requires.
fn canonical_header(bytes: Vec<u8>) -> Vec<u8> {
    let len = u64::from_le_bytes(bytes[..8].try_into().expect("an 8-byte length")) as usize;
    let header: serde_json::Value =
        serde_json::from_slice(&bytes[8..8 + len]).expect("safetensors writes JSON");
    let mut json = serde_json::to_vec(&header).expect("JSON serialises");
    while !json.len().is_multiple_of(8) {
        json.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + json.len() + bytes.len() - 8 - len);
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&bytes[8 + len..]);
    out
}

/// Parses a safetensors file, saying "truncated or corrupt" when it is not one.
pub fn parse_safetensors<'a>(path: &Path, bytes: &'a [u8]) -> Result<SafeTensors<'a>, NnError> {
    SafeTensors::deserialize(bytes).map_err(|e| {
        bad(
            path,
            format!("not a complete safetensors file (truncated or corrupt?): {e}"),
        )
    })
}

/// The file's bytes, with its path in the error.
pub fn read(path: &Path) -> Result<Vec<u8>, NnError> {
    fs::read(path).map_err(|source| NnError::Io {
        action: "cannot read",
        path: path.to_path_buf(),
        source,
    })
}

/// Tensor `name` as `len` little-endian f32s; another dtype or length is
/// an error rather than a silently wrong network.
pub fn f32s(path: &Path, st: &SafeTensors, name: &str, len: usize) -> Result<Vec<f32>, NnError> {
    let t = st
        .tensor(name)
        .map_err(|e| bad(path, format!("tensor {name}: {e}")))?;
    if t.dtype() != Dtype::F32 || t.data().len() != len * 4 {
        return Err(bad(
            path,
            format!(
                "tensor {name} is {:?} {:?}, expected F32 with {len} values",
                t.dtype(),
                t.shape()
            ),
        ));
    }
    Ok(t.data()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect())
}

/// Tensor `name` as `len` bytes, checked like [`f32s`].
pub fn u8s(path: &Path, st: &SafeTensors, name: &str, len: usize) -> Result<Vec<u8>, NnError> {
    let t = st
        .tensor(name)
        .map_err(|e| bad(path, format!("tensor {name}: {e}")))?;
    if t.dtype() != Dtype::U8 || t.data().len() != len {
        return Err(bad(
            path,
            format!(
                "tensor {name} is {:?} {:?}, expected U8 with {len} values",
                t.dtype(),
                t.shape()
            ),
        ));
    }
    Ok(t.data().to_vec())
}

/// `values` as little-endian bytes, the format's byte order on any host.
pub fn le_bytes(values: &[f32]) -> Vec<u8> {
    if cfg!(target_endian = "little") {
        bytemuck::cast_slice(values).to_vec()
    } else {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }
}

/// Writes f32 tensors `(name, shape, values)` and `metadata` as a
/// safetensors file, atomically (a weights file of either deep family).
pub fn write_f32_tensors(
    path: &Path,
    tensors: &[(&str, &[usize], &[f32])],
    metadata: HashMap<String, String>,
) -> Result<(), NnError> {
    let blobs: Vec<Vec<u8>> = tensors.iter().map(|(_, _, v)| le_bytes(v)).collect();
    let map: BTreeMap<&str, (Dtype, Vec<usize>, &[u8])> = tensors
        .iter()
        .zip(&blobs)
        .map(|((name, shape, _), blob)| (*name, (Dtype::F32, shape.to_vec(), blob.as_slice())))
        .collect();
    write_atomic(path, &serialize(&map, metadata))
}

/// One tensor of a checkpoint: name, dtype, shape, little-endian bytes.
pub type Blob = (String, Dtype, Vec<usize>, Vec<u8>);

/// Writes a checkpoint atomically: `blobs`, and as metadata its `format`,
/// `version`, `state` (JSON) and `checksum` ([`checksum`] over every
/// tensor's bytes in name order).
pub fn write_checkpoint(
    path: &Path,
    (format, version): (&str, u32),
    blobs: &[Blob],
    state: String,
) -> Result<(), NnError> {
    let tensors: BTreeMap<&str, (Dtype, Vec<usize>, &[u8])> = blobs
        .iter()
        .map(|(name, dtype, shape, bytes)| (name.as_str(), (*dtype, shape.clone(), &bytes[..])))
        .collect();
    let sum = checksum(tensors.values().map(|(_, _, d)| *d));
    let metadata = HashMap::from([
        ("format".to_string(), format.to_string()),
        ("version".to_string(), version.to_string()),
        ("checksum".to_string(), format!("{sum:016x}")),
        ("state".to_string(), state),
    ]);
    write_atomic(path, &serialize(&tensors, metadata))
}

/// Checks that `bytes` are a checkpoint of `format` (`kind` names it in
/// the message: "a DQN checkpoint") at `version`, whose tensors match its
/// checksum, and returns its tensors and its `state`: a file from another
/// tool or version, or a damaged one, is refused before anything is built
/// from it.
pub fn read_checkpoint<'a>(
    path: &Path,
    bytes: &'a [u8],
    (format, kind, version): (&str, &str, u32),
) -> Result<(SafeTensors<'a>, String), NnError> {
    let st = parse_safetensors(path, bytes)?;
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| bad(path, e.to_string()))?;
    let meta = meta.metadata().clone().unwrap_or_default();
    let get = |k: &str| {
        meta.get(k)
            .ok_or_else(|| bad(path, format!("metadata has no `{k}`")))
    };
    if get("format")? != format {
        return Err(bad(
            path,
            format!("format is `{}`, not {kind}", get("format")?),
        ));
    }
    if get("version")? != &version.to_string() {
        return Err(bad(
            path,
            format!(
                "format version {} (this build reads version {version})",
                get("version")?
            ),
        ));
    }
    let mut names: Vec<&String> = st.names();
    names.sort();
    let tensors: Vec<&[u8]> = names
        .iter()
        .map(|n| st.tensor(n).map(|t| t.data()))
        .collect::<Result<_, _>>()
        .map_err(|e| bad(path, e.to_string()))?;
    if &format!("{:016x}", checksum(tensors.into_iter())) != get("checksum")? {
        return Err(bad(path, "checksum mismatch: the file is corrupt"));
    }
    let state = get("state")?.clone();
    Ok((st, state))
}

/// A PCG64 state in a checkpoint's JSON, its 128-bit words as hex strings
/// (u128 does not fit JSON numbers).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RngState {
    state: String,
    inc: String,
    has_uint32: bool,
    uinteger: u32,
}

impl RngState {
    /// The stored form of `state`.
    pub fn of(state: lunarlab_rng::Pcg64State) -> RngState {
        RngState {
            state: format!("{:x}", state.state),
            inc: format!("{:x}", state.inc),
            has_uint32: state.has_uint32,
            uinteger: state.uinteger,
        }
    }

    /// The state back; a malformed word is an error naming `path`.
    pub fn parse(&self, path: &Path) -> Result<lunarlab_rng::Pcg64State, NnError> {
        let word =
            |s: &str| u128::from_str_radix(s, 16).map_err(|e| bad(path, format!("rng state: {e}")));
        Ok(lunarlab_rng::Pcg64State {
            state: word(&self.state)?,
            inc: word(&self.inc)?,
            has_uint32: self.has_uint32,
            uinteger: self.uinteger,
        })
    }
}
