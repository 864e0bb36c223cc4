//! Flush-to-zero while the network computes.
//!
//! Adam's second moments and small gradients drift into the subnormal range
//! (below 1.2e-38), where x86 arithmetic takes a slow microcode path: about
//! 25% of an update at batch 64 on this machine class. [`FlushDenormals`]
//! sets MXCSR's FTZ (flush results to zero) and DAZ (read subnormal inputs
//! as zero) bits for the current thread and restores the previous MXCSR
//! when dropped, so the physics (Box2D, which must match gymnasium) never
//! runs with them. Runs stay deterministic: the same config sets the same
//! bits at the same points every time. On other architectures it does
//! nothing.

/// While alive, subnormal floats are flushed to zero on this thread (x86_64).
#[derive(Debug)]
pub struct FlushDenormals {
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    saved: Option<u32>,
}

#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);

impl FlushDenormals {
    /// Sets FTZ and DAZ if `enabled` (and on x86_64); otherwise a no-op guard.
    pub fn new(enabled: bool) -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        if enabled {
            let saved = read_mxcsr();
            write_mxcsr(saved | FTZ_DAZ);
            return FlushDenormals { saved: Some(saved) };
        }
        let _ = enabled;
        FlushDenormals { saved: None }
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if let Some(saved) = self.saved {
            write_mxcsr(saved);
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn read_mxcsr() -> u32 {
    let mut value: u32 = 0;
    // SAFETY: stmxcsr stores the 32-bit MXCSR register to the given address,
    // which is a valid, aligned, writable u32.
    unsafe {
        core::arch::asm!("stmxcsr [{}]", in(reg) &mut value, options(nostack, preserves_flags));
    }
    value
}

#[cfg(target_arch = "x86_64")]
fn write_mxcsr(value: u32) {
    // SAFETY: ldmxcsr loads MXCSR from a valid u32; the values written are
    // the saved register or it with FTZ/DAZ set, both valid MXCSR settings.
    unsafe {
        core::arch::asm!("ldmxcsr [{}]", in(reg) &value, options(nostack, preserves_flags, readonly));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flushes_inside_and_restores_after() {
        let tiny = std::hint::black_box(1e-30f32);
        let scale = std::hint::black_box(1e-10f32);
        assert!(tiny * scale > 0.0, "subnormal without the guard");
        {
            let _guard = FlushDenormals::new(true);
            if cfg!(target_arch = "x86_64") {
                assert_eq!(
                    std::hint::black_box(tiny) * std::hint::black_box(scale),
                    0.0
                );
            }
        }
        assert!(std::hint::black_box(tiny) * std::hint::black_box(scale) > 0.0);
    }
}
