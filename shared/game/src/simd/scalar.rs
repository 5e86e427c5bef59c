//! The portable path: [`super::LANES`] lanes as plain arrays, for any CPU and as the
//! reference the vectorised paths are tested against.

use super::{LANES, Lanes};

/// Plain-array lanes (no instruction-set requirement).
#[derive(Debug, Clone, Copy)]
pub struct Scalar;

#[inline(always)]
fn map<T: Copy, U: Copy + Default>(a: [T; LANES], f: impl Fn(T) -> U) -> [U; LANES] {
    let mut r = [U::default(); LANES];
    for (r, a) in r.iter_mut().zip(a) {
        *r = f(a);
    }
    r
}

#[inline(always)]
fn zip<T: Copy, U: Copy + Default>(a: [T; LANES], b: [T; LANES], f: impl Fn(T, T) -> U) -> [U; LANES] {
    let mut r = [U::default(); LANES];
    for ((r, a), b) in r.iter_mut().zip(a).zip(b) {
        *r = f(a, b);
    }
    r
}

// SAFETY: plain Rust, valid on every CPU.
unsafe impl Lanes for Scalar {
    type F = [f32; LANES];
    type I = [u32; LANES];
    type M = [bool; LANES];

    #[inline(always)]
    fn splat(x: f32) -> Self::F {
        [x; LANES]
    }
    #[inline(always)]
    fn load(x: &[f32; LANES]) -> Self::F {
        *x
    }
    #[inline(always)]
    fn store(x: Self::F) -> [f32; LANES] {
        x
    }
    #[inline(always)]
    fn add(a: Self::F, b: Self::F) -> Self::F {
        zip(a, b, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(a: Self::F, b: Self::F) -> Self::F {
        zip(a, b, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(a: Self::F, b: Self::F) -> Self::F {
        zip(a, b, |a, b| a * b)
    }
    #[inline(always)]
    fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        let mut r = c;
        for ((r, a), b) in r.iter_mut().zip(a).zip(b) {
            *r = a.mul_add(b, *r);
        }
        r
    }
    #[inline(always)]
    fn fnma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        let mut r = c;
        for ((r, a), b) in r.iter_mut().zip(a).zip(b) {
            *r = (-a).mul_add(b, *r);
        }
        r
    }
    #[inline(always)]
    fn sqrt(a: Self::F) -> Self::F {
        map(a, f32::sqrt)
    }
    #[inline(always)]
    fn max(a: Self::F, b: Self::F) -> Self::F {
        zip(a, b, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn min(a: Self::F, b: Self::F) -> Self::F {
        zip(a, b, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn neg(a: Self::F) -> Self::F {
        map(a, |a| -a)
    }
    #[inline(always)]
    fn round(a: Self::F) -> Self::F {
        map(a, f32::round_ties_even)
    }
    #[inline(always)]
    fn lt(a: Self::F, b: Self::F) -> Self::M {
        zip(a, b, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(a: Self::F, b: Self::F) -> Self::M {
        zip(a, b, |a, b| a > b)
    }
    #[inline(always)]
    fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        let mut r = b;
        for ((r, m), a) in r.iter_mut().zip(m).zip(a) {
            if m {
                *r = a;
            }
        }
        r
    }
    #[inline(always)]
    fn and(a: Self::M, b: Self::M) -> Self::M {
        zip(a, b, |a, b| a & b)
    }
    #[inline(always)]
    fn or(a: Self::M, b: Self::M) -> Self::M {
        zip(a, b, |a, b| a | b)
    }

    #[inline(always)]
    fn any(m: Self::M) -> bool {
        m.iter().any(|&m| m)
    }

    #[inline(always)]
    fn splat_u(x: u32) -> Self::I {
        [x; LANES]
    }
    #[inline(always)]
    fn lane_index() -> Self::I {
        std::array::from_fn(|l| l as u32)
    }
    #[inline(always)]
    fn store_u(x: Self::I) -> [u32; LANES] {
        x
    }
    #[inline(always)]
    fn add_u(a: Self::I, b: Self::I) -> Self::I {
        zip(a, b, u32::wrapping_add)
    }
    #[inline(always)]
    fn mul_u(a: Self::I, b: Self::I) -> Self::I {
        zip(a, b, u32::wrapping_mul)
    }
    #[inline(always)]
    fn xor_u(a: Self::I, b: Self::I) -> Self::I {
        zip(a, b, |a, b| a ^ b)
    }
    #[inline(always)]
    fn and_u(a: Self::I, b: Self::I) -> Self::I {
        zip(a, b, |a, b| a & b)
    }
    #[inline(always)]
    fn shr_u<const N: u32>(a: Self::I) -> Self::I {
        map(a, |a| a >> N)
    }
    #[inline(always)]
    fn shl_u<const N: u32>(a: Self::I) -> Self::I {
        map(a, |a| a << N)
    }
    #[inline(always)]
    fn lt_i(a: Self::I, b: Self::I) -> Self::M {
        zip(a, b, |a, b| (a as i32) < (b as i32))
    }
    #[inline(always)]
    fn nonzero_u(a: Self::I) -> Self::M {
        map(a, |a| a != 0)
    }
    #[inline(always)]
    fn select_u(m: Self::M, a: Self::I, b: Self::I) -> Self::I {
        let mut r = b;
        for ((r, m), a) in r.iter_mut().zip(m).zip(a) {
            if m {
                *r = a;
            }
        }
        r
    }
    #[inline(always)]
    fn inc_u(a: Self::I, m: Self::M) -> Self::I {
        let mut r = a;
        for (r, m) in r.iter_mut().zip(m) {
            *r = r.wrapping_add(u32::from(m));
        }
        r
    }
    #[inline(always)]
    fn to_f(a: Self::I) -> Self::F {
        map(a, |a| a as i32 as f32)
    }
    #[inline(always)]
    fn to_i(a: Self::F) -> Self::I {
        map(a, |a| a as i32 as u32)
    }
    #[inline(always)]
    fn bits_f(a: Self::I) -> Self::F {
        map(a, f32::from_bits)
    }
}
