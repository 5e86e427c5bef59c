//! One piece of a reference: a quintic polynomial joining two full states.

use nalgebra::Vector3;

use crate::Setpoint;

/// A quintic polynomial p(t) on `[t0_s, t1_s]` with position, velocity and acceleration
/// prescribed at both ends (the minimum-jerk join of two full states).
///
/// # Example
/// ```
/// use brswarm_bridge::{QuinticSegment, Setpoint};
/// use nalgebra::Vector3;
/// let a = Setpoint::hover(Vector3::zeros());
/// let b = Setpoint::hover(Vector3::new(1.0, 0.0, 0.0));
/// let s = QuinticSegment::new(0.0, a, 2.0, b);
/// assert!((s.sample(1.0).position_m.x - 0.5).abs() < 1e-12); // symmetric
/// assert!((s.sample(2.0).position_m - b.position_m).norm() < 1e-12);
/// assert!(s.sample(2.0).velocity_m_s.norm() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuinticSegment {
    /// Start time, s (bridge clock).
    pub t0_s: f64,
    /// End time, s (> `t0_s`).
    pub t1_s: f64,
    /// Coefficients c0..c5 of p(τ) = Σ c_k τ^k, τ = t − t0 in s; c_k in m/s^k.
    coefficients: [Vector3<f64>; 6],
}

impl QuinticSegment {
    /// The quintic from `start` at `t0_s` to `end` at `t1_s` (s). A duration that is not
    /// positive and finite yields a segment that holds `end`.
    pub fn new(t0_s: f64, start: Setpoint, t1_s: f64, end: Setpoint) -> Self {
        let t = t1_s - t0_s;
        if !(t.is_finite() && t > 0.0) {
            let z = Vector3::zeros();
            return Self { t0_s, t1_s: t0_s, coefficients: [end.position_m, z, z, z, z, z] };
        }
        let (p0, v0, a0) = (start.position_m, start.velocity_m_s, start.acceleration_m_s2);
        let (p1, v1, a1) = (end.position_m, end.velocity_m_s, end.acceleration_m_s2);
        let h = p1 - p0;
        let (t2, t3) = (t * t, t * t * t);
        let c3 = (h * 20.0 - (v1 * 8.0 + v0 * 12.0) * t - (a0 * 3.0 - a1) * t2) / (2.0 * t3);
        let c4 = (h * -30.0 + (v1 * 14.0 + v0 * 16.0) * t + (a0 * 3.0 - a1 * 2.0) * t2) / (2.0 * t3 * t);
        let c5 = (h * 12.0 - (v1 + v0) * (6.0 * t) + (a1 - a0) * t2) / (2.0 * t3 * t2);
        Self { t0_s, t1_s, coefficients: [p0, v0, a0 * 0.5, c3, c4, c5] }
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.t1_s - self.t0_s
    }

    /// Position, velocity and acceleration at `t_s` (clamped to the segment's interval).
    pub fn sample(&self, t_s: f64) -> Setpoint {
        let tau = (t_s - self.t0_s).clamp(0.0, self.duration_s().max(0.0));
        let tau = if tau.is_finite() { tau } else { 0.0 };
        let c = &self.coefficients;
        let position_m = c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * tau) * tau) * tau) * tau) * tau;
        let velocity_m_s = c[1] + (c[2] * 2.0 + (c[3] * 3.0 + (c[4] * 4.0 + c[5] * (5.0 * tau)) * tau) * tau) * tau;
        let acceleration_m_s2 = c[2] * 2.0 + (c[3] * 6.0 + (c[4] * 12.0 + c[5] * (20.0 * tau)) * tau) * tau;
        Setpoint { position_m, velocity_m_s, acceleration_m_s2 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(p: f64, v: f64, a: f64) -> Setpoint {
        Setpoint {
            position_m: Vector3::new(p, -p, 2.0 * p),
            velocity_m_s: Vector3::new(v, -v, 2.0 * v),
            acceleration_m_s2: Vector3::new(a, -a, 2.0 * a),
        }
    }

    #[test]
    fn both_ends_match_position_velocity_and_acceleration() {
        let (a, b) = (state(0.3, -1.0, 2.0), state(-0.7, 0.4, -1.5));
        let s = QuinticSegment::new(1.5, a, 1.9, b);
        let close = |x: &Setpoint, y: &Setpoint| {
            (x.position_m - y.position_m).norm() < 1e-9
                && (x.velocity_m_s - y.velocity_m_s).norm() < 1e-8
                && (x.acceleration_m_s2 - y.acceleration_m_s2).norm() < 1e-6
        };
        assert!(close(&s.sample(1.5), &a), "{:?}", s.sample(1.5));
        assert!(close(&s.sample(1.9), &b), "{:?}", s.sample(1.9));
        // outside the interval it holds the end states
        assert!(close(&s.sample(0.0), &a));
        assert!(close(&s.sample(9.0), &b));
    }

    #[test]
    fn derivatives_are_consistent() {
        let s = QuinticSegment::new(0.0, state(0.0, 1.0, 0.0), 0.5, state(0.2, 0.0, -1.0));
        let h = 1e-6;
        for k in 1..10 {
            let t = 0.05 * k as f64;
            let d = (s.sample(t + h).position_m - s.sample(t - h).position_m) / (2.0 * h);
            assert!((d - s.sample(t).velocity_m_s).norm() < 1e-6);
            let dd = (s.sample(t + h).velocity_m_s - s.sample(t - h).velocity_m_s) / (2.0 * h);
            assert!((dd - s.sample(t).acceleration_m_s2).norm() < 1e-5);
        }
    }

    #[test]
    fn a_constant_velocity_join_is_a_straight_line() {
        let a = Setpoint { velocity_m_s: Vector3::new(1.0, 0.0, 0.0), ..Setpoint::hover(Vector3::zeros()) };
        let b = Setpoint { position_m: Vector3::new(0.4, 0.0, 0.0), ..a };
        let s = QuinticSegment::new(0.0, a, 0.4, b);
        for k in 0..=8 {
            let t = 0.05 * k as f64;
            assert!((s.sample(t).position_m.x - t).abs() < 1e-12);
            assert!(s.sample(t).acceleration_m_s2.norm() < 1e-9);
        }
    }

    #[test]
    fn a_degenerate_duration_holds_the_end() {
        let s = QuinticSegment::new(1.0, state(0.0, 1.0, 1.0), 1.0, state(2.0, 5.0, 5.0));
        assert_eq!(s.sample(1.0), Setpoint::hover(state(2.0, 0.0, 0.0).position_m));
        let s = QuinticSegment::new(1.0, state(0.0, 1.0, 1.0), f64::NAN, state(2.0, 5.0, 5.0));
        assert!(s.sample(3.0).is_finite());
    }
}
