//! The bytes of a safetensors file: writing one canonically and
//! atomically, reading one back with tensors checked for dtype and length,
//! and the FNV-1a checksum over a checkpoint's tensors.
//!
//! Kept apart from [`super`] so the checkpoint's layout (which tensors, what
//! state) reads without the byte handling under it.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::DqnError;

/// A checkpoint error naming the file, so a refused resume says which one.
pub(super) fn bad(path: &Path, reason: impl Into<String>) -> DqnError {
    DqnError::Checkpoint {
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
pub(super) fn checksum<'a>(tensors: impl Iterator<Item = &'a [u8]>) -> u64 {
    tensors.fold(0xcbf2_9ce4_8422_2325, fnv1a)
}

/// Writes `bytes` to `path` atomically (through `lunarlab-io`), creating
/// its folder if needed.
pub(super) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DqnError> {
    let io = |source| DqnError::Io {
        action: "cannot write",
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(io)?;
    }
    lunarlab_io::write_atomic(path, bytes).map_err(io)
}

pub(super) fn serialize(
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
pub(super) fn parse_safetensors<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<SafeTensors<'a>, DqnError> {
    SafeTensors::deserialize(bytes).map_err(|e| {
        bad(
            path,
            format!("not a complete safetensors file (truncated or corrupt?): {e}"),
        )
    })
}

/// The file's bytes, with its path in the error.
pub(super) fn read(path: &Path) -> Result<Vec<u8>, DqnError> {
    fs::read(path).map_err(|source| DqnError::Io {
        action: "cannot read",
        path: path.to_path_buf(),
        source,
    })
}

/// Tensor `name` as `len` little-endian f32s; another dtype or length is
/// an error rather than a silently wrong network.
pub(super) fn f32s(
    path: &Path,
    st: &SafeTensors,
    name: &str,
    len: usize,
) -> Result<Vec<f32>, DqnError> {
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
pub(super) fn u8s(
    path: &Path,
    st: &SafeTensors,
    name: &str,
    len: usize,
) -> Result<Vec<u8>, DqnError> {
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
pub(super) fn le_bytes(values: &[f32]) -> Vec<u8> {
    if cfg!(target_endian = "little") {
        bytemuck::cast_slice(values).to_vec()
    } else {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }
}
