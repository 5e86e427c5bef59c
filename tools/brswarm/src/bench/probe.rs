//! Measurements of the core itself: its clock (a chain of dependent register-register
//! integer adds, one cycle each; immediates are not used because recent Intel cores
//! fold small immediate adds at rename) and the peak of fused multiply-adds at each kernel width (independent
//! chains), per CPU-second of the measuring thread.

use brswarm_game::Kernel;

use super::clock::thread_cpu_s;

/// Dependent adds per loop iteration of the clock probe.
const CHAIN: u64 = 32;

/// The core clock (GHz) measured from a chain of dependent 1-cycle integer adds: the
/// best of `reps` runs of ≈ 20 ms each, per CPU-second of this thread (so time the
/// hypervisor or other processes take is not counted). `None` off x86-64 or when the
/// thread clock is unavailable.
pub fn measured_clock_ghz(reps: usize) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        let iters = 1_000_000u64;
        let mut best: Option<f64> = None;
        for _ in 0..reps.max(1) {
            let t0 = thread_cpu_s()?;
            let x = add_chain(iters);
            let dt = thread_cpu_s()? - t0;
            std::hint::black_box(x);
            if dt > 0.0 {
                let ghz = (iters * CHAIN) as f64 / dt / 1e9;
                best = Some(best.map_or(ghz, |b: f64| b.max(ghz)));
            }
        }
        best
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = reps;
        None
    }
}

#[cfg(target_arch = "x86_64")]
fn add_chain(iters: u64) -> u64 {
    let mut x: u64 = 0;
    // SAFETY: integer adds and a counted loop on registers only.
    unsafe {
        std::arch::asm!(
            "2:",
            ".rept 32",
            "add {x}, {one}",
            ".endr",
            "dec {n}",
            "jnz 2b",
            x = inout(reg) x,
            one = in(reg) 1u64,
            n = inout(reg) iters => _,
            options(nomem, nostack),
        );
    }
    x
}

/// Measured peak of f32 fused multiply-adds on `kernel` (lane operations per CPU-second
/// of this thread; 12 independent accumulators so latency is hidden), the best of `reps`
/// runs. `None` when the CPU cannot run the kernel or off x86-64.
pub fn fma_peak_lane_ops(kernel: Kernel, reps: usize) -> Option<f64> {
    if !kernel.is_available() {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    {
        let iters = 2_000_000u64;
        let mut best: Option<f64> = None;
        for _ in 0..reps.max(1) {
            let t0 = thread_cpu_s()?;
            let (x, lanes) = match kernel {
                // SAFETY: `is_available` checked the CPU above.
                Kernel::Avx512 => (unsafe { fma_avx512(iters) }, 16),
                // SAFETY: as above.
                Kernel::Avx2 => (unsafe { fma_avx2(iters) }, 8),
                Kernel::Scalar => (fma_sse2(iters), 4),
            };
            let dt = thread_cpu_s()? - t0;
            std::hint::black_box(x);
            if dt > 0.0 {
                let ops = (iters * 12 * lanes) as f64 / dt;
                best = Some(best.map_or(ops, |b: f64| b.max(ops)));
            }
        }
        best
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = reps;
        None
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn fma_avx512(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    let (m, a) = (_mm512_set1_ps(0.999_999), _mm512_set1_ps(1e-7));
    let mut acc = [_mm512_set1_ps(1.0); 12];
    for _ in 0..std::hint::black_box(iters) {
        for x in &mut acc {
            *x = _mm512_fmadd_ps(*x, m, a);
        }
    }
    acc.iter().map(|&x| _mm512_reduce_add_ps(x)).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_avx2(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    let (m, a) = (_mm256_set1_ps(0.999_999), _mm256_set1_ps(1e-7));
    let mut acc = [_mm256_set1_ps(1.0); 12];
    for _ in 0..std::hint::black_box(iters) {
        for x in &mut acc {
            *x = _mm256_fmadd_ps(*x, m, a);
        }
    }
    let mut out = [0.0f32; 8];
    let mut total = 0.0;
    for x in acc {
        // SAFETY: `out` holds 8 f32.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), x) };
        total += out.iter().sum::<f32>();
    }
    total
}

/// The scalar path's 128-bit equivalent: separate mul and add (what SSE2 has).
#[cfg(target_arch = "x86_64")]
fn fma_sse2(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of x86-64.
    unsafe {
        let (m, a) = (_mm_set1_ps(0.999_999), _mm_set1_ps(1e-7));
        let mut acc = [_mm_set1_ps(1.0); 12];
        for _ in 0..std::hint::black_box(iters) {
            for x in &mut acc {
                *x = _mm_add_ps(_mm_mul_ps(*x, m), a);
            }
        }
        let mut out = [0.0f32; 4];
        let mut total = 0.0;
        for x in acc {
            _mm_storeu_ps(out.as_mut_ptr(), x);
            total += out.iter().sum::<f32>();
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_clock_probe_counts_its_adds() {
        // the chain's result is the number of adds, whatever the timing
        assert_eq!(add_chain(10), 10 * CHAIN);
        let ghz = measured_clock_ghz(1).expect("a thread clock on Linux");
        assert!(ghz > 0.1 && ghz < 10.0, "{ghz}");
    }

    #[test]
    fn an_unavailable_kernel_has_no_peak() {
        for k in Kernel::ALL {
            assert_eq!(fma_peak_lane_ops(k, 1).is_some(), k.is_available() && cfg!(target_arch = "x86_64"), "{k:?}");
        }
    }
}
