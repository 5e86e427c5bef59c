//! exp and sin/cos over [`Lanes`], written once for every path (so every path rounds
//! the same way): Cephes-style range reduction and polynomials (Moshier 1989) in fused
//! multiply-adds (Horner steps and the two-part reduction are one rounding each),
//! accurate to a few f32 ulps on the ranges the kernel uses.

use super::Lanes;

/// e^x per lane for x ≤ 88; lanes below −88 give 0 (also −∞), NaN gives 0.
#[inline(always)]
pub fn exp<S: Lanes>(x: S::F) -> S::F {
    let x = S::min(S::max(x, S::splat(-88.0)), S::splat(88.0));
    let fx = S::round(S::mul(x, S::splat(std::f32::consts::LOG2_E)));
    // x − fx·ln2 in two parts (0.693359375 is exact in 9 bits), each one fused rounding.
    let r = S::fnma(fx, S::splat(-2.121_944_4e-4), S::fnma(fx, S::splat(0.693_359_4), x));
    let mut p = S::splat(1.987_569_1e-4);
    for c in [1.398_199_9e-3, 8.333_452e-3, 4.166_579_6e-2, 0.166_666_65, 0.5] {
        p = S::fma(p, r, S::splat(c));
    }
    let y = S::add(S::fma(p, S::mul(r, r), r), S::splat(1.0));
    // 2^fx from the exponent bits; fx = −127 (x ≤ −88) gives the bits of +0.
    let e = S::shl_u::<23>(S::add_u(S::to_i(fx), S::splat_u(127)));
    S::mul(y, S::bits_f(e))
}

/// (sin 2πt, cos 2πt) per lane for t ∈ [0, 1).
#[inline(always)]
pub fn sincos_turns<S: Lanes>(t: S::F) -> (S::F, S::F) {
    // Quadrant q = round(4t) ∈ 0..=4 and the remainder r ∈ [−π/4, π/4] (4t − q is exact).
    let t4 = S::mul(t, S::splat(4.0));
    let q = S::round(t4);
    let r = S::mul(S::sub(t4, q), S::splat(std::f32::consts::FRAC_PI_2));
    let z = S::mul(r, r);
    let mut ps = S::splat(-1.951_529_6e-4);
    for c in [8.332_161e-3, -0.166_666_55] {
        ps = S::fma(ps, z, S::splat(c));
    }
    let sin_r = S::fma(S::mul(ps, z), r, r);
    let mut pc = S::splat(2.443_315_7e-5);
    for c in [-1.388_731_6e-3, 4.166_664_6e-2] {
        pc = S::fma(pc, z, S::splat(c));
    }
    let cos_r = S::add(S::fnma(S::splat(0.5), z, S::mul(S::mul(pc, z), z)), S::splat(1.0));
    let qi = S::to_i(q);
    let odd = S::nonzero_u(S::and_u(qi, S::splat_u(1)));
    let sin_neg = S::nonzero_u(S::and_u(qi, S::splat_u(2)));
    let cos_neg = S::nonzero_u(S::and_u(S::add_u(qi, S::splat_u(1)), S::splat_u(2)));
    let s = S::select(odd, cos_r, sin_r);
    let c = S::select(odd, sin_r, cos_r);
    (S::select(sin_neg, S::neg(s), s), S::select(cos_neg, S::neg(c), c))
}

#[cfg(test)]
mod tests {
    use super::super::LANES;
    use super::super::scalar::Scalar;
    use super::*;
    use proptest::prelude::*;

    fn one(x: f32) -> [f32; LANES] {
        [x; LANES]
    }

    proptest! {
        #[test]
        fn exp_matches_std(x in -87.0..10.0f32) {
            let got = exp::<Scalar>(one(x))[0];
            let want = x.exp();
            prop_assert!((got - want).abs() <= 4.0 * f32::EPSILON * want, "{x}: {got} vs {want}");
        }

        #[test]
        fn sincos_matches_std(k in 0u32..(1 << 24)) {
            let t = k as f32 / (1u32 << 24) as f32;
            let (s, c) = sincos_turns::<Scalar>(one(t));
            let (ws, wc) = (std::f64::consts::TAU * f64::from(t)).sin_cos();
            prop_assert!((f64::from(s[0]) - ws).abs() < 3e-7, "sin at {t}: {} vs {ws}", s[0]);
            prop_assert!((f64::from(c[0]) - wc).abs() < 3e-7, "cos at {t}: {} vs {wc}", c[0]);
        }
    }

    #[test]
    fn exp_limits() {
        assert_eq!(exp::<Scalar>(one(0.0))[0], 1.0);
        assert_eq!(exp::<Scalar>(one(-200.0))[0], 0.0);
        assert_eq!(exp::<Scalar>(one(f32::NEG_INFINITY))[0], 0.0);
    }
}
