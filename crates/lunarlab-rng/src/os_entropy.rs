//! Fresh, unpredictable seed material from the standard library alone.

use std::collections::hash_map::RandomState;
use std::hash::{BuildHasher, Hasher};
use std::io::Read;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

/// 128 random bits: the operating system's `/dev/urandom` where it exists,
/// else a fallback mixing std's per-process random hash keys with the clock,
/// a stack address and a call counter, so two calls never agree.
pub(crate) fn random_u128() -> u128 {
    let mut bytes = [0u8; 16];
    let from_os = std::fs::File::open("/dev/urandom")
        .and_then(|mut file| file.read_exact(&mut bytes))
        .is_ok();
    if from_os {
        u128::from_le_bytes(bytes)
    } else {
        (u128::from(fallback_u64()) << 64) | u128::from(fallback_u64())
    }
}

/// One 64-bit value from a freshly keyed SipHash over the clock, a stack
/// address and a process-wide counter.
fn fallback_u64() -> u64 {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut hasher = RandomState::new().build_hasher();
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let marker = 0u8;
    hasher.write_u128(now);
    hasher.write_usize(std::ptr::addr_of!(marker) as usize);
    hasher.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    hasher.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_differ() {
        assert_ne!(random_u128(), random_u128());
        assert_ne!(fallback_u64(), fallback_u64());
    }
}
