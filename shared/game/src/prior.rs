//! The default policy q: uniform speed, uniform direction, held for `hold` steps.

use serde::{Deserialize, Serialize};

/// Parameters of the uniform default policy q (`docs/architecture.md`, "Defaults").
///
/// A sampled action sequence is made of `ceil(H / hold)` velocity *blocks*; each block
/// has a speed drawn uniformly from `[speed_min_mps, speed_max_mps]` and a direction
/// drawn uniformly on the unit sphere, and is held for `hold` consecutive steps.
///
/// # Example
/// ```
/// let p = brswarm_game::PriorParams::default();
/// assert_eq!(p.hold, None); // None = the whole horizon: constant-velocity plans
/// assert_eq!(p.hold_steps(10), 10);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct PriorParams {
    /// Steps each sampled velocity is held. `None` (default) = the whole horizon;
    /// `Some(1)` = i.i.d. per step.
    pub hold: Option<usize>,
}

impl PriorParams {
    /// The hold length for horizon `h`, in 1..=h.
    pub fn hold_steps(&self, h: usize) -> usize {
        self.hold.unwrap_or(h).clamp(1, h.max(1))
    }

    /// Number of velocity blocks for horizon `h`.
    pub fn blocks(&self, h: usize) -> usize {
        h.div_ceil(self.hold_steps(h))
    }
}

/// Maps three uniform numbers in [0, 1) to a velocity (m/s) with uniform speed in
/// `[lo, hi]` and uniform direction on the sphere.
///
/// # Example
/// ```
/// let v = brswarm_game::prior::velocity_from_uniforms([0.5, 0.5, 0.0], 0.0, 1.0);
/// let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
/// assert!((s - 0.5).abs() < 1e-6);
/// ```
#[inline(always)]
pub fn velocity_from_uniforms(u: [f32; 3], lo: f32, hi: f32) -> [f32; 3] {
    let speed = lo + (hi - lo) * u[0];
    let z = 2.0 * u[1] - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (std::f32::consts::TAU * u[2]).sin_cos();
    [speed * r * c, speed * r * s, speed * z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn speeds_stay_in_range(u0 in 0.0..1.0f32, u1 in 0.0..1.0f32, u2 in 0.0..1.0f32, lo in 0.0..0.5f32, hi in 0.5..2.0f32) {
            let v = velocity_from_uniforms([u0, u1, u2], lo, hi);
            let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            prop_assert!(s >= lo - 1e-5 && s <= hi + 1e-5);
        }
    }

    #[test]
    fn hold_and_blocks() {
        let p = PriorParams { hold: Some(3) };
        assert_eq!(p.hold_steps(10), 3);
        assert_eq!(p.blocks(10), 4);
        assert_eq!(PriorParams { hold: Some(1) }.blocks(10), 10);
        assert_eq!(PriorParams { hold: Some(50) }.hold_steps(10), 10);
    }
}
