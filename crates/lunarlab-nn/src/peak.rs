//! [`fma_peak`]: one core's floating-point peak, measured, for benchmarks
//! that report a share of it (`bench_update` in lunarlab-dqn,
//! `bench_train` in lunarlab-ac).

use std::time::Instant;

use crate::KernelPath;

/// One core's measured FMA throughput.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FmaPeak {
    /// f32 GFLOP/s (an FMA counts as 2 FLOP).
    pub gflops: f64,
    /// The vectors the loop used: `avx512`, `avx2` or `scalar`.
    pub simd: &'static str,
}

/// One core's f32 FMA peak in GFLOP/s on this CPU, measured rather than
/// computed from the clock (the clock `/proc/cpuinfo` reports is the
/// nominal one in VMs) and with the widest vectors the CPU has, not an
/// assumed width: 12 independent chains of vector FMAs (enough to hide the
/// latency on both FMA units), the best of 5 timings of 2 million rounds.
/// Takes a few tens of milliseconds, on the calling thread.
pub fn fma_peak() -> FmaPeak {
    let (per_call, simd, lanes): (fn(u64) -> f32, _, _) = if KernelPath::Avx512.supported() {
        (fma_loop_avx512, "avx512", 16.0)
    } else if KernelPath::Avx2.supported() {
        (fma_loop_avx2, "avx2", 8.0)
    } else {
        (fma_loop_scalar, "scalar", 1.0)
    };
    let iterations = 2_000_000u64;
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        std::hint::black_box(per_call(std::hint::black_box(iterations)));
        best = best.min(t.elapsed().as_secs_f64());
    }
    let flop = iterations as f64 * 12.0 * lanes * 2.0;
    FmaPeak {
        gflops: flop / best / 1e9,
        simd,
    }
}

fn fma_loop_avx512(iterations: u64) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn run(iterations: u64) -> f32 {
            use std::arch::x86_64::*;
            let (x, y) = (_mm512_set1_ps(0.999_999), _mm512_set1_ps(1e-7));
            let mut acc = [_mm512_set1_ps(1.0); 12];
            for _ in 0..iterations {
                for a in &mut acc {
                    *a = _mm512_fmadd_ps(*a, x, y);
                }
            }
            acc.iter().map(|a| _mm512_reduce_add_ps(*a)).sum()
        }
        // SAFETY: called only when the CPU has AVX-512F.
        unsafe { run(iterations) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    fma_loop_scalar(iterations)
}

fn fma_loop_avx2(iterations: u64) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        fn run(iterations: u64) -> f32 {
            use std::arch::x86_64::*;
            let (x, y) = (_mm256_set1_ps(0.999_999), _mm256_set1_ps(1e-7));
            let mut acc = [_mm256_set1_ps(1.0); 12];
            for _ in 0..iterations {
                for a in &mut acc {
                    *a = _mm256_fmadd_ps(*a, x, y);
                }
            }
            let mut out = [0.0f32; 8];
            let sum = acc
                .iter()
                .fold(_mm256_setzero_ps(), |s, a| _mm256_add_ps(s, *a));
            // SAFETY: out holds 8 values.
            unsafe { _mm256_storeu_ps(out.as_mut_ptr(), sum) };
            out.iter().sum()
        }
        // SAFETY: called only when the CPU has AVX2 and FMA.
        unsafe { run(iterations) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    fma_loop_scalar(iterations)
}

fn fma_loop_scalar(iterations: u64) -> f32 {
    let mut acc = [1.0f32; 12];
    for _ in 0..iterations {
        for a in &mut acc {
            *a = a.mul_add(0.999_999, 1e-7);
        }
    }
    acc.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_is_positive_and_names_its_vectors() {
        let peak = fma_peak();
        assert!(peak.gflops.is_finite() && peak.gflops > 0.0, "{peak:?}");
        assert!(["avx512", "avx2", "scalar"].contains(&peak.simd));
    }
}
