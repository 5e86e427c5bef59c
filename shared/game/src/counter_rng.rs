//! The counter-based random numbers of the sampling kernel.
//!
//! Uniform number `d` of sample `i` of a best response is a keyed hash of `i`:
//! `mix(i, k0[d], k1[d])`, two rounds of a 32-bit xorshift-multiply permutation with the
//! per-draw key words injected before each round (the rounds are the best two- and
//! three-operation 32-bit finalisers of Wellons' hash-prospector search, "lowbias32").
//! The draw keys come from SplitMix64 over (seed, agent, cycle, iteration, draw), so
//! a number depends only on those and the sample index: not on chunking, threads or
//! the SIMD width, and it is computed the same way (u32 add/xor/shift/multiply) in
//! every lane of every kernel path. For a fixed draw the map `i ↦ mix(i)` is a
//! bijection of u32, so no two samples of a best response repeat a number.

use crate::StreamKey;
use crate::simd::Lanes;

/// The per-draw keys of one best response.
///
/// # Example
/// ```
/// use brswarm_game::{CounterRng, StreamKey};
/// let key = StreamKey { seed: 7, agent: 2, cycle: 3, iteration: 1 };
/// let rng = CounterRng::new(&key, 3);
/// assert_eq!(rng.bits(0, 5), CounterRng::new(&key, 3).bits(0, 5)); // a pure function
/// assert_ne!(rng.bits(0, 5), rng.bits(1, 5)); // another draw
/// assert_ne!(rng.bits(0, 5), rng.bits(0, 6)); // another sample
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CounterRng {
    keys: Vec<[u32; 2]>,
}

impl CounterRng {
    /// The keys of `draws` uniforms per sample for the best response `key`.
    pub fn new(key: &StreamKey, draws: usize) -> Self {
        let mut h = splitmix64(key.seed ^ 0x6272_7377_6172_6d00); // "brswarm\0"
        h = splitmix64(h ^ (u64::from(key.agent) << 32 | u64::from(key.iteration)));
        h = splitmix64(h ^ key.cycle);
        let keys = (0..draws as u64)
            .map(|d| {
                let k = splitmix64(h ^ d.wrapping_mul(0xD1B5_4A32_D192_ED03));
                [k as u32, (k >> 32) as u32]
            })
            .collect();
        Self { keys }
    }

    /// Draws per sample.
    pub fn draws(&self) -> usize {
        self.keys.len()
    }

    /// The 32 random bits of draw `draw` of sample `sample`.
    #[inline]
    pub fn bits(&self, draw: usize, sample: u32) -> u32 {
        let [k0, k1] = self.keys[draw];
        mix(sample, k0, k1)
    }

    /// The keys of draw `draw`.
    #[inline(always)]
    pub(crate) fn key(&self, draw: usize) -> [u32; 2] {
        self.keys[draw]
    }
}

/// The keyed permutation of one u32 (scalar form of [`mix_lanes`]).
#[inline(always)]
pub fn mix(x: u32, k0: u32, k1: u32) -> u32 {
    let mut x = x ^ k0;
    x ^= x >> 16;
    x = x.wrapping_mul(0x21F0_AAAD);
    x ^= x >> 15;
    x = x.wrapping_mul(0xD35A_2D97);
    x ^= x >> 15;
    x ^= k1;
    x ^= x >> 16;
    x = x.wrapping_mul(0x7FEB_352D);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846C_A68B);
    x ^ (x >> 16)
}

/// [`mix`] in every lane.
#[inline(always)]
pub(crate) fn mix_lanes<S: Lanes>(x: S::I, k0: u32, k1: u32) -> S::I {
    let mut x = S::xor_u(x, S::splat_u(k0));
    x = S::xor_u(x, S::shr_u::<16>(x));
    x = S::mul_u(x, S::splat_u(0x21F0_AAAD));
    x = S::xor_u(x, S::shr_u::<15>(x));
    x = S::mul_u(x, S::splat_u(0xD35A_2D97));
    x = S::xor_u(x, S::shr_u::<15>(x));
    x = S::xor_u(x, S::splat_u(k1));
    x = S::xor_u(x, S::shr_u::<16>(x));
    x = S::mul_u(x, S::splat_u(0x7FEB_352D));
    x = S::xor_u(x, S::shr_u::<15>(x));
    x = S::mul_u(x, S::splat_u(0x846C_A68B));
    S::xor_u(x, S::shr_u::<16>(x))
}

/// A uniform f32 in [0, 1) from the top 24 bits (exact, platform independent).
#[inline(always)]
pub(crate) fn unit_lanes<S: Lanes>(x: S::I) -> S::F {
    S::mul(S::to_f(S::shr_u::<8>(x)), S::splat(1.0 / 16_777_216.0))
}

/// SplitMix64 step (Steele, Lea, Flood 2014).
pub(crate) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::LANES;
    use crate::simd::scalar::Scalar;
    use crate::stream::unit_f32;

    fn key() -> StreamKey {
        StreamKey { seed: 3, agent: 1, cycle: 9, iteration: 2 }
    }

    #[test]
    fn lanes_and_scalar_agree() {
        let rng = CounterRng::new(&key(), 4);
        let idx: [u32; LANES] = std::array::from_fn(|l| 1000 + l as u32);
        for d in 0..4 {
            let [k0, k1] = rng.key(d);
            let lanes = mix_lanes::<Scalar>(idx, k0, k1);
            for l in 0..LANES {
                assert_eq!(lanes[l], rng.bits(d, idx[l]));
            }
        }
    }

    #[test]
    fn uniforms_are_uniform_and_uncorrelated() {
        // 2^20 samples, 3 draws: 64-bin χ² per draw, and the correlation of draws
        // 0/1, 1/2 and of consecutive samples (each ~ N(0, 1/n) when independent).
        let rng = CounterRng::new(&key(), 3);
        let n = 1u32 << 20;
        let u = |d: usize, i: u32| f64::from(unit_f32(rng.bits(d, i)));
        for d in 0..3 {
            let mut bins = [0u32; 64];
            for i in 0..n {
                bins[(u(d, i) * 64.0) as usize] += 1;
            }
            let e = f64::from(n) / 64.0;
            let chi2: f64 = bins.iter().map(|&b| (f64::from(b) - e).powi(2) / e).sum();
            // 63 degrees of freedom: mean 63, sd 11.2; 120 is ≈ 5 sd.
            assert!(chi2 < 120.0, "draw {d}: χ² = {chi2}");
        }
        let corr = |f: &dyn Fn(u32) -> (f64, f64)| {
            let (mut sxy, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..n - 1 {
                let (x, y) = f(i);
                sxy += x * y;
                sx += x;
                sy += y;
                sxx += x * x;
                syy += y * y;
            }
            let m = f64::from(n - 1);
            (sxy / m - sx / m * sy / m) / ((sxx / m - (sx / m).powi(2)) * (syy / m - (sy / m).powi(2))).sqrt()
        };
        let bound = 5.0 / f64::from(n).sqrt();
        for (name, c) in [
            ("draw 0 vs 1", corr(&|i| (u(0, i), u(1, i)))),
            ("draw 1 vs 2", corr(&|i| (u(1, i), u(2, i)))),
            ("sample i vs i+1", corr(&|i| (u(0, i), u(0, i + 1)))),
        ] {
            assert!(c.abs() < bound, "{name}: correlation {c}");
        }
    }

    #[test]
    fn every_key_field_changes_the_numbers() {
        let base = CounterRng::new(&key(), 1).bits(0, 0);
        let k = key();
        for other in [
            StreamKey { seed: 4, ..k },
            StreamKey { agent: 2, ..k },
            StreamKey { cycle: 10, ..k },
            StreamKey { cycle: 9 + (1 << 40), ..k },
            StreamKey { iteration: 3, ..k },
        ] {
            assert_ne!(CounterRng::new(&other, 1).bits(0, 0), base, "{other:?}");
        }
    }
}
