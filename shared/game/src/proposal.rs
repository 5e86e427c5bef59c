//! The proposal the importance samples of a best response are drawn from: the prior q
//! (the paper's estimator) or an adaptive defensive mixture around the agent's previous
//! strategy (`game.proposal`). See `docs/sampler.md`, "Adaptive importance sampling".

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::kernel::ProposalBox;

/// Where the samples come from (`game.proposal`). Both estimate the same
/// π*(a) ∝ q(a)·exp(β·U(a)): the adaptive proposal's weights are q·exp(βU)/p exactly.
///
/// # Example
/// ```
/// use brswarm_game::Proposal;
/// assert_eq!(Proposal::default(), Proposal::Prior);
/// assert_eq!(Proposal::Adaptive.as_str(), "adaptive");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Proposal {
    /// The prior q itself (the paper's method). The default.
    #[default]
    Prior,
    /// A defensive mixture p = α·q + (1 − α)·box: the box is uniform in the prior's
    /// unit coordinates (speed, cos of the polar angle, azimuth in turns) of each
    /// velocity block, of half-width w around the agent's previous strategy (its own
    /// entry of the profile it answers: the previous iteration's or, shifted, the
    /// previous cycle's). α keeps every weight q/p ≤ 1/α.
    Adaptive,
}

impl Proposal {
    /// Every proposal, in the config's order.
    pub const ALL: [Proposal; 2] = [Proposal::Prior, Proposal::Adaptive];

    /// The config spelling: `prior` or `adaptive`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Prior => "prior",
            Self::Adaptive => "adaptive",
        }
    }
}

/// The proposal and its parameters.
///
/// # Example
/// ```
/// let p = brswarm_game::ProposalParams::default();
/// assert_eq!(p.kind, brswarm_game::Proposal::Prior);
/// assert_eq!(p.half_width, 0.1);
/// assert_eq!(p.prior_weight, 0.2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProposalParams {
    /// Prior or adaptive. Default [`Proposal::Prior`].
    pub kind: Proposal,
    /// Half-width w of the box in each unit coordinate, in (0, 0.5]. Default 0.1.
    pub half_width: f64,
    /// Weight α of the prior in the mixture, in (0, 1]. Default 0.2.
    pub prior_weight: f64,
}

impl Default for ProposalParams {
    fn default() -> Self {
        Self { kind: Proposal::Prior, half_width: 0.1, prior_weight: 0.2 }
    }
}

impl ProposalParams {
    /// The box of a best response around `previous` (the agent's previous expected
    /// action per step, m/s), or `None` for the prior: under [`Proposal::Prior`], when
    /// there is no previous strategy or it is not finite.
    pub(crate) fn fit(
        &self,
        previous: &[Vector3<f64>],
        blocks: usize,
        hold: usize,
        speed: (f64, f64),
    ) -> Option<ProposalBox> {
        if self.kind == Proposal::Prior
            || previous.is_empty()
            || previous.iter().any(|v| !v.iter().all(|x| x.is_finite()))
        {
            return None;
        }
        let w = self.half_width.clamp(1e-6, 0.5);
        let alpha = self.prior_weight.clamp(1e-9, 1.0);
        let (mut lo, mut centre) = (Vec::with_capacity(3 * blocks), Vec::with_capacity(3 * blocks));
        for b in 0..blocks {
            let from = (b * hold).min(previous.len() - 1);
            let steps = &previous[from..((b + 1) * hold).clamp(from + 1, previous.len())];
            let v = steps.iter().sum::<Vector3<f64>>() / steps.len().max(1) as f64;
            let [cs, cz, ca] = unit_coordinates(v, speed);
            let (cs, cz) = (cs.clamp(w, 1.0 - w), cz.clamp(w, 1.0 - w));
            lo.extend([(cs - w) as f32, (cz - w) as f32, (ca - w).rem_euclid(1.0) as f32]);
            centre.extend([cs as f32, cz as f32, ca as f32]);
        }
        // log p inside the box: log(α + (1 − α)·(2w)^−D), as a log-sum-exp
        let dims = (3 * blocks) as f64;
        let (a, b) = (alpha.ln(), (1.0 - alpha).ln() - dims * (2.0 * w).ln());
        let top = a.max(b);
        let log_in = top + ((a - top).exp() + (b - top).exp()).ln();
        Some(ProposalBox {
            box_probability: (1.0 - alpha) as f32,
            lo,
            centre,
            width: (2.0 * w) as f32,
            corr_in: -log_in as f32,
            corr_out: -a as f32,
        })
    }
}

/// The prior's unit coordinates of velocity `v` (m/s): speed in `speed = (min, max)`
/// mapped to [0, 1], (cos θ + 1)/2 of the polar angle θ, and the azimuth in turns
/// [0, 1) — the inverse of the prior's draw.
pub(crate) fn unit_coordinates(v: Vector3<f64>, speed: (f64, f64)) -> [f64; 3] {
    let s = v.norm();
    let span = speed.1 - speed.0;
    let us = if span > 0.0 { ((s - speed.0) / span).clamp(0.0, 1.0) } else { 0.5 };
    let z = if s > 1e-12 { (v.z / s).clamp(-1.0, 1.0) } else { 0.0 };
    let az = if v.x.hypot(v.y) > 1e-12 { (v.y.atan2(v.x) / std::f64::consts::TAU).rem_euclid(1.0) } else { 0.0 };
    [us, (z + 1.0) / 2.0, az.min(1.0 - f64::EPSILON)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The prior's draw from unit coordinates (as the kernel computes it, in f64).
    fn velocity(u: [f64; 3], speed: (f64, f64)) -> Vector3<f64> {
        let s = speed.0 + (speed.1 - speed.0) * u[0];
        let z = 2.0 * u[1] - 1.0;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let a = std::f64::consts::TAU * u[2];
        Vector3::new(s * r * a.cos(), s * r * a.sin(), s * z)
    }

    proptest! {
        #[test]
        fn unit_coordinates_invert_the_draw(u0 in 0.01..1.0f64, u1 in 0.001..0.999f64, u2 in 0.0..0.999f64) {
            let speed = (0.0, 1.0);
            let back = unit_coordinates(velocity([u0, u1, u2], speed), speed);
            prop_assert!((back[0] - u0).abs() < 1e-9 && (back[1] - u1).abs() < 1e-9);
            let d = (back[2] - u2).rem_euclid(1.0);
            prop_assert!(d.min(1.0 - d) < 1e-9, "{back:?} vs {u2}");
        }
    }

    #[test]
    fn the_box_sits_around_the_previous_strategy_and_the_prior_needs_none() {
        let p = ProposalParams { kind: Proposal::Adaptive, ..ProposalParams::default() };
        // a previous strategy at 0.5 m/s along +y, held for the whole horizon
        let prev = vec![Vector3::new(0.0, 0.5, 0.0); 10];
        let b = p.fit(&prev, 1, 10, (0.0, 1.0)).expect("adaptive with a previous strategy");
        assert_eq!(b.centre, vec![0.5, 0.5, 0.25]);
        assert_eq!(b.lo, vec![0.4, 0.4, 0.15]);
        assert_eq!(b.width, 0.2);
        assert_eq!(b.box_probability, 0.8);
        // inside: p = 0.2 + 0.8 / 0.2^3 = 100.2; outside p = α = 0.2
        assert!((f64::from(b.corr_in) + 100.2f64.ln()).abs() < 1e-5, "{}", b.corr_in);
        assert!((f64::from(b.corr_out) + 0.2f64.ln()).abs() < 1e-6);
        // a centre near an edge keeps the box inside the cube; the azimuth wraps
        let edge = vec![Vector3::new(1.0, -0.01, 0.0); 10];
        let e = p.fit(&edge, 1, 10, (0.0, 1.0)).unwrap();
        assert_eq!(e.lo[0], 0.8);
        assert!(e.lo[2] > 0.85 && e.lo[2] < 0.9, "{:?}", e.lo);
        // the prior, no previous strategy or a non-finite one: no box
        assert!(ProposalParams::default().fit(&prev, 1, 10, (0.0, 1.0)).is_none());
        assert!(p.fit(&[], 1, 10, (0.0, 1.0)).is_none());
        assert!(p.fit(&[Vector3::new(f64::NAN, 0.0, 0.0)], 1, 10, (0.0, 1.0)).is_none());
    }
}
