//! The AVX2 path: [`super::LANES`] lanes as two 256-bit registers (two independent
//! dependency chains per operation, which also suits cores that split 256-bit
//! operations into two 128-bit halves).

use std::arch::x86_64::*;

use super::{LANES, Lanes};

/// AVX2 lanes. Only use after `is_x86_feature_detected!("avx2")`.
#[derive(Debug, Clone, Copy)]
pub struct Avx2;

macro_rules! both {
    ($f:ident, $a:expr) => {
        // SAFETY: the caller checked AVX2 at run time (trait contract).
        unsafe { [$f($a[0]), $f($a[1])] }
    };
    ($f:ident, $a:expr, $b:expr) => {
        // SAFETY: the caller checked AVX2 at run time (trait contract).
        unsafe { [$f($a[0], $b[0]), $f($a[1], $b[1])] }
    };
}

// SAFETY: every method uses AVX/AVX2 instructions only; the kernel dispatch selects
// this type only when the CPU reports AVX2.
unsafe impl Lanes for Avx2 {
    type F = [__m256; 2];
    type I = [__m256i; 2];
    type M = [__m256; 2];

    #[inline(always)]
    fn splat(x: f32) -> Self::F {
        // SAFETY: AVX checked at run time.
        unsafe { [_mm256_set1_ps(x); 2] }
    }
    #[inline(always)]
    fn load(x: &[f32; LANES]) -> Self::F {
        // SAFETY: AVX checked; the array holds 16 f32, two unaligned loads of 8.
        unsafe { [_mm256_loadu_ps(x.as_ptr()), _mm256_loadu_ps(x.as_ptr().add(8))] }
    }
    #[inline(always)]
    fn store(x: Self::F) -> [f32; LANES] {
        let mut r = [0.0f32; LANES];
        // SAFETY: AVX checked; r holds 16 f32.
        unsafe {
            _mm256_storeu_ps(r.as_mut_ptr(), x[0]);
            _mm256_storeu_ps(r.as_mut_ptr().add(8), x[1]);
        }
        r
    }
    #[inline(always)]
    fn add(a: Self::F, b: Self::F) -> Self::F {
        both!(_mm256_add_ps, a, b)
    }
    #[inline(always)]
    fn sub(a: Self::F, b: Self::F) -> Self::F {
        both!(_mm256_sub_ps, a, b)
    }
    #[inline(always)]
    fn mul(a: Self::F, b: Self::F) -> Self::F {
        both!(_mm256_mul_ps, a, b)
    }
    #[inline(always)]
    fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // SAFETY: the caller checked AVX2 and FMA at run time (trait contract).
        unsafe { [_mm256_fmadd_ps(a[0], b[0], c[0]), _mm256_fmadd_ps(a[1], b[1], c[1])] }
    }
    #[inline(always)]
    fn fnma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // SAFETY: as `fma`.
        unsafe { [_mm256_fnmadd_ps(a[0], b[0], c[0]), _mm256_fnmadd_ps(a[1], b[1], c[1])] }
    }
    #[inline(always)]
    fn sqrt(a: Self::F) -> Self::F {
        both!(_mm256_sqrt_ps, a)
    }
    #[inline(always)]
    fn max(a: Self::F, b: Self::F) -> Self::F {
        both!(_mm256_max_ps, a, b)
    }
    #[inline(always)]
    fn min(a: Self::F, b: Self::F) -> Self::F {
        both!(_mm256_min_ps, a, b)
    }
    #[inline(always)]
    fn neg(a: Self::F) -> Self::F {
        // SAFETY: AVX checked.
        unsafe {
            let s = _mm256_set1_ps(-0.0);
            [_mm256_xor_ps(a[0], s), _mm256_xor_ps(a[1], s)]
        }
    }
    #[inline(always)]
    fn round(a: Self::F) -> Self::F {
        // SAFETY: AVX checked.
        unsafe {
            [
                _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(a[0]),
                _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(a[1]),
            ]
        }
    }
    #[inline(always)]
    fn lt(a: Self::F, b: Self::F) -> Self::M {
        // SAFETY: AVX checked.
        unsafe { [_mm256_cmp_ps::<_CMP_LT_OQ>(a[0], b[0]), _mm256_cmp_ps::<_CMP_LT_OQ>(a[1], b[1])] }
    }
    #[inline(always)]
    fn gt(a: Self::F, b: Self::F) -> Self::M {
        // SAFETY: AVX checked.
        unsafe { [_mm256_cmp_ps::<_CMP_GT_OQ>(a[0], b[0]), _mm256_cmp_ps::<_CMP_GT_OQ>(a[1], b[1])] }
    }
    #[inline(always)]
    fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: AVX checked.
        unsafe { [_mm256_blendv_ps(b[0], a[0], m[0]), _mm256_blendv_ps(b[1], a[1], m[1])] }
    }
    #[inline(always)]
    fn and(a: Self::M, b: Self::M) -> Self::M {
        both!(_mm256_and_ps, a, b)
    }
    #[inline(always)]
    fn or(a: Self::M, b: Self::M) -> Self::M {
        both!(_mm256_or_ps, a, b)
    }

    #[inline(always)]
    fn any(m: Self::M) -> bool {
        // SAFETY: AVX checked.
        unsafe { _mm256_movemask_ps(_mm256_or_ps(m[0], m[1])) != 0 }
    }

    #[inline(always)]
    fn splat_u(x: u32) -> Self::I {
        // SAFETY: AVX checked.
        unsafe { [_mm256_set1_epi32(x as i32); 2] }
    }
    #[inline(always)]
    fn lane_index() -> Self::I {
        // SAFETY: AVX checked.
        unsafe { [_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15)] }
    }
    #[inline(always)]
    fn store_u(x: Self::I) -> [u32; LANES] {
        let mut r = [0u32; LANES];
        // SAFETY: AVX checked; r holds 16 u32.
        unsafe {
            _mm256_storeu_si256(r.as_mut_ptr().cast(), x[0]);
            _mm256_storeu_si256(r.as_mut_ptr().add(8).cast(), x[1]);
        }
        r
    }
    #[inline(always)]
    fn add_u(a: Self::I, b: Self::I) -> Self::I {
        both!(_mm256_add_epi32, a, b)
    }
    #[inline(always)]
    fn mul_u(a: Self::I, b: Self::I) -> Self::I {
        both!(_mm256_mullo_epi32, a, b)
    }
    #[inline(always)]
    fn xor_u(a: Self::I, b: Self::I) -> Self::I {
        both!(_mm256_xor_si256, a, b)
    }
    #[inline(always)]
    fn and_u(a: Self::I, b: Self::I) -> Self::I {
        both!(_mm256_and_si256, a, b)
    }
    #[inline(always)]
    fn shr_u<const N: u32>(a: Self::I) -> Self::I {
        // SAFETY: AVX2 checked.
        unsafe {
            let n = _mm_cvtsi32_si128(N as i32);
            [_mm256_srl_epi32(a[0], n), _mm256_srl_epi32(a[1], n)]
        }
    }
    #[inline(always)]
    fn shl_u<const N: u32>(a: Self::I) -> Self::I {
        // SAFETY: AVX2 checked.
        unsafe {
            let n = _mm_cvtsi32_si128(N as i32);
            [_mm256_sll_epi32(a[0], n), _mm256_sll_epi32(a[1], n)]
        }
    }
    #[inline(always)]
    fn lt_i(a: Self::I, b: Self::I) -> Self::M {
        // SAFETY: AVX2 checked.
        unsafe {
            [_mm256_castsi256_ps(_mm256_cmpgt_epi32(b[0], a[0])), _mm256_castsi256_ps(_mm256_cmpgt_epi32(b[1], a[1]))]
        }
    }
    #[inline(always)]
    fn nonzero_u(a: Self::I) -> Self::M {
        // SAFETY: AVX2 checked.
        unsafe {
            let z = _mm256_setzero_si256();
            let ones = _mm256_set1_epi32(-1);
            [
                _mm256_castsi256_ps(_mm256_xor_si256(_mm256_cmpeq_epi32(a[0], z), ones)),
                _mm256_castsi256_ps(_mm256_xor_si256(_mm256_cmpeq_epi32(a[1], z), ones)),
            ]
        }
    }
    #[inline(always)]
    fn select_u(m: Self::M, a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: AVX checked.
        unsafe {
            [
                _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(b[0]), _mm256_castsi256_ps(a[0]), m[0])),
                _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(b[1]), _mm256_castsi256_ps(a[1]), m[1])),
            ]
        }
    }
    #[inline(always)]
    fn inc_u(a: Self::I, m: Self::M) -> Self::I {
        // SAFETY: AVX2 checked. A true mask lane is −1: subtracting it adds one.
        unsafe {
            [_mm256_sub_epi32(a[0], _mm256_castps_si256(m[0])), _mm256_sub_epi32(a[1], _mm256_castps_si256(m[1]))]
        }
    }
    #[inline(always)]
    fn to_f(a: Self::I) -> Self::F {
        both!(_mm256_cvtepi32_ps, a)
    }
    #[inline(always)]
    fn to_i(a: Self::F) -> Self::I {
        both!(_mm256_cvttps_epi32, a)
    }
    #[inline(always)]
    fn bits_f(a: Self::I) -> Self::F {
        both!(_mm256_castsi256_ps, a)
    }
}
