//! An instrumented path: the scalar lanes, counting every lane operation the kernel
//! performs, so the kernel's operation counts come from the code itself
//! ([`crate::kernel::lane_ops`]) rather than from a hand count.
//!
//! Counted: every arithmetic, compare, blend, mask and integer operation and every
//! conversion, once per 16-lane call (one instruction per register on the vector paths).
//! Not counted: broadcasts of constants ([`Lanes::splat`], [`Lanes::splat_u`],
//! [`Lanes::lane_index`]), loads and stores, which the compiler hoists out of the loops
//! or folds into memory operands.

use std::cell::Cell;

use super::scalar::Scalar;
use super::{LANES, Lanes};

thread_local! {
    static OPS: Cell<OpTally> = const { Cell::new(OpTally { fp: 0, fma: 0, sqrt: 0, int: 0, mask: 0 }) };
}

/// Lane operations counted on this thread, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpTally {
    /// f32 add, sub, mul, max, min, neg, round, compares and blends.
    pub fp: u64,
    /// Fused multiply-adds (also counted in none of the others).
    pub fma: u64,
    /// Square roots.
    pub sqrt: u64,
    /// u32/i32 operations and conversions.
    pub int: u64,
    /// Mask conjunctions, disjunctions and tests.
    pub mask: u64,
}

impl OpTally {
    /// All counted operations.
    pub fn total(&self) -> u64 {
        self.fp + self.fma + self.sqrt + self.int + self.mask
    }
}

/// The tally so far on this thread.
pub fn tally() -> OpTally {
    OPS.with(Cell::get)
}

/// Resets this thread's tally to zero.
pub fn reset() {
    OPS.with(|c| c.set(OpTally::default()));
}

fn bump(f: impl FnOnce(&mut OpTally)) {
    OPS.with(|c| {
        let mut t = c.get();
        f(&mut t);
        c.set(t);
    });
}

/// Scalar lanes that count what they do.
#[derive(Debug, Clone, Copy)]
pub struct Counting;

macro_rules! counted {
    ($kind:ident: $($name:ident($($a:ident: $t:ty),*) -> $r:ty;)*) => {
        $(
            #[inline(always)]
            fn $name($($a: $t),*) -> $r {
                bump(|t| t.$kind += 1);
                Scalar::$name($($a),*)
            }
        )*
    };
}

// SAFETY: delegates to the scalar path, valid on every CPU.
unsafe impl Lanes for Counting {
    type F = [f32; LANES];
    type I = [u32; LANES];
    type M = [bool; LANES];

    fn splat(x: f32) -> Self::F {
        Scalar::splat(x)
    }
    fn load(x: &[f32; LANES]) -> Self::F {
        Scalar::load(x)
    }
    fn store(x: Self::F) -> [f32; LANES] {
        Scalar::store(x)
    }
    fn splat_u(x: u32) -> Self::I {
        Scalar::splat_u(x)
    }
    fn lane_index() -> Self::I {
        Scalar::lane_index()
    }
    fn store_u(x: Self::I) -> [u32; LANES] {
        Scalar::store_u(x)
    }
    fn shr_u<const N: u32>(a: Self::I) -> Self::I {
        bump(|t| t.int += 1);
        Scalar::shr_u::<N>(a)
    }
    fn shl_u<const N: u32>(a: Self::I) -> Self::I {
        bump(|t| t.int += 1);
        Scalar::shl_u::<N>(a)
    }
    counted! { fp:
        add(a: Self::F, b: Self::F) -> Self::F;
        sub(a: Self::F, b: Self::F) -> Self::F;
        mul(a: Self::F, b: Self::F) -> Self::F;
        max(a: Self::F, b: Self::F) -> Self::F;
        min(a: Self::F, b: Self::F) -> Self::F;
        neg(a: Self::F) -> Self::F;
        round(a: Self::F) -> Self::F;
        lt(a: Self::F, b: Self::F) -> Self::M;
        gt(a: Self::F, b: Self::F) -> Self::M;
        select(m: Self::M, a: Self::F, b: Self::F) -> Self::F;
    }
    counted! { fma:
        fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
        fnma(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    }
    counted! { sqrt:
        sqrt(a: Self::F) -> Self::F;
    }
    counted! { mask:
        and(a: Self::M, b: Self::M) -> Self::M;
        or(a: Self::M, b: Self::M) -> Self::M;
        any(m: Self::M) -> bool;
    }
    counted! { int:
        add_u(a: Self::I, b: Self::I) -> Self::I;
        mul_u(a: Self::I, b: Self::I) -> Self::I;
        xor_u(a: Self::I, b: Self::I) -> Self::I;
        and_u(a: Self::I, b: Self::I) -> Self::I;
        lt_i(a: Self::I, b: Self::I) -> Self::M;
        nonzero_u(a: Self::I) -> Self::M;
        select_u(m: Self::M, a: Self::I, b: Self::I) -> Self::I;
        inc_u(a: Self::I, m: Self::M) -> Self::I;
        to_f(a: Self::I) -> Self::F;
        to_i(a: Self::F) -> Self::I;
        bits_f(a: Self::I) -> Self::F;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_what_it_computes() {
        reset();
        let a = Counting::splat(2.0);
        let b = Counting::fma(a, a, a);
        let c = Counting::sqrt(Counting::add(b, a));
        assert_eq!(c, Scalar::sqrt(Scalar::add(Scalar::fma(a, a, a), a)));
        assert_eq!(tally(), OpTally { fp: 1, fma: 1, sqrt: 1, int: 0, mask: 0 });
        assert_eq!(tally().total(), 3);
    }
}
