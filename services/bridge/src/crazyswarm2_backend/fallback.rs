//! What the Crazyswarm2 backend streams itself, with no service call: a hold, and the
//! landing it falls back to when the hand-over to the high-level commander does not
//! complete in time (docs/safety.md, "The hand-over to the high-level commander").

use nalgebra::Vector3;

use crate::Setpoint;

/// How long a streaming drone's hand-over to the high-level commander may take, s
/// (default 0.25 s): from the stream's pause until `land` and then
/// `notify_setpoints_stop` are both answered. A drone gets no setpoint meanwhile and
/// holds its last one; the firmware levels it out 0.5 s after that last setpoint, so a
/// hand-over not done by then falls back to a [`Fallback::Descend`] streamed at once
/// (the first fallback setpoint goes out within one setpoint period after this).
pub const HANDOVER_S: f64 = 0.25;

/// Descent rate of a streamed landing, m/s (default 0.25 m/s, the high-level `land`'s).
pub const STREAMED_LAND_SPEED_MPS: f64 = 0.25;

/// How far below the floor a streamed landing aims, m (default 0.05 m): the drone
/// touches down under control at the descent rate instead of creeping towards a
/// setpoint on the floor (and hovering millimetres above it when its motors go off).
pub const BELOW_FLOOR_M: f64 = 0.05;

/// How long a streamed landing keeps the floor setpoint once the descent is over, s
/// (default 0.3 s): the drone settles on the floor before its motors go off
/// (`notify_setpoints_stop` to an idle high-level commander).
pub const FLOOR_HOLD_S: f64 = 0.3;

/// A low-level stream the backend keeps up itself, one setpoint per tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fallback {
    /// Hover at `at_m` (m): a hold of a drone that was streaming. No hand-over: the
    /// drone stays under the low-level commander, where a lost call cannot drop it.
    Hold {
        /// The hold point, m.
        at_m: Vector3<f64>,
    },
    /// A streamed landing: straight down from `from_m` (m) from `start_s` (s, bridge
    /// clock) at [`STREAMED_LAND_SPEED_MPS`] to [`BELOW_FLOOR_M`] under `floor_z_m`,
    /// then that setpoint for [`FLOOR_HOLD_S`].
    Descend {
        /// Where the descent starts, m.
        from_m: Vector3<f64>,
        /// When it starts, s.
        start_s: f64,
        /// The floor, m.
        floor_z_m: f64,
    },
}

impl Fallback {
    /// The setpoint at `now_s` (s): the hold point at rest, or the descent's point with
    /// its velocity feed-forward (none before its start, none on the floor).
    ///
    /// ```
    /// use brswarm_bridge::crazyswarm2_fallback::{Fallback, STREAMED_LAND_SPEED_MPS};
    /// use nalgebra::Vector3;
    /// let d = Fallback::Descend { from_m: Vector3::new(1.0, 2.0, 0.5), start_s: 10.0, floor_z_m: 0.0 };
    /// let sp = d.setpoint(11.0);
    /// assert!((sp.position_m.z - (0.5 - STREAMED_LAND_SPEED_MPS)).abs() < 1e-12);
    /// assert_eq!(sp.velocity_m_s.z, -STREAMED_LAND_SPEED_MPS);
    /// assert_eq!(d.setpoint(20.0).position_m, Vector3::new(1.0, 2.0, -0.05));
    /// ```
    pub fn setpoint(&self, now_s: f64) -> Setpoint {
        match *self {
            Self::Hold { at_m } => Setpoint::hover(at_m),
            Self::Descend { from_m, start_s, floor_z_m } => {
                let t = (now_s - start_s).max(0.0);
                let bottom = floor_z_m - BELOW_FLOOR_M;
                let z = (from_m.z - STREAMED_LAND_SPEED_MPS * t).max(bottom);
                let vz = if z > bottom { -STREAMED_LAND_SPEED_MPS } else { 0.0 };
                let mut sp = Setpoint::hover(Vector3::new(from_m.x, from_m.y, z));
                sp.velocity_m_s.z = vz;
                sp
            }
        }
    }

    /// When the stream is over, s: never for a hold; for a descent, its start + the
    /// descent + [`FLOOR_HOLD_S`].
    pub fn ends_s(&self) -> Option<f64> {
        match *self {
            Self::Hold { .. } => None,
            Self::Descend { from_m, start_s, floor_z_m } => {
                let drop_m = (from_m.z - floor_z_m + BELOW_FLOOR_M).max(0.0);
                Some(start_s + drop_m / STREAMED_LAND_SPEED_MPS + FLOOR_HOLD_S)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn a_descent_goes_down_monotonically_to_the_floor_and_ends_on_it(
            x in -3.0..3.0f64, y in -3.0..3.0f64, z in 0.0..2.5f64, floor in -0.2..0.2f64, start in 0.0..100.0f64,
        ) {
            let d = Fallback::Descend { from_m: Vector3::new(x, y, z + floor), start_s: start, floor_z_m: floor };
            let end = d.ends_s().unwrap();
            let bottom = floor - BELOW_FLOOR_M;
            prop_assert!((end - (start + (z + BELOW_FLOOR_M) / STREAMED_LAND_SPEED_MPS + FLOOR_HOLD_S)).abs() < 1e-9);
            let mut last = f64::INFINITY;
            for k in 0..=100 {
                let t = start - 1.0 + (end - start + 2.0) * k as f64 / 100.0;
                let sp = d.setpoint(t);
                prop_assert!(sp.is_finite());
                prop_assert_eq!((sp.position_m.x, sp.position_m.y), (x, y));
                prop_assert!(sp.position_m.z <= last + 1e-12 && sp.position_m.z >= bottom);
                prop_assert!(sp.velocity_m_s.z == -STREAMED_LAND_SPEED_MPS || sp.position_m.z == bottom);
                last = sp.position_m.z;
            }
            prop_assert_eq!(d.setpoint(end - FLOOR_HOLD_S + 1e-6).position_m.z, bottom);
            prop_assert_eq!(d.setpoint(end).velocity_m_s, Vector3::zeros());
        }
    }

    #[test]
    fn a_hold_is_its_point_at_rest_forever() {
        let h = Fallback::Hold { at_m: Vector3::new(0.1, 0.2, 0.3) };
        assert_eq!(h.ends_s(), None);
        let sp = h.setpoint(1e6);
        assert_eq!(sp.position_m, Vector3::new(0.1, 0.2, 0.3));
        assert_eq!((sp.velocity_m_s, sp.acceleration_m_s2), (Vector3::zeros(), Vector3::zeros()));
    }
}
