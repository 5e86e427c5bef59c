//! A full-state setpoint: what the bridge streams to one drone.

use nalgebra::Vector3;

/// Position, velocity and acceleration reference of one drone (Crazyswarm2's
/// `cmd_full_state` without attitude), world frame.
///
/// # Example
/// ```
/// use brswarm_bridge::Setpoint;
/// use nalgebra::Vector3;
/// let s = Setpoint::hover(Vector3::new(1.0, 2.0, 0.3));
/// assert_eq!(s.velocity_m_s, Vector3::zeros());
/// assert!(s.is_finite());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Position, m.
    pub position_m: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity_m_s: Vector3<f64>,
    /// Acceleration, m/s².
    pub acceleration_m_s2: Vector3<f64>,
}

impl Setpoint {
    /// Hovering at `position_m`: zero velocity and acceleration.
    pub fn hover(position_m: Vector3<f64>) -> Self {
        Self { position_m, velocity_m_s: Vector3::zeros(), acceleration_m_s2: Vector3::zeros() }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        finite(&self.position_m) && finite(&self.velocity_m_s) && finite(&self.acceleration_m_s2)
    }
}
