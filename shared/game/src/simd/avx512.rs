//! The AVX-512 path: [`super::LANES`] lanes in one 512-bit register, masks in a
//! 16-bit mask register. Selected only when the CPU reports AVX-512F; the lab PC and
//! CI (AMD EPYC, AVX2) never run it, the AVX2 path's tests pin the shared kernel.

use std::arch::x86_64::*;

use super::{LANES, Lanes};

/// AVX-512F lanes. Only use after `is_x86_feature_detected!("avx512f")`.
#[derive(Debug, Clone, Copy)]
pub struct Avx512;

// SAFETY: every method uses AVX-512F instructions only; the kernel dispatch selects
// this type only when the CPU reports AVX-512F.
unsafe impl Lanes for Avx512 {
    type F = __m512;
    type I = __m512i;
    type M = __mmask16;

    #[inline(always)]
    fn splat(x: f32) -> Self::F {
        // SAFETY: AVX-512F checked at run time (trait contract); same for every method below.
        unsafe { _mm512_set1_ps(x) }
    }
    #[inline(always)]
    fn load(x: &[f32; LANES]) -> Self::F {
        // SAFETY: the array holds 16 f32.
        unsafe { _mm512_loadu_ps(x.as_ptr()) }
    }
    #[inline(always)]
    fn store(x: Self::F) -> [f32; LANES] {
        let mut r = [0.0f32; LANES];
        // SAFETY: r holds 16 f32.
        unsafe { _mm512_storeu_ps(r.as_mut_ptr(), x) };
        r
    }
    #[inline(always)]
    fn add(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_add_ps(a, b) }
    }
    #[inline(always)]
    fn sub(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_sub_ps(a, b) }
    }
    #[inline(always)]
    fn mul(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_mul_ps(a, b) }
    }
    #[inline(always)]
    fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // SAFETY: see `splat` (AVX-512F includes the 512-bit FMA).
        unsafe { _mm512_fmadd_ps(a, b, c) }
    }
    #[inline(always)]
    fn fnma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_fnmadd_ps(a, b, c) }
    }
    #[inline(always)]
    fn sqrt(a: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_sqrt_ps(a) }
    }
    #[inline(always)]
    fn max(a: Self::F, b: Self::F) -> Self::F {
        // `_mm512_max_ps` follows the same rule (second operand on NaN) but spell it out.
        Self::select(Self::gt(a, b), a, b)
    }
    #[inline(always)]
    fn min(a: Self::F, b: Self::F) -> Self::F {
        Self::select(Self::lt(a, b), a, b)
    }
    #[inline(always)]
    fn neg(a: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(a), _mm512_set1_epi32(i32::MIN))) }
    }
    #[inline(always)]
    fn round(a: Self::F) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(a) }
    }
    #[inline(always)]
    fn lt(a: Self::F, b: Self::F) -> Self::M {
        // SAFETY: see `splat`.
        unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, b) }
    }
    #[inline(always)]
    fn gt(a: Self::F, b: Self::F) -> Self::M {
        // SAFETY: see `splat`.
        unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(a, b) }
    }
    #[inline(always)]
    fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: see `splat`. `mask_blend` takes the second operand where the mask is set.
        unsafe { _mm512_mask_blend_ps(m, b, a) }
    }
    #[inline(always)]
    fn and(a: Self::M, b: Self::M) -> Self::M {
        a & b
    }
    #[inline(always)]
    fn or(a: Self::M, b: Self::M) -> Self::M {
        a | b
    }

    #[inline(always)]
    fn any(m: Self::M) -> bool {
        m != 0
    }

    #[inline(always)]
    fn splat_u(x: u32) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_set1_epi32(x as i32) }
    }
    #[inline(always)]
    fn lane_index() -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15) }
    }
    #[inline(always)]
    fn store_u(x: Self::I) -> [u32; LANES] {
        let mut r = [0u32; LANES];
        // SAFETY: r holds 16 u32.
        unsafe { _mm512_storeu_si512(r.as_mut_ptr().cast(), x) };
        r
    }
    #[inline(always)]
    fn add_u(a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_add_epi32(a, b) }
    }
    #[inline(always)]
    fn mul_u(a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_mullo_epi32(a, b) }
    }
    #[inline(always)]
    fn xor_u(a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_xor_si512(a, b) }
    }
    #[inline(always)]
    fn and_u(a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_and_si512(a, b) }
    }
    #[inline(always)]
    fn shr_u<const N: u32>(a: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_srl_epi32(a, _mm_cvtsi32_si128(N as i32)) }
    }
    #[inline(always)]
    fn shl_u<const N: u32>(a: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_sll_epi32(a, _mm_cvtsi32_si128(N as i32)) }
    }
    #[inline(always)]
    fn lt_i(a: Self::I, b: Self::I) -> Self::M {
        // SAFETY: see `splat`.
        unsafe { _mm512_cmplt_epi32_mask(a, b) }
    }
    #[inline(always)]
    fn nonzero_u(a: Self::I) -> Self::M {
        // SAFETY: see `splat`.
        unsafe { _mm512_test_epi32_mask(a, a) }
    }
    #[inline(always)]
    fn select_u(m: Self::M, a: Self::I, b: Self::I) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_mask_blend_epi32(m, b, a) }
    }
    #[inline(always)]
    fn inc_u(a: Self::I, m: Self::M) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_mask_add_epi32(a, m, a, _mm512_set1_epi32(1)) }
    }
    #[inline(always)]
    fn to_f(a: Self::I) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_cvtepi32_ps(a) }
    }
    #[inline(always)]
    fn to_i(a: Self::F) -> Self::I {
        // SAFETY: see `splat`.
        unsafe { _mm512_cvttps_epi32(a) }
    }
    #[inline(always)]
    fn bits_f(a: Self::I) -> Self::F {
        // SAFETY: see `splat`.
        unsafe { _mm512_castsi512_ps(a) }
    }
}
