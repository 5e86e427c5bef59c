//! The geofence: where a drone's centre may be commanded to.

use brswarm_game::Aabb;
use nalgebra::Vector3;

/// The box every position setpoint is clamped into: the workspace bounds shrunk by half
/// the agent size, and above the floor by half the agent size (a drone's box never
/// touches a wall or the floor while it flies). Unbounded axes are infinite.
///
/// # Example
/// ```
/// use brswarm_bridge::Geofence;
/// use brswarm_game::Aabb;
/// use nalgebra::Vector3;
/// let bounds = Aabb::new(Vector3::new(-2.0, -2.0, 0.0), Vector3::new(2.0, 2.0, 2.0));
/// let fence = Geofence::new(Some(bounds), Some(0.0), 0.5);
/// assert_eq!(fence.min_m, Vector3::new(-1.75, -1.75, 0.25));
/// assert_eq!(fence.max_m, Vector3::new(1.75, 1.75, 1.75));
/// assert_eq!(fence.clamp(&Vector3::new(3.0, 0.0, 0.0)), Vector3::new(1.75, 0.0, 0.25));
/// // no bounds: only the floor
/// let open = Geofence::new(None, Some(0.0), 0.125);
/// assert_eq!(open.min_m.z, 0.0625);
/// assert_eq!(open.max_m.x, f64::INFINITY);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geofence {
    /// Minimum corner for the drone's centre, m (−∞ where unbounded).
    pub min_m: Vector3<f64>,
    /// Maximum corner for the drone's centre, m (+∞ where unbounded).
    pub max_m: Vector3<f64>,
}

impl Geofence {
    /// The fence of a workspace: `bounds` (m) shrunk by `agent_size_m / 2`, and z at least
    /// `floor_z_m + agent_size_m / 2`. Where the shrunk box would be empty on an axis
    /// (a workspace narrower than a drone), it collapses to the middle of the shrunk
    /// interval. Non-finite bounds or floor do not constrain.
    pub fn new(bounds: Option<Aabb>, floor_z_m: Option<f64>, agent_size_m: f64) -> Self {
        let half = if agent_size_m.is_finite() { agent_size_m.max(0.0) / 2.0 } else { 0.0 };
        let finite = |x: f64| x.is_finite().then_some(x);
        let floor = floor_z_m.and_then(finite);
        let mut min_m = Vector3::repeat(f64::NEG_INFINITY);
        let mut max_m = Vector3::repeat(f64::INFINITY);
        for axis in 0..3 {
            // Only finite bounds constrain; overflowing sums stay finite.
            let mut lo = bounds.and_then(|b| finite(b.min[axis])).map_or(f64::NEG_INFINITY, |x| x + half);
            let mut hi = bounds.and_then(|b| finite(b.max[axis])).map_or(f64::INFINITY, |x| x - half);
            if let (2, Some(f)) = (axis, floor) {
                lo = lo.max(f + half);
            }
            lo = lo.min(f64::MAX);
            hi = hi.max(f64::MIN);
            if lo > hi {
                let centre = lo / 2.0 + hi / 2.0;
                (lo, hi) = (centre, centre);
            }
            min_m[axis] = lo;
            max_m[axis] = hi;
        }
        Self { min_m, max_m }
    }

    /// No fence at all.
    pub fn unbounded() -> Self {
        Self { min_m: Vector3::repeat(f64::NEG_INFINITY), max_m: Vector3::repeat(f64::INFINITY) }
    }

    /// True when `p` (m) lies inside the fence or on its boundary.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.min_m[a] && p[a] <= self.max_m[a])
    }

    /// The point of the fence nearest to `p` (m); a non-finite coordinate becomes 0
    /// clamped into the fence.
    pub fn clamp(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|a, _| {
            let x = if p[a].is_finite() { p[a] } else { 0.0 };
            x.max(self.min_m[a]).min(self.max_m[a])
        })
    }
}
