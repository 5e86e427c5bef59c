//! Random streams keyed by (seed, agent, cycle, iteration).
//!
//! A best response's samples draw their numbers from a counter hash of the key and the
//! sample index ([`crate::CounterRng`]), so results do not depend on chunking, threads or
//! SIMD width, and any recorded best response can be recomputed bit-identically from its
//! key. [`StreamKey::rng`] gives a sequential ChaCha8 stream of the key for everything
//! else (the Gauss-Seidel order of an IBR iteration).

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Agent slot used for the stream that draws the Gauss-Seidel order.
pub const ORDER_STREAM_AGENT: u32 = 0xFF;

/// Identifies one best response's random numbers.
///
/// # Example
/// ```
/// use brswarm_game::StreamKey;
/// use rand::Rng;
/// let k = StreamKey { seed: 7, agent: 2, cycle: 3, iteration: 1 };
/// let a = k.rng(0).next_u32();
/// assert_eq!(a, k.rng(0).next_u32()); // same key, same numbers
/// assert_ne!(a, k.rng(1).next_u32()); // another chunk, another stream
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct StreamKey {
    /// Run seed.
    pub seed: u64,
    /// Agent id (0..MAX_AGENTS), or [`ORDER_STREAM_AGENT`].
    pub agent: u32,
    /// Control cycle (executed step) index; the low 24 bits are used.
    pub cycle: u64,
    /// IBR iteration; the low 8 bits are used.
    pub iteration: u32,
}

impl StreamKey {
    /// The sequential generator number `chunk` (low 24 bits used) of this key.
    pub fn rng(&self, chunk: u32) -> ChaCha8Rng {
        let mut key = [0u8; 32];
        let mut x = self.seed;
        for word in key.chunks_exact_mut(8) {
            x = splitmix64(x);
            word.copy_from_slice(&x.to_le_bytes());
        }
        let mut rng = ChaCha8Rng::from_seed(key);
        let stream = (u64::from(self.agent & 0xFF) << 56)
            | (u64::from(self.iteration & 0xFF) << 48)
            | ((self.cycle & 0xFF_FFFF) << 24)
            | u64::from(chunk & 0xFF_FFFF);
        rng.set_stream(stream);
        rng
    }

    /// The key of the stream that draws the Gauss-Seidel order of an IBR iteration.
    pub fn order(seed: u64, cycle: u64, iteration: u32) -> Self {
        Self { seed, agent: ORDER_STREAM_AGENT, cycle, iteration }
    }
}

/// SplitMix64 step (Steele, Lea, Flood 2014): expands a 64-bit seed into a ChaCha key.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform f32 in [0, 1) from the top 24 bits of a u32 (exact, platform independent).
#[inline(always)]
pub fn unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}
