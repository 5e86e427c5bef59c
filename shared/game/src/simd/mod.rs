//! Sixteen-lane SIMD vocabulary of the sampling kernel, with one implementation per
//! instruction set: [`scalar`] (plain arrays, any CPU), [`avx2`] (two 256-bit registers)
//! and [`avx512`] (one 512-bit register).
//!
//! Every implementation performs the same IEEE-754 operations lane by lane (add, sub,
//! mul, fused multiply-add, sqrt, compare, round-to-nearest-even, blend; every one
//! correctly rounded, no approximate reciprocal), so the kernel written once against
//! [`Lanes`] gives bit-identical results on every path. The fused multiply-add is one
//! rounding of a·b + c everywhere: `vfmadd` on the vector paths, [`f32::mul_add`] on the
//! scalar one.
//! The logical width is always [`LANES`], whatever the register width, so the order in
//! which samples are accumulated does not depend on the instruction set chosen at run
//! time either.

#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(target_arch = "x86_64")]
pub mod avx512;
pub mod counting;
pub mod math;
pub mod scalar;

/// Logical lanes of every kernel path: samples processed together.
pub const LANES: usize = 16;

/// The operations the kernel needs on [`LANES`] f32 / u32 lanes.
///
/// # Safety
/// Implementations for an instruction set may only be used after checking at run time
/// that the CPU supports it (see [`crate::kernel::Kernel::detect`]); the methods
/// themselves are safe to call in that case.
pub unsafe trait Lanes {
    /// f32 lanes.
    type F: Copy;
    /// u32 lanes (also read as i32 where stated).
    type I: Copy;
    /// A lane mask.
    type M: Copy;

    /// All lanes `x`.
    fn splat(x: f32) -> Self::F;
    /// Lanes from an array.
    fn load(x: &[f32; LANES]) -> Self::F;
    /// Lanes to an array.
    fn store(x: Self::F) -> [f32; LANES];
    /// a + b.
    fn add(a: Self::F, b: Self::F) -> Self::F;
    /// a − b.
    fn sub(a: Self::F, b: Self::F) -> Self::F;
    /// a · b.
    fn mul(a: Self::F, b: Self::F) -> Self::F;
    /// a · b + c with one rounding (fused multiply-add).
    fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    /// c − a · b with one rounding (fused negated multiply-add).
    fn fnma(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    /// √a (correctly rounded).
    fn sqrt(a: Self::F) -> Self::F;
    /// `if a > b { a } else { b }` per lane (the x86 `max` rule, also for NaN).
    fn max(a: Self::F, b: Self::F) -> Self::F;
    /// `if a < b { a } else { b }` per lane.
    fn min(a: Self::F, b: Self::F) -> Self::F;
    /// −a (sign bit flipped).
    fn neg(a: Self::F) -> Self::F;
    /// Round to the nearest integer, ties to even.
    fn round(a: Self::F) -> Self::F;
    /// a < b (false when either is NaN).
    fn lt(a: Self::F, b: Self::F) -> Self::M;
    /// a > b (false when either is NaN).
    fn gt(a: Self::F, b: Self::F) -> Self::M;
    /// `if m { a } else { b }` per lane.
    fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F;
    /// Mask conjunction.
    fn and(a: Self::M, b: Self::M) -> Self::M;
    /// Mask disjunction.
    fn or(a: Self::M, b: Self::M) -> Self::M;
    /// True when any lane of the mask is set.
    fn any(m: Self::M) -> bool;

    /// All lanes `x`.
    fn splat_u(x: u32) -> Self::I;
    /// 0, 1, …, 15.
    fn lane_index() -> Self::I;
    /// Lanes to an array.
    fn store_u(x: Self::I) -> [u32; LANES];
    /// Wrapping a + b.
    fn add_u(a: Self::I, b: Self::I) -> Self::I;
    /// Wrapping a · b (low 32 bits).
    fn mul_u(a: Self::I, b: Self::I) -> Self::I;
    /// a ^ b.
    fn xor_u(a: Self::I, b: Self::I) -> Self::I;
    /// a & b.
    fn and_u(a: Self::I, b: Self::I) -> Self::I;
    /// Logical shift right by `N`.
    fn shr_u<const N: u32>(a: Self::I) -> Self::I;
    /// Shift left by `N`.
    fn shl_u<const N: u32>(a: Self::I) -> Self::I;
    /// a < b read as signed i32.
    fn lt_i(a: Self::I, b: Self::I) -> Self::M;
    /// a ≠ 0.
    fn nonzero_u(a: Self::I) -> Self::M;
    /// `if m { a } else { b }` per lane.
    fn select_u(m: Self::M, a: Self::I, b: Self::I) -> Self::I;
    /// `a + 1` where `m`, else `a`.
    fn inc_u(a: Self::I, m: Self::M) -> Self::I;
    /// Signed i32 lanes to f32 (exact below 2^24).
    fn to_f(a: Self::I) -> Self::F;
    /// f32 lanes to i32, truncating (exact for integral values).
    fn to_i(a: Self::F) -> Self::I;
    /// Reinterprets u32 bits as f32.
    fn bits_f(a: Self::I) -> Self::F;
}
