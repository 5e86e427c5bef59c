//! Clamping a setpoint to the geofence and the speed and acceleration limits.

use brswarm_msgs::BridgeSetpoints;
use nalgebra::Vector3;

use crate::{Geofence, Setpoint};

/// What every streamed setpoint must respect.
///
/// # Example
/// ```
/// use brswarm_bridge::{Geofence, Setpoint, SetpointLimits};
/// use brswarm_msgs::BridgeSetpoints;
/// use nalgebra::Vector3;
/// let limits = SetpointLimits { geofence: Geofence::new(None, Some(0.0), 0.2), max_speed_mps: 1.5, max_accel_mps2: 3.0 };
/// let wild = Setpoint {
///     position_m: Vector3::new(0.0, 0.0, -1.0),      // under the floor
///     velocity_m_s: Vector3::new(3.0, 0.0, -4.0),    // 5 m/s, partly into the floor
///     acceleration_m_s2: Vector3::new(0.0, 0.0, 1.0),
/// };
/// let (sent, flags) = limits.clamp(&wild);
/// assert_eq!(sent.position_m.z, 0.1);
/// assert_eq!(sent.velocity_m_s, Vector3::new(1.5, 0.0, 0.0)); // no motion into the floor, then 1.5 m/s
/// assert_eq!(flags, BridgeSetpoints::CLAMP_POSITION | BridgeSetpoints::CLAMP_VELOCITY);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimits {
    /// Where positions may go (`[workspace]` shrunk by half the agent size).
    pub geofence: Geofence,
    /// Largest velocity setpoint, m/s (`bridge.max_speed_mps`, default 1.5).
    pub max_speed_mps: f64,
    /// Largest acceleration setpoint, m/s² (`bridge.max_accel_mps2`, default 3.0).
    pub max_accel_mps2: f64,
}

impl SetpointLimits {
    /// The setpoint made safe, and which `BridgeSetpoints::CLAMP_*` bits were applied.
    ///
    /// 1. The position is clamped into the geofence (non-finite coordinates become 0
    ///    clamped into it): `CLAMP_POSITION`.
    /// 2. On an axis where the position lies on the fence, velocity and acceleration
    ///    components pointing out of it are zeroed (the feed-forward must not push the
    ///    drone through the fence): `CLAMP_VELOCITY` / `CLAMP_ACCELERATION`.
    /// 3. The velocity is scaled down to `max_speed_mps` and the acceleration to
    ///    `max_accel_mps2`, keeping their directions (non-finite ones become zero): the
    ///    same bits.
    ///
    /// The result is always finite, inside the fence and within the limits (a
    /// non-finite or negative limit counts as 0).
    pub fn clamp(&self, setpoint: &Setpoint) -> (Setpoint, u8) {
        let mut flags = 0;
        let position_m = self.geofence.clamp(&setpoint.position_m);
        if position_m != setpoint.position_m {
            flags |= BridgeSetpoints::CLAMP_POSITION;
        }
        let (velocity_m_s, v_changed) = self.inward(&position_m, setpoint.velocity_m_s, self.max_speed_mps);
        if v_changed {
            flags |= BridgeSetpoints::CLAMP_VELOCITY;
        }
        let (acceleration_m_s2, a_changed) = self.inward(&position_m, setpoint.acceleration_m_s2, self.max_accel_mps2);
        if a_changed {
            flags |= BridgeSetpoints::CLAMP_ACCELERATION;
        }
        (Setpoint { position_m, velocity_m_s, acceleration_m_s2 }, flags)
    }

    /// `v` without components leaving the fence at `p`, scaled to at most `limit`;
    /// whether it changed.
    fn inward(&self, p: &Vector3<f64>, v: Vector3<f64>, limit: f64) -> (Vector3<f64>, bool) {
        if !v.iter().all(|x| x.is_finite()) {
            return (Vector3::zeros(), true);
        }
        let mut out = v;
        for a in 0..3 {
            let leaving_low = p[a] <= self.geofence.min_m[a] && out[a] < 0.0;
            let leaving_high = p[a] >= self.geofence.max_m[a] && out[a] > 0.0;
            if leaving_low || leaving_high {
                out[a] = 0.0;
            }
        }
        let limit = if limit.is_finite() { limit.max(0.0) } else { 0.0 };
        let norm = out.norm();
        if norm > limit {
            out *= limit / norm;
            // Rounding may leave the norm a hair above the limit.
            if out.norm() > limit {
                out *= 1.0 - 4.0 * f64::EPSILON;
            }
            if out.norm() > limit {
                out = Vector3::zeros();
            }
        }
        (out, out != v)
    }
}

#[cfg(test)]
mod tests;
